#pragma once
// A priori skills (paper: "skills acquired in an open, obstacle-free scene"): closed-loop controllers that
// see only the wrist camera's segmented TARGET points and the robot's own state, and know nothing of
// obstacles. They output a Cartesian twist of the tool frame at 30 Hz and, once, a gripper action (close /
// open) that ends the closed loop (paper, Appendix A: "When the skill predicts a_grip, the closed-loop skill
// execution is stopped, and the gripper closes or opens").
//
// Two scripted skills live here; behaviour-cloned policies implement the same interface.
//   * Grasp: approach along the viewing direction the skill starts with (from the tool centre point to the
//     centroid of the visible target points), closing axis chosen in the plane normal to the approach where
//     the visible target is narrowest (preferring a horizontal axis), tool centre point driven to a grasp
//     depth limited by the fingers' length past the visible front and kept above the target's lowest visible
//     point (the support the skill learned in open scenes); stop, close.
//   * Place (the gripper holds an object): the tool approaches along the starting viewing direction (no
//     shallower than min_release_elevation); the release pose puts the held object's lowest corner
//     `drop_height` above the container's highest visible points, its centre over the rim circle's centre
//     (else the visible box's); hover back along the approach first, then in; stop, open.
// Both freeze their estimate once the target comes within freeze_distance of the camera (the D435 sees
// nothing nearer than 17 cm, so the final approach is blind, as an LSTM skill's memory would be).
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/transform.h"

namespace wts {

using Vec6 = Eigen::Matrix<double, 6, 1>;

// What the skill sees at one control step.
struct SkillObservation {
  const std::vector<Eigen::Vector3f>* target_points_W =
      nullptr;                             // wrist camera, segmented target, world frame
  Isometry3 X_WC = Isometry3::Identity();  // wrist camera pose (the robot knows its own kinematics)
  Isometry3 X_WT = Isometry3::Identity();  // tool (centre point) pose
  double time = 0.0;                       // s since the skill started
};

enum class GripperCommand { None, Close, Open };

struct SkillAction {
  Vec6 twist_W = Vec6::Zero();                    // (v; w) of the tool centre point in W, m/s and rad/s
  GripperCommand gripper = GripperCommand::None;  // != None ends the closed loop
  bool give_up = false;                           // the skill cannot proceed (e.g. it never saw the target)
  std::string reason;  // with give_up: "target_not_visible", "target_too_wide", ...
};

class Skill {
 public:
  virtual ~Skill() = default;
  virtual std::string Name() const = 0;  // "grasp" | "place" (| "bc-grasp" ...)
  virtual void Reset() = 0;              // before every rollout
  virtual SkillAction Act(const SkillObservation& observation) = 0;
};

struct ScriptedSkillOptions {
  double max_speed = 0.20;            // m/s of the tool centre point
  double max_angular_speed = 1.2;     // rad/s
  double gain = 3.0;                  // 1/s: proportional gain on the pose error (before the caps)
  double position_tolerance = 0.004;  // m: the gripper action fires within these of the goal
  double rotation_tolerance = 0.05;   // rad
  double stall_position = 0.012;      // m: ... or, this near the goal, no progress for stall_time
  double stall_rotation = 0.15;       // rad
  double stall_time = 0.4;            // s
  int min_points = 15;                // fewer visible target points = not seen this step
  double max_blind_time = 0.3;        // s without a first sighting -> give up ("target_not_visible")
  double freeze_distance = 0.26;      // m: the estimate is frozen once a target point is this near the
                                      // camera (closer in, its 17 cm minimum range clips the near side)
  // Grasp
  double max_opening = 0.085;        // gripper stroke (m)
  double width_clearance = 0.0;      // visible width + 2 x this must fit in the stroke
  double finger_reach = 0.036;       // m the tool centre point may pass the visible front of the target
  double support_clearance = 0.012;  // m: lowest gripper point above the lowest visible target point
  // Points whose convex hull covers the open gripper (links, fingers, wrist camera), in the tool frame T:
  // the grasp keeps the lowest of them support_clearance over the target's lowest visible point.
  // GripperPointsT(model) (sim/execution.h) fills it from the robot's collision shapes; empty = the box
  // approximation of the two fields below.
  std::vector<Eigen::Vector3d> gripper_points_T;
  double gripper_half_height = 0.02;   // pad extent along the approach, half (m) (2F-85: 37.5 mm pads)
  double gripper_half_length = 0.025;  // pad + finger extent along tool x, half (m)
  double pregrasp_distance = 0.06;     // m: the tool reaches the approach line this far back first
  int closing_axis_samples = 18;       // candidate closing axes over 180 degrees
  double palm_half_width = 0.0424;     // m: the gripper body's half extent along the closing axis, ...
  double palm_half_length = 0.0375;    // ... and along tool x (the 2F-85 body envelope)
  double palm_offset = 0.045;          // m from the body's front face to the tool centre point, along z
  double palm_clearance = 0.006;       // m the body stops short of the visible surface ahead of it
  double extreme_band = 0.006;         // m: points this near an extreme along the closing axis place the
                                       // pads' centre across their width
  double tall_height = 0.12;           // m: targets taller than this (visible extent) are approached ...
  double max_tall_elevation = 0.61;    // rad (35 deg): ... no steeper than this below the horizontal
  double approach_tilt_step = 0.26;    // rad (15 deg): approach tilts towards straight down tried ...
  double max_approach_tilt = 1.05;     // rad (60 deg): ... up to this, when the target is too wide
  // Place
  double drop_height = 0.03;            // m: held object's bottom above the container's top
  double rim_band = 0.015;              // m: visible container points this near the top are the rim
  double max_rim_radius = 0.3;          // m: a larger fitted rim circle is implausible (box centre used)
  int rim_ransac_iterations = 200;      // point triples tried for the rim circle (0: box centre only)
  double hover_height = 0.12;           // m: first to this far back along the approach, then in
  double min_release_elevation = 0.26;  // rad (15 deg, the viewing sampler's lowest): the release
                                        // approach (the starting view direction) no shallower than this
  Eigen::AlignedBox3d held_bounds_T;    // held object's bounding box in the tool frame T (place only)
  bool IsValid(std::string* why) const;
};

// Both throw InputError for invalid options (the place skill also for an empty held_bounds_T).
std::unique_ptr<Skill> MakeScriptedGraspSkill(const ScriptedSkillOptions& options = {});
std::unique_ptr<Skill> MakeScriptedPlaceSkill(const ScriptedSkillOptions& options);

}  // namespace wts
