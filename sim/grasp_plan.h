#pragma once
// The arm's plan for an antipodal grasp in the TRUE world (a privileged oracle): IK for the pre-grasp, grasp
// and lift tool poses, each collision-checked, and the joint-space approach and lift between them. Expected
// failures are a plan with a reason; misuse throws InputError.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/rng.h"
#include "geometry/scene.h"
#include "robot/collision.h"
#include "robot/ik.h"
#include "robot/kinematics.h"
#include "robot/robot_model.h"
#include "sim/antipodal_grasps.h"

namespace wts {

struct ArmOracleOptions {
  IkOptions ik;              // restarts within SolveIk
  int ik_attempts = 6;       // per pose: one SolveIk call from the previous pose's configuration (home
                             // for the first), one from each posture seed (below), then
                             // ik_attempts - 1 alternately from home + k seed_spread N(0, 1) per joint
                             // and uniform in the limits, until a solution passes the collision checks
  double seed_spread = 0.4;  // rad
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
  double lift_height = 0.10;  // m straight up after closing
  // When that lift collides (a target under a drawer top or the next shelf board, its clear height small):
  // straight up by lift_height - k lift_step down to min_lift_height, then backing out retreat_distance along
  // the approach reversed (its horizontal part) while rising min_lift_height. Every lift is checked like the
  // full one (arm at the end and along the joint-space segment from the grasp, the carried target against the
  // other objects). 0 = none of these fallbacks (min_lift_height) / no retreat (retreat_distance).
  double min_lift_height = 0.03;
  double lift_step = 0.02;
  double retreat_distance = 0.10;
  bool check_held = true;        // the carried target (rigid in the tool) checked along the lift
  int interpolation_checks = 4;  // joint-space configurations checked per segment (below)
  // The approach (pre-grasp -> grasp) and the lift are first TRACKED: the straight tool line in track_steps
  // steps, each step's IK from the previous solution without restarts, every joint-space segment checked with
  // interpolation_checks configurations. If that fails: IK for the end pose from any seed, the single joint-
  // space segment to it checked the same way. 0 = no tracking.
  int track_steps = 4;
  // When the arm fails at the grasp's pre-grasp pose or on the approach from it: the same with the pre-grasp
  // this far back along the approach instead (within the floating gripper's checked approach), if shorter.
  // 0 = none.
  double short_pregrasp_distance = 0.05;
  double margin = 0.0;  // robot shapes inflated against the world (m)
};

enum class LiftKind : uint8_t { Up, ShortUp, Retreat };  // lift_height up; less; backing out (see above)

struct ArmGraspPlan {
  bool ok = false;
  std::string reason;  // "", "ik_failed:pregrasp", "arm_collision:<link>:<object>", ...
  std::string stage;   // where it failed: "pregrasp", "grasp", "lift"; "" when ok
  Grasp grasp;
  Eigen::VectorXd q_pregrasp, q_grasp, q_lift;
  // The checked joint-space polylines (both ends included): q_pregrasp ... q_grasp and q_grasp ... q_lift.
  std::vector<Eigen::VectorXd> approach_path, lift_path;
  LiftKind lift = LiftKind::Up;                 // which lift q_lift reaches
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
                              const CollisionWorld& world, const Grasp& grasp,
                              const ArmOracleOptions& options, Rng& rng);

}  // namespace wts
