// wts train-policy and --skill-policy end to end on tiny settings: demonstrations train a small policy, the
// policy runs as the skill of eval and collect (recorded in their settings), and bad input is one line,
// exit 2.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "learning/policy_model.h"
#include "sim/dataset.h"
#include "tests/test_folder.h"
#include "wts_cli.h"

namespace {
namespace fs = std::filesystem;
using wts_test::ExpectOneLineError;
using wts_test::LastLine;
using wts_test::Lines;
using wts_test::Output;
using wts_test::Slurp;
using wts_test::WriteText;
using wts_test::Wts;

class PolicyCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = wts_test::FreshTestFolder("wts_policy_cli");
    demos_ = (dir_ / "d.h5").string();
    config_ = (dir_ / "tiny.json").string();
    WriteText(config_, R"({"m1": 32, "k1": 8, "sa1": [8, 16], "m2": 8, "k2": 8, "sa2": [16, 32],)"
                       R"( "global": [32, 32], "hidden": 16})");
    const Output d = Wts("demos --skill grasp --count 3 --seed 4 --threads 2 --out " + demos_);
    ASSERT_EQ(d.code, 0) << d.err;
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::string demos_, config_;
};

TEST_F(PolicyCli, TrainsAPolicyThatEvalAndCollectRun) {
  const std::string policy = (dir_ / "p.wtsp").string();
  const std::string train =
      "train-policy --data " + demos_ + " --config " + config_ + " --epochs 2 --val-fraction 0.34 ";
  const Output t = Wts(train + "--threads 2 --out " + policy);
  ASSERT_EQ(t.code, 0) << t.err;
  const nlohmann::json s = LastLine(t);
  EXPECT_EQ(s["skill"], "grasp");
  EXPECT_EQ(s["summary"]["epochs"].size(), 2u);
  EXPECT_EQ(s["summary"]["val_sequences"], 1);
  EXPECT_TRUE(s["summary"]["epochs"][1]["val_fires_early"].is_number()) << t.out;
  ASSERT_TRUE(fs::exists(policy));
  // The same run on one thread trains the same parameters (the header's timings differ).
  const std::string again = (dir_ / "q.wtsp").string();
  ASSERT_EQ(Wts(train + "--threads 1 --out " + again).code, 0);
  EXPECT_EQ(wts::learning::LoadPolicy(policy)->parameters(), wts::learning::LoadPolicy(again)->parameters());
  ExpectOneLineError(train + "--out " + policy, "exists");

  const std::string results = (dir_ / "e.jsonl").string();
  const Output e =
      Wts("eval --method naive --skill grasp --env 1 --episodes 2 --seed 1 --threads 2 --skill-policy " +
          policy + " --out " + results);
  ASSERT_EQ(e.code, 0) << e.err;
  EXPECT_EQ(LastLine(e)["episodes"], 2);
  EXPECT_EQ(LastLine(e)["skill_policy"], policy) << e.out;  // the summary carries the run's settings
  EXPECT_EQ(Lines(Slurp(results)).size(), 2u);

  const std::string data = (dir_ / "r.h5").string();
  const Output c =
      Wts("collect --skill grasp --env 1 --scenes 1 --configs-per-scene 2 --threads 2 --skill-policy " +
          policy + " --out " + data);
  ASSERT_EQ(c.code, 0) << c.err;
  const wts::DatasetReader reader(data);
  EXPECT_NE(reader.header().settings_json.find("\"skill_policy\""), std::string::npos);
}

TEST_F(PolicyCli, BadInputIsOneLineExitTwo) {
  const std::string out = (dir_ / "x.wtsp").string();
  ExpectOneLineError("train-policy --data " + (dir_ / "none.h5").string() + " --out " + out, "none.h5");
  ExpectOneLineError("train-policy --data " + demos_ + " --config " + demos_ + " --out " + out, "--config");
  WriteText(dir_ / "bad.json", R"({"hidden": 0})");
  ExpectOneLineError(
      "train-policy --data " + demos_ + " --config " + (dir_ / "bad.json").string() + " --out " + out,
      "hidden");
  ExpectOneLineError("train-policy --data " + demos_ + " --robot panda --out " + out, "robot");
  EXPECT_FALSE(fs::exists(out));
  const std::string results = (dir_ / "e.jsonl").string();
  ExpectOneLineError(
      "eval --method naive --skill grasp --env 1 --episodes 1 --skill-policy nothing.wtsp --out " + results,
      "--skill-policy nothing.wtsp");
  ExpectOneLineError(
      "eval --method naive --skill grasp --env 1 --episodes 1 --skill-policy " + demos_ + " --out " + results,
      "--skill-policy " + demos_);
  EXPECT_FALSE(fs::exists(results));
}

}  // namespace
