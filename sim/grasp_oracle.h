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
#include <cstdint>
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
                                       // preferred approach (in turn: from above, away from the robot, and
                                       // into a structure, see structure_tilts_deg)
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
  // Targets inside a structure (drawer, shelf: the target's support belongs to a Role::Structure object):
  // preferred approaches also go in through the open front, along the structure's +x (horizontal) tilted down
  // by each of these angles; directed samples and approach directions are added for them, and the score
  // gains inward_weight * (approach . horizontal inward direction).
  std::vector<double> structure_tilts_deg = {0.0, 15.0, 30.0, 45.0};
  double inward_weight = 0.5;
  // Per antipodal pair, besides the num_approach_angles evenly spaced approaches: the approach perpendicular
  // to the contact axis nearest to each preferred approach, when within this angle of it.
  double preferred_match_deg = 45.0;
  // Also pair a contact with the LAST surface crossing along the closing line (the outside of a hollow mug,
  // cup or bowl, closing over its cavity), not only with the first one (across its wall).
  bool outer_pairs = true;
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
  int ik_attempts = 6;                 // per pose: one SolveIk call from the previous pose's configuration (home
                                       // for the first), one from each posture seed (below), then
                                       // ik_attempts - 1 alternately from home + k seed_spread N(0, 1) per joint
                                       // and uniform in the limits, until a solution passes the collision checks
  double seed_spread = 0.4;            // rad
  // Posture seeds, tried (after the first seed, before the random ones) for every pose: joint vectors whose
  // first joint is RELATIVE to the azimuth of the tool target about the base's z axis (entries whose size is
  // not the model's nq are skipped). The defaults are Sawyer postures (elbow up, forearm down, hand pitched
  // into a structure) that were collision-free for most pre-grasps in drawers and shelves: random seeds
  // rarely find them (most random IK solutions put right_l1 into the base or the wrist into the boards).
  std::vector<std::vector<double>> posture_seeds = {
      {0.23, -0.48, 1.49, -1.96, 2.33, -1.91, 0.07},
      {0.80, -0.80, 1.32, -1.98, -1.36, 0.98, -2.76},
      {-0.89, -0.92, 0.82, 2.60, 0.11, -0.97, -1.93},
      {-0.09, 0.49, -1.10, -1.45, 2.98, -2.52, 3.44},
  };
  double lift_height = 0.10;           // m straight up after closing
  // When that lift collides (a target under a drawer top or the next shelf board, its clear height small):
  // straight up by lift_height - k lift_step down to min_lift_height, then backing out retreat_distance along
  // the approach reversed (its horizontal part) while rising min_lift_height. Every lift is checked like the
  // full one (arm at the end and along the joint-space segment from the grasp, the carried target against the
  // other objects). 0 = none of these fallbacks (min_lift_height) / no retreat (retreat_distance).
  double min_lift_height = 0.03;
  double lift_step = 0.02;
  double retreat_distance = 0.10;
  bool check_held = true;              // the carried target (rigid in the tool) checked along the lift
  int interpolation_checks = 4;        // joint-space configurations checked per segment (below)
  // The approach (pre-grasp -> grasp) and the lift are first TRACKED: the straight tool line in track_steps
  // steps, each step's IK from the previous solution without restarts, every joint-space segment checked with
  // interpolation_checks configurations. If that fails: IK for the end pose from any seed, the single joint-
  // space segment to it checked the same way. 0 = no tracking.
  int track_steps = 4;
  // When the arm fails at the grasp's pre-grasp pose or on the approach from it: the same with the pre-grasp
  // this far back along the approach instead (within the floating gripper's checked approach), if shorter.
  // 0 = none.
  double short_pregrasp_distance = 0.05;
  double margin = 0.0;                 // robot shapes inflated against the world (m)
};

enum class LiftKind : uint8_t { Up, ShortUp, Retreat };  // lift_height up; less; backing out (see above)

struct ArmGraspPlan {
  bool ok = false;
  std::string reason;                  // "", "ik_failed:pregrasp", "arm_collision:<link>:<object>", ...
  std::string stage;                   // where it failed: "pregrasp", "grasp", "lift"; "" when ok
  Grasp grasp;
  Eigen::VectorXd q_pregrasp, q_grasp, q_lift;
  // The checked joint-space polylines (both ends included): q_pregrasp ... q_grasp and q_grasp ... q_lift.
  std::vector<Eigen::VectorXd> approach_path, lift_path;
  LiftKind lift = LiftKind::Up;        // which lift q_lift reaches
  Isometry3 X_WT_lift = Isometry3::Identity();  // its tool pose
};

// IK for the pre-grasp, grasp and lift tool poses (the model's X_WB must be the robot's base pose), each
// collision-checked on `world` (the TRUE world: CollisionWorld::FromScene(scene)): the pre-grasp against
// everything, the grasp and lift ignoring the target for the gripper links (the floating check covered them)
// while the other links are still checked against it; the approach and the lift along their joint-space
// polylines (approach_path, lift_path), the lift also with the target carried rigidly by the tool checked
// against every other object. If the pre-grasp or the approach fails, the short pre-grasp is tried; if the
// full straight lift fails, the fallback lifts (ArmOracleOptions) in order.
//
// NOTE: a plan with a fallback lift (lift != LiftKind::Up) proves the grasp reachable and liftable clear of
// the structure, not that the 10 cm straight lift of sim/execution (ExecutionOptions::lift_height) is.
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
  // A plan whose lift is a fallback (ArmOracleOptions: shorter, or backing out) is kept, but up to this many
  // further grasps (within the first K) are tried for one with the full straight lift, which wins.
  int full_lift_tries = 5;
  uint64_t seed = 0;                   // the oracle's own stream: Rng({scene.seed, seed, ...})
};

struct OracleResult {
  bool feasible = false;
  std::string reason;                  // "" when feasible; else the last failure ("no_antipodal_grasp", ...)
  int grasps_found = 0, grasps_tried = 0;
  std::vector<std::string> failures;   // grasp task: "<stage>/<reason>" of each failed tried grasp, in order
  ArmGraspPlan grasp_plan;             // grasp task, when feasible
  PlacePlan place_plan;                // place task
};

// Grasp task: some of the first K grasps is reachable and collision-free. Place task: the place pose is.
// model.X_WB must be RobotBasePose(). Deterministic: (scene, options) -> same result.
OracleResult ValidateScene(const Scene& scene, const RobotModel& model, const ValidateOptions& options = {});

}  // namespace wts
