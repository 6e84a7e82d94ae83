#pragma once
// Executing on the TRUE world: following a planned path and running a skill from where it ends, with
// collision monitoring of every robot link (and the held object) against the true scene's convex parts, and
// the Bullet judges deciding the outcome (sim/physics.h).
//
// Collision monitoring: the joint motion between two checked configurations is subdivided so that no point
// of the robot (gripper and held object included) moves more than `check_resolution` (1 cm by default): the
// bound sums, over the joints, |dq_i| times the largest distance from joint i's axis to anything it moves
// (from the model's link lengths, fixed per robot), so an obstacle thinner than 1 cm cannot be stepped
// through. While grasping, the finger links may touch the target; any other contact is a failure named
// "<stage>_collision:<link>:<object>" (stage "path" or "skill"; link "held" for the held object).
//
// The skill loop (30 Hz): render the wrist camera from the current configuration (Embree, with the depth
// noise and segmentation distortion of `noise`, keyed per step), back-project the target's segment, ask the
// skill for a tool twist, map it to joint velocities by damped least squares through the tool Jacobian, cap
// them at the joint velocity limits (the whole vector scaled, so the direction is kept), integrate one
// period, clamp to the joint limits, check the motion. A gripper action ends the loop:
//   * grasp (close): the arm lifts the tool `lift_height` straight up (checked like the approach, the target
//     ignored for the whole robot, since it is being carried), then LiftTest decides "held" or
//     "grasp_slipped" / "empty_grasp";
//   * place (open): DropTest releases the held object at its current pose: "inside" or "missed_container"
//     / "not_at_rest".
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/camera.h"
#include "geometry/objects.h"
#include "geometry/scene.h"
#include "perception/depth_noise.h"
#include "perception/raycaster.h"
#include "robot/collision.h"
#include "robot/robot_model.h"
#include "sim/physics.h"
#include "sim/skill.h"

namespace wts {

// The true world of one scene, built once and shared read-only by every rollout in it (any thread).
class TrueWorld {
 public:
  explicit TrueWorld(const Scene& scene);  // keeps a reference: `scene` must outlive it
  const Scene& scene() const { return scene_; }
  const Raycaster& raycaster() const { return raycaster_; }
  const CollisionWorld& collision() const { return collision_; }
  int target_index() const { return 1; }  // scene.h: objects[1] is the target
  const std::string& target_name() const { return scene_.objects[1].name; }

  struct Parts;  // every convex part as an FCL object (held and carried objects are checked against them)
  const Parts& parts() const { return *parts_; }

 private:
  const Scene& scene_;
  Raycaster raycaster_;
  CollisionWorld collision_;
  std::shared_ptr<const Parts> parts_;
};

// The object the robot holds in the place task, in the tool frame T.
struct HeldObject {
  ObjectModel model;                       // frame H
  Isometry3 X_TH = Isometry3::Identity();  // pose of H in the tool frame
  double width = 0.0;                      // gap between the pads when holding it (m)
};
// sim/place_oracle.h's DefaultHeldObject (5 x 5 x 8 cm box) held from above (TopDownHoldPose).
HeldObject DefaultHeld();
// The held object's bounding box in the tool frame (what the place skill knows of it).
Eigen::AlignedBox3d HeldBoundsT(const HeldObject& held);
// Corners of the bounding boxes of every collision shape of the gripper links (RobotModel::gripper_links:
// body, fingers as the model holds them, wrist camera), in the tool frame T, at the model's home
// configuration (the gripper is rigid in T). For ScriptedSkillOptions::gripper_points_T.
std::vector<Vec3> GripperPointsT(const RobotModel& model);

struct ExecutionOptions {
  double control_rate = 30.0;      // Hz (paper: 30 Hz)
  double check_resolution = 0.01;  // m: largest motion of any robot point between collision checks
  double damping = 0.03;           // damped least squares: J^T (J J^T + damping^2 I)^-1
  double posture_gain = 1.0;       // 1/s: null-space pull towards the start configuration
  double velocity_scale = 1.0;     // joint speeds capped at this x the URDF limits
  double max_skill_time = 10.0;    // s; past it: "skill_timeout"
  // The skill's wrist stream: the robot's wrist camera (RobotModel::wrist_camera_model) at this resolution
  // (a quarter of the D435's 848 x 480).
  int wrist_width = 212, wrist_height = 120;
  NoiseOptions noise;         // depth noise + segmentation distortion of the wrist stream
  double lift_height = 0.10;  // m, arm lift after closing (grasp)
  GripperGeometry gripper;
  LiftOptions lift;  // Bullet lift test (grasp)
  DropOptions drop;  // Bullet drop test (place)
  bool IsValid(std::string* why) const;
};

// `options` with the judges' gripper (the pads, the stroke) the robot's description gives
// (RobotModel::gripper), the rest as given. The Executor applies it to its options.
ExecutionOptions WithRobotGripper(const RobotModel& model, ExecutionOptions options);
// `options` with the scripted skills' gripper (the stroke, the finger and body extents, the body's offset)
// the robot's description gives, and gripper_points_T = GripperPointsT(model) when empty; the rest as given.
ScriptedSkillOptions WithRobotGripper(const RobotModel& model, ScriptedSkillOptions options);

// Outcome of one stage (path or skill). `reason` is "" on success, else e.g. "path_collision:right_l4:shelf".
struct StageResult {
  bool ok = false;
  std::string reason;
  Contact contact;           // the offending pair when a collision ended the stage
  long checks = 0;           // configurations collision-checked
  int steps = 0;             // control steps (skill)
  double ms = 0.0;           // wall time of the stage
  double judge_ms = 0.0;     // of which Bullet (skill)
  std::string judge_detail;  // the judge's final state, a JSON object ("" when no judge ran)
  Eigen::VectorXd q_final;   // where the stage ended
  Isometry3 X_WT_final = Isometry3::Identity();
};

// Per-thread executor for one robot on one true world: owns the colliders and the scratch (buffers reused
// across calls). `model` and `world` must outlive it. For the place task pass the held object: the model's
// fingers should then be closed on it (RobotModel::SetFingerOpening(held.width) on a copy).
class Executor {
 public:
  Executor(const RobotModel& model, const TrueWorld& world, Task task, const HeldObject* held,
           const ExecutionOptions& options = {});
  ~Executor();
  Executor(const Executor&) = delete;
  Executor& operator=(const Executor&) = delete;

  // Is q collision-free in the true world (robot + held object; fingers may touch the target when
  // allow_target_contact)? Fills *contact.
  bool Free(const Eigen::VectorXd& q, bool allow_target_contact, Contact* contact = nullptr);
  // Checks the straight joint-space motion a -> b at check_resolution (b included, a not).
  bool MotionFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b, bool allow_target_contact,
                  Contact* contact = nullptr);

  // Follows the path's waypoints (path.front() is where the robot is).
  StageResult ExecutePath(const std::vector<Eigen::VectorXd>& path);
  // Runs `skill` from q_start and judges it. `key` keys the wrist noise. Throws InputError for a q of the
  // wrong size or outside the limits. When `trajectory` is given it receives the arm configuration at every
  // control step, q_start first, the lift after a grasp included (a copy: the run is the same without it).
  StageResult RunSkill(Skill& skill, const Eigen::VectorXd& q_start, uint64_t key,
                       std::vector<Eigen::VectorXd>* trajectory = nullptr);

  // Largest distance from joint i's axis to anything it moves (m), the subdivision bound. Exposed for tests.
  const Eigen::VectorXd& lever_arms() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace wts
