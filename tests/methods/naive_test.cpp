#include "methods/naive.h"

#include <gtest/gtest.h>

#include <string>

#include "core/error.h"
#include "robot/robot_model.h"
#include "robot/robot_source.h"
#include "sim/episode.h"

namespace wts {
namespace {

RobotModel Sawyer() {
  return LoadRobot(RobotSource{});  // the shipped Sawyer at RobotBasePose()
}

TEST(Episode, SeedSpacesAreDisjointAndEpisodesDeterministic) {
  for (int i = 0; i < 50; ++i) {
    EXPECT_EQ(TrainSceneSeed(1, 4, Task::Grasp, i) >> 63, 0u);
    EXPECT_EQ(EvalSceneSeed(1, 4, Task::Grasp, i, 0) >> 63, 1u);
  }
  const RobotModel model = Sawyer();
  EpisodeOptions options = DefaultEpisodeOptions(2, Task::Grasp);
  const EpisodeResult a = RunEpisode("naive", SelectNaive, model, options, 5, 0);
  const EpisodeResult b = RunEpisode("naive", SelectNaive, model, options, 5, 0);
  EXPECT_EQ(a.reason, b.reason);
  EXPECT_EQ(a.scene_seed, b.scene_seed);
  EXPECT_EQ(a.q_start, b.q_start);
  EXPECT_FALSE(a.reason.empty());
  EXPECT_NE(a.ToJson().find("\"episode\":0"), std::string::npos);
  EXPECT_EQ(a.judge_detail, b.judge_detail);
  // The Bullet judge's final state is in the line exactly when it ran (the skill ended with the gripper
  // action).
  const bool judged = a.reason == "success" || a.reason == "grasp_slipped" || a.reason == "empty_grasp";
  EXPECT_EQ(!a.judge_detail.empty(), judged) << a.reason;
  EXPECT_EQ(a.ToJson().find("\"judge\":{\"reason\":") != std::string::npos, judged) << a.ToJson();
  options.max_scene_attempts = 0;
  EXPECT_THROW(RunEpisode("naive", SelectNaive, model, options, 5, 0), InputError);
}

}  // namespace
}  // namespace wts
