// wts start end to end: on the observation a `wts demo` episode exported, with the episode's method key, it
// chooses exactly the start the episode chose; on a `wts scene` export it writes plan.json (q*, the path from
// the current q, every pose with its frame); bad input is one line, exit 2. The tiny affordance checkpoint
// is written in the test (tests/tiny_model.h). CI-sized: small images, one env-2 episode without the oracle.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/test_folder.h"
#include "wts_cli.h"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using wts_test::ExpectOneLineError;
using wts_test::Output;
using wts_test::Slurp;
using wts_test::WriteTinyModel;
using wts_test::Wts;

class StartCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = wts_test::FreshTestFolder("wts_start_cli");
    model_ = (dir_ / "tiny.wtsm").string();
    WriteTinyModel(model_, "grasp");
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::string model_;
};

TEST_F(StartCli, ChoosesTheStartTheDemoEpisodeChoseFromItsExportedObservation) {
  const fs::path demo = dir_ / "demo", obs = dir_ / "obs", plan = dir_ / "plan.json";
  const Output d = Wts("demo --env 2 --seed 3 --no-validate --model " + model_ + " --out " + demo.string() +
                       " --export-observation " + obs.string());
  ASSERT_EQ(d.code, 0) << d.err;
  const json start = json::parse(Slurp(demo / "start.json"));
  const Output s = Wts("start --observation " + obs.string() + " --model " + model_ + " --method-key " +
                       start["method_key"].get<std::string>() + " --out " + plan.string());
  ASSERT_EQ(s.code, 0) << s.err;
  const json p = json::parse(Slurp(plan));
  EXPECT_EQ(p["format"], "wts-plan-1");
  EXPECT_EQ(p["q_start"], start["q"]) << "the same observation and stream give the same q*, to the bit";
  if (start["ok"].get<bool>()) {
    EXPECT_EQ(p["logit"], start["logit"]);
  } else {
    EXPECT_EQ(p["reason"], start["reason"]);
  }
  EXPECT_EQ(p["method_key"], start["method_key"]);
  EXPECT_EQ(p["frame"], "world");
  EXPECT_EQ(p["skill"], "grasp") << "the observation's task";
  EXPECT_EQ(p["q_current"], json::parse(Slurp(obs / "observation.json"))["q"]);
}

TEST_F(StartCli, PlansFromTheCurrentQOnASceneExport) {
  const fs::path scene = dir_ / "scene", obs = dir_ / "obs", plan = dir_ / "plan.json";
  const Output sc = Wts("scene --env 2 --seed 4 --width 212 --height 120 --out " + scene.string() +
                        " --export-observation " + obs.string());
  ASSERT_EQ(sc.code, 0) << sc.err;
  const Output s =
      Wts("start --observation " + obs.string() + " --model " + model_ + " --seed 2 --out " + plan.string());
  ASSERT_EQ(s.code, 0) << s.err;
  const json p = json::parse(Slurp(plan));
  ASSERT_EQ(p["joint_names"].size(), 7u);
  EXPECT_EQ(p["q_current"].size(), 7u) << "no q recorded: home";
  EXPECT_EQ(p["poses"]["frame"], "world");
  EXPECT_EQ(p["perceived"]["frame"], "world");
  EXPECT_GT(p["perceived"]["target_points"].get<int>(), 0);
  EXPECT_GE(p["perceived"]["cuboids"].size(), 2u) << "the table and at least one obstacle";
  if (p["ok"].get<bool>()) {
    const json& path = p["plan"]["waypoints"];
    ASSERT_GE(path.size(), 2u);
    EXPECT_EQ(path.front(), p["q_current"]);
    EXPECT_EQ(path.back(), p["q_start"]);
    EXPECT_TRUE(p["poses"].contains("tool_at_start"));
  } else {
    EXPECT_FALSE(p["reason"].get<std::string>().empty());
  }
  // Never over an existing plan; its contents are kept.
  const std::string before = Slurp(plan);
  ExpectOneLineError("start --observation " + obs.string() + " --model " + model_ + " --out " + plan.string(),
                     "exists");
  EXPECT_EQ(Slurp(plan), before);
  // Bad input: one line, exit 2.
  const std::string out = " --out " + (dir_ / "other.json").string();
  ExpectOneLineError("start --observation " + scene.string() + " --model " + model_ + out,
                     "no observation.json");
  ExpectOneLineError("start --observation " + obs.string() + " --model " + model_ + " --skill place" + out,
                     "task is grasp");
  ExpectOneLineError("start --observation " + obs.string() + " --model " + model_ + " --q 1,2" + out, "--q");
  ExpectOneLineError("start --observation " + obs.string() + " --model " + model_ + " --method-key -3" + out,
                     "--method-key");
  EXPECT_FALSE(fs::exists(dir_ / "other.json"));
}

}  // namespace
