#include "learning/policy_loss.h"

#include <Eigen/LU>
#include <cmath>

#include "core/error.h"
#include "learning/attention_pooling.h"

namespace wts::learning {

namespace {
constexpr int kMaxGripperPoints = 10000;
constexpr double kMaxCoordinate = 100.0;  // metres (core/bounds.h's rule for coordinates)

template <typename T>
T Sign(T v) {
  return v > 0 ? T(1) : (v < 0 ? T(-1) : T(0));
}

void CheckRigid(const Eigen::Matrix4d& X, const std::string& what) {
  if (!X.allFinite()) throw InputError(what + ": non-finite entry");
  if (X(3, 0) != 0 || X(3, 1) != 0 || X(3, 2) != 0 || X(3, 3) != 1)
    throw InputError(what + ": the last row must be (0 0 0 1)");
  const Eigen::Matrix3d R = X.topLeftCorner<3, 3>();
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err > 1e-6 || R.determinant() <= 0)
    throw InputError(what + ": not a rotation (|R^T R - I| = " + std::to_string(err) +
                     ", det = " + std::to_string(R.determinant()) + ")");
}
}  // namespace

PolicyTarget<double> RelativeTarget(const Eigen::Matrix4d& pose_t, const Eigen::Matrix4d& pose_next,
                                    double gripper) {
  CheckRigid(pose_t, "relative target: pose_t");
  CheckRigid(pose_next, "relative target: pose_next");
  if (!(gripper >= 0 && gripper <= 1))
    throw InputError("relative target: gripper label " + std::to_string(gripper) + " is not in [0, 1]");
  const Eigen::Matrix3d Rt = pose_t.topLeftCorner<3, 3>();
  PolicyTarget<double> out;
  out.rotation = Rt.transpose() * pose_next.topLeftCorner<3, 3>();
  out.translation = Rt.transpose() * (pose_next.topRightCorner<3, 1>() - pose_t.topRightCorner<3, 1>());
  out.gripper = gripper;
  return out;
}

template <typename T>
void ValidateTarget(const PolicyTarget<T>& target, const std::string& what) {
  if (!target.translation.allFinite()) throw InputError(what + ".translation: non-finite entry");
  if (!(target.translation.cwiseAbs().maxCoeff() <= static_cast<T>(kMaxCoordinate)))
    throw InputError(what + ".translation: beyond 100 m");
  if (!target.rotation.allFinite()) throw InputError(what + ".rotation: non-finite entry");
  const Matrix3<T>& R = target.rotation;
  const double err = static_cast<double>((R.transpose() * R - Matrix3<T>::Identity()).cwiseAbs().maxCoeff());
  if (err > 1e-3 || R.determinant() <= 0)
    throw InputError(what + ".rotation: not a rotation (|R^T R - I| = " + std::to_string(err) +
                     ", det = " + std::to_string(static_cast<double>(R.determinant())) + ")");
  if (!(target.gripper >= 0 && target.gripper <= 1))
    throw InputError(what + ".gripper: label " + std::to_string(static_cast<double>(target.gripper)) +
                     " is not in [0, 1]");
}

void PolicyLossOptions::Validate() const {
  const Eigen::Index G = gripper_points.rows();
  if (G < 1 || G > kMaxGripperPoints)
    throw InputError("policy loss: gripper_points has " + std::to_string(G) + " points, expected 1 to " +
                     std::to_string(kMaxGripperPoints));
  for (Eigen::Index g = 0; g < G; ++g)
    if (!gripper_points.row(g).allFinite() || gripper_points.row(g).cwiseAbs().maxCoeff() > kMaxCoordinate)
      throw InputError("policy loss: gripper_points row " + std::to_string(g) +
                       " is not finite or beyond 100 m");
  if (!(std::isfinite(alpha) && alpha >= 0))
    throw InputError("policy loss: alpha " + std::to_string(alpha) + " must be finite and >= 0");
  if (!(std::isfinite(beta) && beta >= 0))
    throw InputError("policy loss: beta " + std::to_string(beta) + " must be finite and >= 0");
  if (!(std::isfinite(pos_weight) && pos_weight > 0))
    throw InputError("policy loss: pos_weight " + std::to_string(pos_weight) + " must be finite and > 0");
}

template <typename T>
T PointMatchingLoss(const Vector3<T>& t, const Matrix3<T>& R, const Vector3<T>& t_star,
                    const Matrix3<T>& R_star, const MatrixN3<T>& points, T scale, Vector3<T>* dt,
                    Matrix3<T>* dR) {
  const Eigen::Index G = points.rows();
  if (G < 1) throw InputError("point-matching loss: no gripper points");
  // r_g = (R - R*) x_g + (t - t*); L = 1/G sum_g |r_g|_1; dL/dr_g = sign(r_g) / G
  const Matrix3<T> dRot = R - R_star;
  const Vector3<T> dTr = t - t_star;
  const T inv_g = T(1) / static_cast<T>(G);
  T sum = 0;
  Vector3<T> gt = Vector3<T>::Zero();
  Matrix3<T> gR = Matrix3<T>::Zero();
  for (Eigen::Index g = 0; g < G; ++g) {
    const Vector3<T> x = points.row(g).transpose();
    const Vector3<T> r = dRot * x + dTr;
    sum += r.cwiseAbs().sum();
    const Vector3<T> s(Sign(r[0]), Sign(r[1]), Sign(r[2]));
    gt += s;
    gR.noalias() += s * x.transpose();
  }
  if (dt != nullptr) *dt = (scale * inv_g) * gt;
  if (dR != nullptr) *dR = (scale * inv_g) * gR;
  return sum * inv_g;
}

template <typename T>
PolicyStepLoss<T> PolicyLoss(const Vector3<T>& t, const Vector6<T>& x, T z, const PolicyTarget<T>& target,
                             const PolicyLossOptions& options, const MatrixN3<T>& points, T scale,
                             Vector3<T>* dt, Vector6<T>* dx, T* dz) {
  PolicyStepLoss<T> l;
  const T alpha = static_cast<T>(options.alpha), beta = static_cast<T>(options.beta);
  const Matrix3<T> R = Rotation6dToMatrix(x);
  Matrix3<T> dR;
  l.pose = PointMatchingLoss(t, R, target.translation, target.rotation, points, scale * alpha, dt,
                             dx != nullptr ? &dR : nullptr);
  if (dx != nullptr) *dx = Rotation6dBackward(x, dR);
  T dbce = 0;
  l.bce = BceWithLogits(z, target.gripper, static_cast<T>(options.pos_weight), &dbce);
  if (dz != nullptr) *dz = scale * beta * dbce;
  l.total = alpha * l.pose + beta * l.bce;
  return l;
}

#define WTS_INSTANTIATE(T)                                                                                  \
  template void ValidateTarget<T>(const PolicyTarget<T>&, const std::string&);                              \
  template T PointMatchingLoss<T>(const Vector3<T>&, const Matrix3<T>&, const Vector3<T>&,                  \
                                  const Matrix3<T>&, const MatrixN3<T>&, T, Vector3<T>*, Matrix3<T>*);      \
  template PolicyStepLoss<T> PolicyLoss<T>(const Vector3<T>&, const Vector6<T>&, T, const PolicyTarget<T>&, \
                                           const PolicyLossOptions&, const MatrixN3<T>&, T, Vector3<T>*,    \
                                           Vector6<T>*, T*);
WTS_INSTANTIATE(float)
WTS_INSTANTIATE(double)
#undef WTS_INSTANTIATE

}  // namespace wts::learning
