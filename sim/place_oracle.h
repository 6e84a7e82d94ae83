#pragma once
// The place oracle (privileged: it knows the TRUE container pose): a release pose above a container's opening
// with the held object, and the arm configuration reaching it, collision-checked. The default held object and
// its hold poses are shared with the executor.
#include <optional>
#include <string>

#include <Eigen/Core>

#include "core/rng.h"
#include "geometry/objects.h"
#include "geometry/scene.h"
#include "robot/collision.h"
#include "robot/robot_model.h"
#include "sim/grasp_plan.h"

namespace wts {

struct PlaceOracleOptions {
  double drop_height = 0.04;        // held object's bottom this far above the rim (m)
  int num_yaws = 8;                 // tool yaws about the vertical tried
  std::optional<ObjectModel> held;  // the held object; empty = a 5 x 5 x 8 cm box
  // Tool pose in the held object's frame H; empty = TopDownHoldPose, then SideHoldPose (for shelves and
  // cabinets, approaching horizontally away from the robot).
  std::optional<Isometry3> X_HT;
};

struct PlacePlan {
  bool ok = false;
  std::string reason;  // "not_a_container", "ik_failed", "arm_collision:...", "held_collision:..."
  Isometry3 X_WT = Isometry3::Identity();  // tool pose when releasing
  Isometry3 X_WH = Isometry3::Identity();  // held object's pose then
  Eigen::VectorXd q;
};

// The default held object and its grasp (PlaceOracleOptions' empty values).
ObjectModel DefaultHeldObject();
Isometry3 TopDownHoldPose(const ObjectModel& held);  // from above, 2 cm below the top, closing along y_H
Isometry3 SideHoldPose(const ObjectModel& held);     // along +x_H, 2.5 cm below the top, closing along y_H

// The release pose above the opening's centre of scene.objects[container_index] (yaws tried from the
// direction robot base -> container, alternating sides), and its arm configuration, collision-checked with
// the held object attached (its convex parts against the world).
PlacePlan PlacePose(const Scene& scene, int container_index, const RobotModel& model,
                    const CollisionWorld& world, const PlaceOracleOptions& options,
                    const ArmOracleOptions& arm_options, Rng& rng);

}  // namespace wts
