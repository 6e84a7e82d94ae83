// wts demo end to end with a tiny affordance checkpoint written in the test (as ours_cli_test.cpp writes
// them: a freshly initialised small graph model with `wts train`'s header extra): exit 0, every file of the
// demo's folder, result.json naming a reason, start.json's q* within the joint limits with p = sigmoid(logit)
// and the starts it was optimised from, path.json from home to q*, the report naming the env; a missing
// model (the paths tried named) and a bad --env are one line, exit 2. CI-sized: one env-1 episode, no oracle.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/file_io.h"
#include "learning/model.h"
#include "methods/naive.h"
#include "perception/image_io.h"
#include "robot/robot_model.h"
#include "sim/episode.h"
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

class DemoCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = wts_test::FreshTestFolder("wts_demo_cli");
    WriteTinyModel(dir_ / "tiny.wtsm", "grasp");
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(DemoCli, OneEpisodeWritesEveryFileAndAReport) {
  const fs::path out = dir_ / "demo";
  // A stale file of an earlier run in the folder is replaced.
  fs::create_directories(out);
  wts_test::WriteText(out / "result.json", "stale\n");
  // The untrained model's optimum can fail the demo's own checks (e.g. optimizer:perceived_collision, a
  // value, not an error): the first of a few seeds whose episode chose a start is inspected (deterministic,
  // so always the same seed for a given model).
  Output o{};
  json start;
  for (int seed = 3; seed <= 6; ++seed) {
    o = Wts("demo --model " + (dir_ / "tiny.wtsm").string() + " --env 1 --seed " + std::to_string(seed) +
            " --no-validate --out " + out.string());
    ASSERT_EQ(o.code, 0) << o.err;
    start = json::parse(Slurp(out / "start.json"));
    if (start["ok"].get<bool>()) break;
  }
  for (const char* f : {"head_depth.png", "head_segments.png", "head_segments_color.png", "cloud.ply",
                        "cuboids.json", "start.json", "path.json", "result.json", "scene.json"})
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  EXPECT_TRUE(fs::is_directory(out / "meshes"));
  int width = 0, height = 0;
  const std::vector<uint16_t> depth = wts::ReadPng16(out / "head_depth.png", &width, &height);
  EXPECT_EQ(depth.size(), static_cast<size_t>(width) * height);
  EXPECT_GT(width, 0);
  EXPECT_GT(std::count_if(depth.begin(), depth.end(), [](uint16_t d) { return d > 0; }), 0);

  const json result = json::parse(Slurp(out / "result.json"));
  EXPECT_EQ(result["method"], "ours");
  EXPECT_EQ(result["env"], 1);
  ASSERT_TRUE(result["reason"].is_string());
  EXPECT_FALSE(result["reason"].get<std::string>().empty());
  EXPECT_TRUE(result["ms"].contains("select"));

  ASSERT_TRUE(start["ok"].get<bool>()) << start.dump();
  const wts::RobotModel robot = wts::RobotModel::Shipped("sawyer");
  ASSERT_EQ(start["q"].size(), 7u);
  for (int i = 0; i < 7; ++i) {
    ASSERT_TRUE(start["q"][i].is_number()) << i;
    const double q = start["q"][i];
    EXPECT_TRUE(std::isfinite(q));
    EXPECT_GE(q, robot.lower()[i] - 1e-9) << i;
    EXPECT_LE(q, robot.upper()[i] + 1e-9) << i;
  }
  const double logit = start["logit"], p = start["p"];
  EXPECT_NEAR(p, 1.0 / (1.0 + std::exp(-logit)), 1e-12);
  ASSERT_EQ(result["q_start"].size(), 7u);  // the episode's q* (4 decimals in the line)
  for (int i = 0; i < 7; ++i)
    EXPECT_NEAR(result["q_start"][i].get<double>(), start["q"][i].get<double>(), 1e-4) << i;
  ASSERT_GE(start["runs"].size(), 1u);
  // The chosen run's start logit is the detail's start_logit (or, falling back, the best start is q*).
  if (start["fallback"].get<bool>()) {
    EXPECT_EQ(start["chosen_run"], -1);
    for (int i = 0; i < 7; ++i) EXPECT_EQ(start["q"][i], start["runs"][0]["start"][i]) << i;
  } else {
    EXPECT_EQ(start["runs"][start["chosen_run"].get<int>()]["start_logit"], start["start_logit"]);
  }
  // Runs are optimised from the best-scoring drawn starts, best first.
  for (size_t i = 1; i < start["runs"].size(); ++i)
    EXPECT_GE(start["runs"][i - 1]["start_logit"].get<double>(),
              start["runs"][i]["start_logit"].get<double>());
  for (const json& run : start["runs"]) {
    EXPECT_EQ(run["start"].size(), 7u);
    EXPECT_TRUE(run["start_logit"].is_number());
  }
  EXPECT_EQ(start["solver"]["solver"], "ipopt");
  EXPECT_EQ(start["solver"]["chosen_run"], start["chosen_run"]);

  const json path = json::parse(Slurp(out / "path.json"));
  if (path["planned"].get<bool>() && path["status"] == "solved") {
    ASSERT_GE(path["waypoints"].size(), 2u);
    EXPECT_EQ(path["waypoints"].back().size(), 7u);
    for (int i = 0; i < 7; ++i)
      EXPECT_NEAR(path["waypoints"].back()[i].get<double>(), start["q"][i].get<double>(), 1e-9);
    EXPECT_EQ(result["path_waypoints"], path["waypoints"].size());
  }
  EXPECT_NE(o.out.find("env 1"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("result:"), std::string::npos) << o.out;
}

TEST_F(DemoCli, BadInputIsOneLineExitTwo) {
  const std::string out = (dir_ / "bad").string();
  // No --model and no models/ here (the test runs in a temporary folder whose ../../models/ is not the
  // executable's): the default path and the paths tried are named.
  // Skipped once a shipped models/place_small.wtsm exists next to the build (it would then run an episode).
  if (!fs::exists(fs::path(WTS_EXE).parent_path() / ".." / ".." / ".." / "models" / "place_small.wtsm")) {
    const fs::path cwd = fs::current_path();
    fs::current_path(dir_);
    const Output o = Wts("demo --skill place --out " + out);
    fs::current_path(cwd);
    EXPECT_EQ(o.code, 2) << o.err;
    EXPECT_NE(o.err.find("models/place_small.wtsm"), std::string::npos) << o.err;
    EXPECT_NE(o.err.find("tried"), std::string::npos) << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  }
  ExpectOneLineError("demo --model " + (dir_ / "none.wtsm").string() + " --out " + out, "none.wtsm");
  ExpectOneLineError("demo --model " + (dir_ / "tiny.wtsm").string() + " --env 9 --out " + out,
                     "--env: Value 9");
  ExpectOneLineError("demo --model " + (dir_ / "tiny.wtsm").string() + " --skill place --out " + out,
                     "skill grasp");
  ExpectOneLineError("demo --model " + (dir_ / "tiny.wtsm").string() + " --solver snopt --out " + out,
                     "snopt");
  EXPECT_FALSE(fs::exists(out));
}

// The trace is additive: an episode with one is the episode without one, and the trace holds what the
// demo writes (head image, cloud, the plan ending at the episode's start).
TEST(EpisodeTrace, IsFilledAndLeavesTheEpisodeUnchanged) {
  wts::RobotModel model = wts::RobotModel::Shipped("sawyer");
  model.X_WB = wts::RobotBasePose();
  wts::EpisodeOptions options = wts::DefaultEpisodeOptions(1, wts::Task::Grasp);
  options.validate_scenes = false;
  wts::EpisodeTrace trace;
  const wts::EpisodeResult with = wts::RunEpisode("naive", wts::SelectNaive, model, options, 3, 0, &trace);
  const wts::EpisodeResult without = wts::RunEpisode("naive", wts::SelectNaive, model, options, 3, 0);
  EXPECT_EQ(with.reason, without.reason);
  EXPECT_EQ(with.scene_seed, without.scene_seed);
  EXPECT_EQ(with.q_start, without.q_start);
  EXPECT_EQ(with.path_waypoints, without.path_waypoints);
  EXPECT_EQ(with.skill_steps, without.skill_steps);
  ASSERT_TRUE(trace.has_scene);
  EXPECT_EQ(trace.scene.seed, with.scene_seed);
  ASSERT_TRUE(trace.observed);
  ASSERT_GE(trace.views.size(), 1u);
  EXPECT_EQ(trace.views[0].image.width, options.head_width);
  EXPECT_EQ(trace.views[0].image.height, options.head_height);
  EXPECT_GT(trace.cloud.Count(wts::Role::Target), 0u);
  EXPECT_FALSE(trace.segments.empty());
  ASSERT_TRUE(trace.planned) << with.reason;
  ASSERT_EQ(static_cast<long>(trace.plan.path.size()), with.path_waypoints);
  EXPECT_EQ(trace.plan.path.front(), model.Home());
  EXPECT_EQ(trace.plan.path.back(), with.q_start);
}

}  // namespace
