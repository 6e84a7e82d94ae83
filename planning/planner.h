#pragma once
// Joint-space motion planning with OMPL's RRT-Connect against the PERCEIVED world only (the observation's
// cuboids + OcTree, with a safety margin; never the true scene), path shortcutting, and a time
// parameterisation at the joint velocity limits. Expected failures are statuses with a reason
// (never exceptions); misuse (wrong q size, NaN) throws InputError.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "robot/collision.h"
#include "robot/robot_model.h"

namespace wts {

enum class PlanStatus { Solved, InvalidStart, InvalidGoal, Timeout, Failed };
const char* ToString(PlanStatus status);

struct PlanOptions {
  // The budget of one RRT-Connect run is counted in validity checks, not seconds, so that the same inputs
  // give the same result however loaded the machine is (a wall-clock budget made the planner the one
  // time-dependent step of an episode). bench_plan measures 199k checks/s against env-6 perceived worlds
  // with leaf boxes (what episodes use) and 68k/s with the OcTree on one core of this machine kind: this
  // budget is ~0.5 s and ~1.5 s of planning there (docs/benchmarks.md).
  long max_checks = 100000;
  double timeout = 10.0;        // s: a wall-clock safety net per run only, far above what max_checks
                                // takes; when it fires first the result depends on timing (the reason
                                // says so). Simplification is not included.
  double margin = 0.01;         // m added around the robot's shapes for validity
  double resolution = 0.01;     // motion check resolution, as a fraction of the joint-space extent
                                // (OMPL's longest valid segment fraction)
  double range = 0.0;           // RRT-Connect step (0 = OMPL's default)
  bool simplify = true;         // random shortcuts + redundant-waypoint removal (our own, keyed by seed;
                                // OMPL's PathSimplifier draws from a process-seeded RNG)
  int shortcut_attempts = 100;  // random waypoint pairs tried when simplifying
  uint64_t seed = 0;            // all sampling is keyed by it: same inputs, same path
  double max_step = 0.05;       // rad: the returned path is interpolated to at most this per joint
  double verify_step = 0.025;   // rad (L2): the returned (interpolated) path is checked again at
                                // min(this, the resolution's segment length); 0 = the resolution's
  int resolution_retries = 2;   // if the interpolated path fails that check, replan at half resolution
  bool IsValid(std::string* why) const;
};

struct PlanResult {
  PlanStatus status = PlanStatus::Failed;
  std::string reason;                 // e.g. "goal in collision: right_l5 with cuboid_3"
  std::vector<Eigen::VectorXd> path;  // from start to goal, collision-free at the check resolution
  double plan_ms = 0, simplify_ms = 0;
  long validity_checks = 0;
  int attempts = 0;  // RRT-Connect runs (> 1 when the final check made it replan finer)
};

// The world is the perceived one; `options.margin` inflates the robot.
PlanResult PlanPath(const RobotModel& model, const CollisionWorld& perceived, const Eigen::VectorXd& from,
                    const Eigen::VectorXd& to, const PlanOptions& options = {});

// A time-stamped joint trajectory: piecewise linear in q, each segment at the fastest speed that keeps every
// joint within velocity_scale x its velocity limit.
struct Trajectory {
  std::vector<double> t;           // (N) seconds, t[0] = 0
  std::vector<Eigen::VectorXd> q;  // (N)
  double Duration() const { return t.empty() ? 0.0 : t.back(); }
  Eigen::VectorXd At(double time) const;  // linear interpolation, clamped to the ends
};
Trajectory TimeParameterize(const RobotModel& model, const std::vector<Eigen::VectorXd>& path,
                            double velocity_scale = 1.0);

}  // namespace wts
