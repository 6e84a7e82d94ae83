#pragma once
// Privileged grasp and place oracles: they know the TRUE target mesh and pose (never the perception). Used to
// validate evaluation scenes (paper: "All evaluation environments are also validated using an oracle
// planner") and to record demonstrations.
//
// Grasps are antipodal pairs on the target mesh: a sampled surface point, the opposite surface point along
// the inward normal, both normals within a friction cone of the contact axis. Tool frame T (the robot's
// tool_center_point): origin at the contact midpoint, y along the contact axis (finger closing axis),
// z the approach direction. The floating gripper (the links rigidly attached to the tool, fingers opened to
// width + open_margin) is checked with FCL against every scene object's convex parts, the target included
// (only the space between the pads may hold the target), at the grasp pose and along the straight approach
// from the pre-grasp pose. Expected failures are statuses with a reason; misuse throws InputError.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/collision.h"
#include "geometry/kinematics.h"
#include "geometry/objects.h"
#include "geometry/rng.h"
#include "geometry/robot_model.h"
#include "geometry/scene.h"

namespace wts {

struct GraspOracleOptions {
  int num_samples = 300;               // surface points sampled on the target (area-weighted)
  int num_directed_samples = 300;      // lines crossing the target with the closing axis perpendicular to a
                                       // preferred approach (alternately from above / away from the robot)
  int num_approach_angles = 12;        // approach directions about the contact axis per antipodal pair, evenly
                                       // spaced from the most top-down one (12: top-down and horizontal included)
  double friction_cone_deg = 15.0;     // half-angle between each contact normal and the contact axis
  double clearance = 0.005;            // per side: width <= max_finger_opening - 2 clearance
  double min_width = 0.004;            // thinner pairs are ignored (m)
  double open_margin = 0.02;           // fingers opened to width + this for the collision checks
  double pregrasp_distance = 0.10;     // pre-grasp pose this far back along -z (tool frame)
  double short_pregrasp_distance = 0.05;  // fallback when that approach collides (under a drawer top, a board);
                                          // 0 = none
  int approach_checks = 5;             // poses checked on the approach (pre-grasp included)
  double gripper_margin = 0.0;         // gripper shapes inflated by this much against the world (m)
  int max_grasps = 40;                 // at most this many collision-free grasps returned
  double dedup_distance = 0.01;        // grasps closer than this (m) with approaches within dedup_angle_deg
  double dedup_angle_deg = 15.0;       //   of a better one are dropped
  // Score = antipodal_weight * cos(worst normal angle) + top_weight * (approach . -z_W)
  //       + side_weight * (approach . horizontal direction from the robot base to the grasp)
  //       + camera_up_weight * (x_T . z_W)   (the wrist camera sits on +x_T: prefer it up, off the support).
  // Both closing directions (y_T = +-contact axis) are candidates.
  double antipodal_weight = 0.5, top_weight = 1.0, side_weight = 0.5, camera_up_weight = 0.05;
  std::vector<std::string> finger_links = {"left_finger", "right_finger"};  // moved to the opening
  bool IsValid(std::string* why) const;
};

struct Grasp {
  Isometry3 X_WT = Isometry3::Identity();           // tool pose at the grasp
  Isometry3 X_WT_pregrasp = Isometry3::Identity();  // pregrasp_distance back along the approach
  double width = 0.0;                               // distance between the contacts (m)
  double score = 0.0;
  Vec3 p_W_contact[2] = {Vec3::Zero(), Vec3::Zero()};  // contact points
  Vec3 n_W_contact[2] = {Vec3::Zero(), Vec3::Zero()};  // outward surface normals there
};

// Collision-free antipodal grasps of scene.objects[target_index], best first. Deterministic in rng's state.
// Throws InputError for a bad index or invalid options.
std::vector<Grasp> FindAntipodalGrasps(const Scene& scene, int target_index, const RobotModel& model,
                                       const GraspOracleOptions& options, Rng& rng);

// The floating gripper at tool pose X_WT with the pads `opening` apart: true if any of its shapes intersects
// a convex part of the scene (all objects). Fills *object with the object's name if given. Exposed for tests.
bool GripperInCollision(const Scene& scene, const RobotModel& model, const Isometry3& X_WT, double opening,
                        const GraspOracleOptions& options, std::string* object = nullptr);

// ---- with the arm ---------------------------------------------------------------------------------------
struct ArmOracleOptions {
  IkOptions ik;                        // restarts within SolveIk
  int ik_attempts = 6;                 // SolveIk calls per pose (the first seeded from the previous pose, the
                                       // others alternately from home + k seed_spread N(0, 1) per joint and
                                       // uniform in the limits) until a solution passes the collision checks
  double seed_spread = 0.4;            // rad
  double lift_height = 0.10;           // m straight up after closing
  int interpolation_checks = 4;        // joint-space configurations checked between pre-grasp and grasp
  double margin = 0.0;                 // robot shapes inflated against the world (m)
};

struct ArmGraspPlan {
  bool ok = false;
  std::string reason;                  // "", "ik_failed:pregrasp", "arm_collision:<link>:<object>", ...
  Grasp grasp;
  Eigen::VectorXd q_pregrasp, q_grasp, q_lift;
};

// IK for the pre-grasp, grasp and lift tool poses (the model's X_WB must be the robot's base pose), each
// collision-checked on `world` (the TRUE world: CollisionWorld::FromScene(scene)): the pre-grasp against
// everything, the grasp and lift ignoring the target for the gripper links (the floating check covered them)
// while the other links are still checked against it.
ArmGraspPlan PlanGraspWithArm(const Scene& scene, int target_index, const RobotModel& model,
                              const CollisionWorld& world, const Grasp& grasp, const ArmOracleOptions& options,
                              Rng& rng);

// ---- placing --------------------------------------------------------------------------------------------
struct PlaceOracleOptions {
  double drop_height = 0.04;           // held object's bottom this far above the rim (m)
  int num_yaws = 8;                    // tool yaws about the vertical tried
  std::optional<ObjectModel> held;     // the held object; empty = a 5 x 5 x 8 cm box
  // Tool pose in the held object's frame H; empty = TopDownHoldPose, then SideHoldPose (for shelves and
  // cabinets, approaching horizontally away from the robot).
  std::optional<Isometry3> X_HT;
};

struct PlacePlan {
  bool ok = false;
  std::string reason;                  // "not_a_container", "ik_failed", "arm_collision:...", "held_collision:..."
  Isometry3 X_WT = Isometry3::Identity();  // tool pose when releasing
  Isometry3 X_WH = Isometry3::Identity();  // held object's pose then
  Eigen::VectorXd q;
};

// The default held object and its grasp (PlaceOracleOptions' empty values).
ObjectModel DefaultHeldObject();
Isometry3 TopDownHoldPose(const ObjectModel& held);  // from above, 2 cm below the top, closing along y_H
Isometry3 SideHoldPose(const ObjectModel& held);     // along +x_H, 2.5 cm below the top, closing along y_H

// The release pose above the opening's centre of scene.objects[container_index] (yaws tried from the
// direction robot base -> container, alternating sides), and its arm configuration, collision-checked with the held object attached (its convex parts against the world).
PlacePlan PlacePose(const Scene& scene, int container_index, const RobotModel& model, const CollisionWorld& world,
                    const PlaceOracleOptions& options, const ArmOracleOptions& arm_options, Rng& rng);

// ---- scene validation -----------------------------------------------------------------------------------
struct ValidateOptions {
  GraspOracleOptions grasp;
  ArmOracleOptions arm;
  PlaceOracleOptions place;
  int max_grasps_tried = 15;           // K: the first K grasps are tried with the arm
  uint64_t seed = 0;                   // the oracle's own stream: Rng({scene.seed, seed, ...})
};

struct OracleResult {
  bool feasible = false;
  std::string reason;                  // "" when feasible; else the last failure ("no_antipodal_grasp", ...)
  int grasps_found = 0, grasps_tried = 0;
  ArmGraspPlan grasp_plan;             // grasp task, when feasible
  PlacePlan place_plan;                // place task
};

// Grasp task: some of the first K grasps is reachable and collision-free. Place task: the place pose is.
// model.X_WB must be RobotBasePose(). Deterministic: (scene, options) -> same result.
OracleResult ValidateScene(const Scene& scene, const RobotModel& model, const ValidateOptions& options = {});

}  // namespace wts
