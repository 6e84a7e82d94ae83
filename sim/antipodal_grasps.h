#pragma once
// Antipodal grasps of the TRUE target (a privileged oracle: it knows the target mesh and pose, never the
// perception), for validating evaluation scenes and recording demonstrations.
//
// Grasps are antipodal pairs on the target mesh: a sampled surface point, the opposite surface point along
// the inward normal, both normals within a friction cone of the contact axis. Tool frame T (the robot's
// tool_center_point): origin at the contact midpoint, y along the contact axis (finger closing axis),
// z the approach direction. The floating gripper (the links rigidly attached to the tool, fingers opened to
// width + open_margin) is checked with FCL against every scene object's convex parts, the target included
// (only the space between the pads may hold the target), at the grasp pose and along the straight approach
// from the pre-grasp pose. Expected failures are statuses with a reason; misuse throws InputError.
#include <string>
#include <vector>

#include "core/rng.h"
#include "geometry/scene.h"
#include "robot/robot_model.h"

namespace wts {

struct GraspOracleOptions {
  int num_samples = 300;           // surface points sampled on the target (area-weighted)
  int num_directed_samples = 300;  // lines crossing the target with the closing axis perpendicular to a
                                   // preferred approach (in turn: from above, away from the robot, and
                                   // into a structure, see structure_tilts_deg)
  int num_approach_angles = 12;    // approach directions about the contact axis per antipodal pair, evenly
                                   // spaced from the most top-down one (12: top-down and horizontal included)
  double friction_cone_deg = 15.0;        // half-angle between each contact normal and the contact axis
  double clearance = 0.005;               // per side: width <= max_finger_opening - 2 clearance
  double min_width = 0.004;               // thinner pairs are ignored (m)
  double open_margin = 0.02;              // fingers opened to width + this for the collision checks
  double pregrasp_distance = 0.10;        // pre-grasp pose this far back along -z (tool frame)
  double short_pregrasp_distance = 0.05;  // fallback when that approach collides (under a drawer top, a
                                          // board); 0 = none
  int approach_checks = 5;                // poses checked on the approach (pre-grasp included)
  double gripper_margin = 0.0;            // gripper shapes inflated by this much against the world (m)
  int max_grasps = 40;                    // at most this many collision-free grasps returned
  double dedup_distance = 0.01;   // grasps closer than this (m) with approaches within dedup_angle_deg
  double dedup_angle_deg = 15.0;  //   of a better one are dropped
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

}  // namespace wts
