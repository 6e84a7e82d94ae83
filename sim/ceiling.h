#pragma once
// The ceiling of start selection: how good the best start of an evaluation episode could be (`wts ceiling`).
//
// Episode k is `wts eval` episode k up to the choice of start: the same scene, initial observation and
// perceived world (PrepareEpisode). Then N starts are drawn as Naive draws its one (the viewing sampler in
// the perceived world, SampleViewingStarts) from a stream of the ceiling's own, and each start is replayed R
// times as an episode goes on after selection: the plan home -> start in the perceived world (keyed as the
// episode's plan), the path executed on the true world, the skill run and judged by Bullet. The plan and the
// path do not depend on the replay; only the skill's wrist noise does (replay r draws EpisodeSkillKey(key,
// r): replay 0 is the noise the episode itself would draw, so replay 0 of a start is `wts eval`'s outcome for
// a method that chose that start). A plan or path that fails fails every replay with its reason.
//
// A scene "has a ceiling" when one of its starts succeeds in at least CeilingThreshold(R) = ceil(0.8 R) of
// the R replays (4 of 5). Deterministic in (options, seed, episode).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "robot/robot_model.h"
#include "robot/viewing.h"
#include "sim/episode.h"

namespace wts {

struct CeilingOptions {
  EpisodeOptions episode;  // the evaluation's (DefaultEpisodeOptions, validate_scenes)
  int starts = 32;         // N: starts drawn per episode
  int replays = 5;         // R: skill runs per start, each with its own wrist noise
  // Draw the starts from WideViewing(episode.viewing) instead of the episode's sampler (the initial
  // observation keeps the episode's): do starts outside today's ranges matter?
  bool wide = false;
  bool IsValid(std::string* why) const;
};

// The sampler of --wide: the camera from 5 cm nearer to 20 cm farther than `viewing` allows (grasp 0.20-0.70
// m instead of 0.25-0.50; place 0.30-0.75 instead of 0.35-0.55) and its optical axis up to twice as far off
// the target's centroid (20 degrees instead of 10); everything else as `viewing`.
ViewingOptions WideViewing(const ViewingOptions& viewing);

// ceil(0.8 * replays): the successes a start needs for its scene to count as having a ceiling.
int CeilingThreshold(int replays);

struct CeilingStart {
  Eigen::VectorXd q;                   // (nq) rad
  int successes = 0;                   // of the replays
  std::map<std::string, int> reasons;  // failure reason -> replays that ended with it
};

struct CeilingEpisode {
  int env = 1;
  Task task = Task::Grasp;
  int episode = 0;
  uint64_t scene_seed = 0;
  int scene_attempts = 0;
  std::string target_kind;
  // "ok", or why the episode has no starts: "no_valid_scene", "target_not_visible", "no_start_found".
  std::string status;
  int replays = 0;
  std::vector<CeilingStart> starts;  // in draw order (fewer than requested when the sampler ran out)
  int Best() const;                  // max successes over the starts (0 without starts)
  bool Ceiling() const { return Best() >= CeilingThreshold(replays); }
  bool AnySuccess() const { return Best() > 0; }
  // One line: method "ceiling", env, task, episode, scene_seed, scene_attempts, target_kind, status, replays,
  // starts_drawn, starts [{q, successes, reasons}], best, ceiling, any_success. No timings: the line is a
  // function of the flags only.
  std::string ToJson() const;
};

// Episode `episode` of the ceiling run with evaluation seed `seed` (model.X_WB must be RobotBasePose()).
CeilingEpisode RunCeilingEpisode(const RobotModel& model, const CeilingOptions& options, uint64_t seed,
                                 int episode);

}  // namespace wts
