// The ceiling of start selection (sim/ceiling.h): an episode's starts are replayed from exactly what the
// evaluation episode sees, replay 0 of a start is the evaluation's outcome for a method that chose it, and
// the line's counts follow the definitions.
#include "sim/ceiling.h"

#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "robot/kinematics.h"
#include "robot/robot_source.h"
#include "sim/episode.h"

namespace wts {
namespace {

RobotModel Sawyer() {
  return LoadRobot(RobotSource{});  // the shipped Sawyer at RobotBasePose()
}

CeilingOptions Tiny(int env, Task task, int starts, int replays) {
  CeilingOptions o;
  o.episode = DefaultEpisodeOptions(env, task);
  o.episode.validate_scenes = false;  // seconds, not the oracle's minutes
  o.starts = starts;
  o.replays = replays;
  return o;
}

TEST(Ceiling, ThresholdIsFourOfFive) {
  EXPECT_EQ(CeilingThreshold(5), 4);
  EXPECT_EQ(CeilingThreshold(10), 8);
  EXPECT_EQ(CeilingThreshold(2), 2);  // ceil(1.6)
  EXPECT_EQ(CeilingThreshold(1), 1);
  EXPECT_EQ(CeilingThreshold(3), 3);  // ceil(2.4)
}

TEST(Ceiling, WideSamplerWidensDistanceAndAxisAngleOnly) {
  const ViewingOptions grasp = DefaultEpisodeOptions(1, Task::Grasp).viewing;
  const ViewingOptions wide = WideViewing(grasp);
  EXPECT_DOUBLE_EQ(wide.min_distance, 0.20);
  EXPECT_DOUBLE_EQ(wide.max_distance, 0.70);
  EXPECT_DOUBLE_EQ(wide.max_axis_angle_deg, 20.0);
  EXPECT_EQ(wide.min_elevation_deg, grasp.min_elevation_deg);
  EXPECT_EQ(wide.min_in_image, grasp.min_in_image);
  const ViewingOptions place = WideViewing(DefaultEpisodeOptions(1, Task::Place).viewing);
  EXPECT_NEAR(place.min_distance, 0.30, 1e-12);
  EXPECT_NEAR(place.max_distance, 0.75, 1e-12);
  std::string why;
  EXPECT_TRUE(wide.IsValid(&why)) << why;
}

TEST(Ceiling, LineFollowsTheDefinitions) {
  CeilingEpisode c;
  c.env = 3;
  c.task = Task::Place;
  c.episode = 7;
  c.status = "ok";
  c.replays = 5;
  EXPECT_EQ(c.Best(), 0);
  EXPECT_FALSE(c.AnySuccess());
  CeilingStart a, b;
  a.q = Eigen::VectorXd::Zero(7);
  a.successes = 3;
  a.reasons = {{"missed_container", 2}};
  b.q = Eigen::VectorXd::Constant(7, 0.5);
  b.successes = 0;
  b.reasons = {{"plan_failed:timeout", 5}};
  c.starts = {a, b};
  EXPECT_EQ(c.Best(), 3);
  EXPECT_TRUE(c.AnySuccess());
  EXPECT_FALSE(c.Ceiling());  // 3 of 5 < 4
  c.starts[0].successes = 4;
  EXPECT_TRUE(c.Ceiling());
  const nlohmann::json j = nlohmann::json::parse(c.ToJson());
  EXPECT_EQ(j["method"], "ceiling");
  EXPECT_EQ(j["task"], "place");
  EXPECT_EQ(j["episode"], 7);
  EXPECT_EQ(j["starts_drawn"], 2);
  EXPECT_EQ(j["starts"][0]["successes"], 4);
  EXPECT_EQ(j["starts"][1]["reasons"]["plan_failed:timeout"], 5);
  EXPECT_EQ(j["starts"][1]["q"].size(), 7u);
  EXPECT_EQ(j["best"], 4);
  EXPECT_EQ(j["ceiling"], true);
  EXPECT_EQ(j["any_success"], true);
  EXPECT_EQ(c.ToJson().find("ms"), std::string::npos) << "no timings: the line is a function of the flags";
  CeilingOptions bad = Tiny(1, Task::Grasp, 0, 5);
  EXPECT_THROW(RunCeilingEpisode(Sawyer(), bad, 1, 0), InputError);
}

// Episode k of the ceiling starts from `wts eval` episode k's scene and observation, and replay 0 of every
// start is exactly the episode a method choosing that start would have run.
TEST(Ceiling, ReplayZeroOfAStartIsTheEpisodeFromIt) {
  const RobotModel model = Sawyer();
  const CeilingOptions options = Tiny(2, Task::Grasp, 2, 1);
  const uint64_t seed = 3;
  const int episode = 1;
  const CeilingEpisode c = RunCeilingEpisode(model, options, seed, episode);
  ASSERT_EQ(c.status, "ok");
  ASSERT_FALSE(c.starts.empty());
  const PreparedEpisode prepared = PrepareEpisode(model, options.episode, seed, episode);
  EXPECT_EQ(prepared.scene_seed, c.scene_seed);
  for (const CeilingStart& s : c.starts) {
    const StartSelector chosen = [&](const MethodInput&) {
      StartChoice choice;
      choice.ok = true;
      choice.q = s.q;
      return choice;
    };
    EpisodeTrace trace;
    const EpisodeResult r = RunEpisode("fixed", chosen, model, options.episode, seed, episode, &trace);
    EXPECT_EQ(r.scene_seed, c.scene_seed);
    EXPECT_EQ(r.target_kind, c.target_kind);
    EXPECT_EQ(s.successes, r.success ? 1 : 0) << r.reason;
    if (!r.success) {
      EXPECT_EQ(s.reasons.count(r.reason), 1u) << r.reason;
    }
    // The observation PrepareEpisode gives is the episode's.
    EXPECT_EQ(prepared.init.observation.cloud.points, trace.cloud.points);
    EXPECT_EQ(prepared.init.observation.cuboids.size(), trace.cuboids.size());
    EXPECT_EQ(prepared.init.q_view, trace.q_view);
  }
}

// The starts do not depend on the replay count; the wide sampler draws other starts, inside its own ranges.
TEST(Ceiling, StartsAreKeyedAndWideStartsLieInTheWideRanges) {
  const RobotModel model = Sawyer();
  CeilingOptions options = Tiny(1, Task::Grasp, 3, 1);
  const CeilingEpisode one = RunCeilingEpisode(model, options, 2, 0);
  ASSERT_EQ(one.status, "ok");
  options.replays = 2;
  const CeilingEpisode two = RunCeilingEpisode(model, options, 2, 0);
  ASSERT_EQ(one.starts.size(), two.starts.size());
  for (size_t j = 0; j < one.starts.size(); ++j) {
    EXPECT_EQ(one.starts[j].q, two.starts[j].q);
    int replays = two.starts[j].successes;
    for (const auto& [reason, n] : two.starts[j].reasons) replays += n;
    EXPECT_EQ(replays, 2);
  }
  EXPECT_EQ(RunCeilingEpisode(model, options, 2, 0).ToJson(), two.ToJson()) << "deterministic";

  options.wide = true;
  const CeilingEpisode wide = RunCeilingEpisode(model, options, 2, 0);
  ASSERT_EQ(wide.status, "ok");
  EXPECT_EQ(wide.scene_seed, one.scene_seed);
  EXPECT_NE(wide.starts.front().q, one.starts.front().q);
  const PreparedEpisode p = PrepareEpisode(model, options.episode, 2, 0);
  const auto target = p.init.observation.cloud.Points(Role::Target);
  const RobotModel plan_model = PlanningModel(model, Task::Grasp, DefaultHeld());
  RobotData data(plan_model);
  const ViewingOptions ranges = WideViewing(options.episode.viewing);
  for (const CeilingStart& s : wide.starts) {
    ForwardKinematics(plan_model, &data, s.q);
    const ViewQuality view = EvaluateView(plan_model, data, target, ranges);
    EXPECT_GE(view.distance, ranges.min_distance - 1e-6);
    EXPECT_LE(view.distance, ranges.max_distance + 1e-6);
    EXPECT_LE(view.axis_angle_deg, ranges.max_axis_angle_deg + 1e-6);
  }
}

}  // namespace
}  // namespace wts
