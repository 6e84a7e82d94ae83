#pragma once
// Inverse kinematics: damped least squares (Levenberg-Marquardt) from a seed and random restarts, within the
// joint limits, for a frame fixed to a link.
#include <string>

#include <Eigen/Core>

#include "robot/kinematics.h"
#include "robot/robot_model.h"

namespace wts {

enum class IkStatus { Converged, MaxIterations, JointLimits, Unreachable };
const char* ToString(IkStatus status);

struct IkOptions {
  int max_iterations = 150;
  int restarts = 8;                                     // random restarts after the first attempt from q_seed
  double position_tolerance = 1e-4;                     // m
  double rotation_tolerance = 1e-3;                     // rad
  double damping = 1e-2;                                // Levenberg-Marquardt damping (scaled by the error)
  double position_weight = 1.0, rotation_weight = 0.3;  // rotation error in rad counts as this many metres
  bool use_rotation = true;                             // false: position only
  // Optional: only the optical axis (frame z) direction is constrained, roll about it is free.
  bool free_roll = false;
  bool IsValid(std::string* why) const;
};

struct IkResult {
  IkStatus status = IkStatus::MaxIterations;
  Eigen::VectorXd q;
  double position_error = 0, rotation_error = 0;
  int iterations = 0;
};

class Rng;
// Solves X_WL(q) * X_LF = X_WF_target for `link` with the frame offset X_LF, within joint limits.
IkResult SolveIk(const RobotModel& model, RobotData* data, int link, const Isometry3& X_LF,
                 const Isometry3& X_WF_target, const Eigen::VectorXd& q_seed, Rng& rng,
                 const IkOptions& options = {});

}  // namespace wts
