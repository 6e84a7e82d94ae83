// wts eval --method ours end to end, with an untrained tiny affordance model written by SaveCheckpoint (as
// `wts train` writes them: header extra "skill" and "robot"): one JSON line per episode and the summary
// naming the method and its settings; a missing --model, a model of another skill and bad solver flags are
// one line, exit 2, and create no .partial. CI-sized: 2 env-2 episodes.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "learning/model.h"
#include "robot/robot_model.h"
#include "wts_cli.h"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using wts_test::ExpectOneLineError;
using wts_test::Hex;
using wts_test::LastLine;
using wts_test::Lines;
using wts_test::Output;
using wts_test::Slurp;
using wts_test::WriteText;
using wts_test::WriteTinyModel;
using wts_test::Wts;

class OursCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("wts_ours_cli_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    WriteTinyModel(dir_ / "tmp.wtsm", "grasp");
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(OursCli, EvalWritesOneLinePerEpisodeAndTheSummary) {
  const fs::path out = dir_ / "ours.jsonl";
  const Output o = Wts("eval --method ours --model " + (dir_ / "tmp.wtsm").string() +
                       " --skill grasp --env 2 --episodes 2 --seed 1 --threads 2 --out " + out.string());
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_FALSE(fs::exists(out.string() + ".partial"));
  const std::vector<std::string> lines = Lines(Slurp(out));
  ASSERT_EQ(lines.size(), 2u);
  for (int e = 0; e < 2; ++e) {
    const json j = json::parse(lines[e]);
    EXPECT_EQ(j["method"], "ours");
    EXPECT_EQ(j["episode"], e);
    EXPECT_EQ(j["env"], 2);
    ASSERT_TRUE(j["reason"].is_string());
    // A start was chosen (q_start filled) unless the episode failed before or at selection.
    const std::string reason = j["reason"];
    if (j["success"].get<bool>() || reason.rfind("plan_failed", 0) == 0 ||
        reason.rfind("path_collision", 0) == 0 || reason.rfind("skill_collision", 0) == 0) {
      EXPECT_EQ(j["q_start"].size(), 7u) << lines[e];
    }
  }
  const json s = LastLine(o);
  EXPECT_EQ(s["method"], "ours") << o.out;
  EXPECT_EQ(s["episodes"], 2);
  EXPECT_EQ(s["solver"], "ipopt");
  EXPECT_EQ(s["starts"], 3);
  EXPECT_EQ(s["start_radius"], 0.2);
  int failed = 0;
  for (const auto& [reason, n] : s["failures"].items()) failed += n.get<int>();
  EXPECT_EQ(failed + s["successes"].get<int>(), 2);
}

TEST_F(OursCli, BadInputIsOneLineExitTwo) {
  const std::string out = (dir_ / "x.jsonl").string(), model = (dir_ / "tmp.wtsm").string();
  const std::string base = "eval --method ours --skill grasp --env 2 --episodes 1 --seed 1 --out " + out;
  ExpectOneLineError(base, "--model");
  ExpectOneLineError(base + " --model " + (dir_ / "none.wtsm").string(), "no such file");
  WriteTinyModel(dir_ / "place.wtsm", "place");
  ExpectOneLineError(base + " --model " + (dir_ / "place.wtsm").string(), "skill place");
  ExpectOneLineError(base + " --model " + model + " --solver snopt", "snopt");
  ExpectOneLineError(base + " --model " + model + " --starts 0", "--starts: Value 0");
  ExpectOneLineError(base + " --model " + model + " --max-time 0", "--max-time");
  ExpectOneLineError(base + " --model " + model + " --start-radius -0.1", "--start-radius");
  ExpectOneLineError(
      "eval --method naive --skill grasp --env 2 --episodes 1 --model " + model + " --out " + out, "--model");
  EXPECT_FALSE(fs::exists(out + ".partial"));
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
