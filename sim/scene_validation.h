#pragma once
// Validation of evaluation scenes by the privileged oracles (paper: "All evaluation environments are also
// validated using an oracle planner"): the grasp task needs a reachable, liftable antipodal grasp of the
// target, the place task a reachable release pose above the container.
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/scene.h"
#include "robot/robot_model.h"
#include "sim/antipodal_grasps.h"
#include "sim/grasp_plan.h"
#include "sim/place_oracle.h"

namespace wts {

struct ValidateOptions {
  GraspOracleOptions grasp;
  ArmOracleOptions arm;
  PlaceOracleOptions place;
  int max_grasps_tried = 15;  // K: the first K grasps are tried with the arm
  // A plan whose lift is a fallback (ArmOracleOptions: shorter, or backing out) is kept, but up to this many
  // further grasps (within the first K) are tried for one with the full straight lift, which wins.
  int full_lift_tries = 5;
  uint64_t seed = 0;  // the oracle's own stream: Rng({scene.seed, seed, ...})
};

struct OracleResult {
  bool feasible = false;
  std::string reason;  // "" when feasible; else the last failure ("no_antipodal_grasp", ...)
  int grasps_found = 0, grasps_tried = 0;
  std::vector<std::string> failures;  // grasp task: "<stage>/<reason>" of each failed tried grasp, in order
  ArmGraspPlan grasp_plan;            // grasp task, when feasible
  PlacePlan place_plan;               // place task
};

// Grasp task: some of the first K grasps is reachable and collision-free. Place task: the place pose is.
// model.X_WB must be RobotBasePose(). Deterministic: (scene, options) -> same result.
OracleResult ValidateScene(const Scene& scene, const RobotModel& model, const ValidateOptions& options = {});

// The grasp oracle's check of one object for an object set (geometry/object_set.h): the collision-free
// antipodal grasps (of the floating gripper of `model`, at most options.max_grasps) of `object` standing
// upright alone on the open table (ObjectOnTable), drawn from the stream `key`. Deterministic.
int CountTableGrasps(const ObjectModel& object, const RobotModel& model, uint64_t key,
                     const GraspOracleOptions& options = {});

}  // namespace wts
