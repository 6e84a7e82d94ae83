#pragma once
// Viewing configurations: where the wrist camera looks at the target from a distance the skill expects and
// the robot collides with nothing (paper: Training; Appendix B.3). Used for the training rollouts, for the
// Naive baseline and for the optimiser's starts. Camera poses are sampled around the target and solved
// with IK, rather than rejection-sampling joint space.
#include <vector>

#include <Eigen/Core>

#include "core/rng.h"
#include "geometry/camera.h"
#include "perception/cuboid.h"
#include "robot/collision.h"
#include "robot/ik.h"
#include "robot/kinematics.h"

namespace wts {

struct ViewingOptions {
  double min_distance = 0.25, max_distance = 0.50;  // camera centre to target centroid (m)
  double max_axis_angle_deg = 10.0;  // angle between the optical axis and the direction to the centroid
  double min_in_image = 0.9;         // fraction of target points that must project inside the image
  double min_elevation_deg = 15.0;   // camera at least this far above the target's horizontal plane
  int wrist_width = 424, wrist_height = 240;  // the resolution the wrist camera (the robot's) is checked at
  int max_attempts = 60;                      // camera poses tried per requested configuration
  // Line of sight: with occluders given (the perceived cuboids), at least min_visible of up to 24 target
  // points (evenly strided) must be seen from the camera centre without the segment crossing an occluder
  // (the table and target cuboids are ignored, and so are boxes containing the point itself; the segment's
  // last 1.5 cm too, where it meets the surface).
  std::vector<Cuboid> occluders;
  double min_visible = 0.5;
  int home_seeds = 2;             // IK first from home + home_seed_spread N(0, 1) per joint (no restarts)
  double home_seed_spread = 0.3;  // rad
  IkOptions ik;
  bool IsValid(std::string* why) const;
};

// How well configuration q views the target (after ForwardKinematics).
struct ViewQuality {
  double distance = 0;  // m
  double axis_angle_deg = 0;
  double in_image = 0;  // fraction of target points inside the wrist image
  double visible = 1;   // fraction of checked target points in line of sight (1 without occluders)
  bool ok = false;      // all within the options' ranges
};
ViewQuality EvaluateView(const RobotModel& model, const RobotData& data,
                         const std::vector<Eigen::Vector3f>& target_points_W, const ViewingOptions& options);

// Up to n configurations (fewer if the attempts run out), each viewing the target and collision-free for
// `collider` (which names the world: true for rollouts, perceived for deployment). Deterministic in rng.
// Throws InputError for an empty target cloud or invalid options.
std::vector<Eigen::VectorXd> SampleViewingConfigurations(const RobotModel& model, RobotCollider& collider,
                                                         const std::vector<Eigen::Vector3f>& target_points_W,
                                                         int n, Rng& rng, const ViewingOptions& options = {});

}  // namespace wts
