// The behaviour-cloning loss of the policy network (paper, Appendix A; docs/network.md "Policy network"):
//   Loss_BC = alpha Loss_pose(a_eef, a*_eef) + beta BCE(a_grip, a*_grip),
//   Loss_pose(T1, T2) = 1/|X_g| sum_{x in X_g} |T1(x) - T2(x)|_1   (CosyPose's point-matching loss)
// over a fixed set of gripper points X_g (G, 3) given by the caller (end-effector frame, metres). T1 = (t, R)
// with R from the network's 6D output (learning/rotation6d.h), T2 the expert's relative transform
// T_t^{-1} T_{t+1}. The BCE is learning/attention_pooling.h's BceWithLogits (logit form, stable) with the
// positive examples weighted by pos_weight. The L1 gradient at exactly 0 is 0 (torch's sign).
#pragma once

#include <Eigen/Core>
#include <string>

#include "learning/rotation6d.h"
#include "learning/tensor.h"

namespace wts::learning {

template <typename T>
using Vector3 = Eigen::Matrix<T, 3, 1>;

// One step's expert action: the relative transform a*_eef = T_t^{-1} T_{t+1} (translation in metres, R a
// rotation) and the gripper label a*_grip in [0, 1] (1 = closed).
template <typename T>
struct PolicyTarget {
  Vector3<T> translation = Vector3<T>::Zero();
  Matrix3<T> rotation = Matrix3<T>::Identity();
  T gripper = 0;
};

// T_t^{-1} T_{t+1} of two end-effector poses (4x4 rigid transforms in one frame), as a PolicyTarget.
// Throws InputError when a pose is not a finite rigid transform (last row (0 0 0 1), R^T R = I within 1e-6,
// det R > 0) or the label is outside [0, 1].
PolicyTarget<double> RelativeTarget(const Eigen::Matrix4d& pose_t, const Eigen::Matrix4d& pose_next,
                                    double gripper);

// Throws InputError naming the field ("<what>.translation", ".rotation", ".gripper") when the target is not
// finite, its rotation is not orthonormal with det +1 (within 1e-3 per entry) or its label is outside [0, 1].
template <typename T>
void ValidateTarget(const PolicyTarget<T>& target, const std::string& what);

struct PolicyLossOptions {
  MatrixN3<double> gripper_points;  // X_g (G, 3), G >= 1, end-effector frame, metres
  double alpha = 1.0;               // weight of the pose term
  double beta = 1e-3;               // weight of the gripper BCE
  double pos_weight = 10.0;         // weight of the positive (closed) gripper examples in the BCE
  // Throws InputError naming the field: G in [1, 10000], finite points within 100 m, alpha and beta finite
  // and >= 0, pos_weight finite and > 0.
  void Validate() const;
};

// Loss_pose of (t, R) against (t*, R*) over points (G, 3); dt, dR ASSIGNED to scale * dL/d. (when not null).
template <typename T>
T PointMatchingLoss(const Vector3<T>& t, const Matrix3<T>& R, const Vector3<T>& t_star,
                    const Matrix3<T>& R_star, const MatrixN3<T>& points, T scale, Vector3<T>* dt,
                    Matrix3<T>* dR);

template <typename T>
struct PolicyStepLoss {
  T pose = 0;   // Loss_pose
  T bce = 0;    // the weighted BCE of the gripper logit
  T total = 0;  // alpha pose + beta bce
};

// One step's Loss_BC from the network's outputs: translation t (3), 6D rotation x (6, R = Rotation6dToMatrix
// (x)) and gripper logit z. points: X_g in T (options.gripper_points, cast by the caller once). Gradients
// ASSIGNED to scale * dLoss_BC/d. where not null. Throws InputError (rotation6d.h) for a degenerate x.
template <typename T>
PolicyStepLoss<T> PolicyLoss(const Vector3<T>& t, const Vector6<T>& x, T z, const PolicyTarget<T>& target,
                             const PolicyLossOptions& options, const MatrixN3<T>& points, T scale,
                             Vector3<T>* dt, Vector6<T>* dx, T* dz);

}  // namespace wts::learning
