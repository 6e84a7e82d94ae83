#include "optimize/synthetic_objectives.h"

#include <cmath>

#include "core/error.h"

namespace wts {

double QuadraticObjective::Evaluate(const Eigen::VectorXd& q, Eigen::VectorXd* grad) const {
  // s = -|e|^2, e = q - q*;  ds/dq = -2 e.
  if (grad) *grad = -2.0 * (q - q_star_);
  return -(q - q_star_).squaredNorm();
}

PointGoalObjective::PointGoalObjective(const RobotModel& model, int link, const Vec3& p_L, const Vec3& goal_W,
                                       double posture_weight)
    : model_(model),
      link_(link),
      p_L_(p_L),
      goal_W_(goal_W),
      lambda_(posture_weight),
      q_home_(model.Home()),
      data_(model),
      J_(6, model.nq()) {
  if (link < 0 || link >= static_cast<int>(model.links().size()))
    throw InputError("point goal objective: link index " + std::to_string(link) + " out of range");
}

double PointGoalObjective::Evaluate(const Eigen::VectorXd& q, Eigen::VectorXd* grad) const {
  ForwardKinematics(model_, &data_, q);
  const Vec3 e = data_.X_WL[link_] * p_L_ - goal_W_;  // (3) in W
  if (grad) {
    // s = -|e|^2 - lambda |q - q_home|^2;  ds/dq = -2 e^T de/dq - 2 lambda (q - q_home), de/dq = J_p (the
    // linear rows of the point Jacobian).
    PointJacobian(model_, data_, link_, p_L_, &J_);
    grad->resize(q.size());
    grad->noalias() = -2.0 * J_.topRows<3>().transpose() * e;  // product straight into grad: no temporary
    *grad -= 2.0 * lambda_ * (q - q_home_);
  }
  return -e.squaredNorm() - lambda_ * (q - q_home_).squaredNorm();
}

KeypointFieldObjective::KeypointFieldObjective(const RobotModel& model, std::vector<Vec3> target_W,
                                               std::vector<Vec3> obstacle_W, const Weights& weights)
    : model_(model),
      target_(std::move(target_W)),
      obstacle_(std::move(obstacle_W)),
      w_(weights),
      q_home_(model.Home()),
      data_(model) {
  if (target_.empty()) throw InputError("keypoint field objective: no target points");
  if (!(w_.sigma > 0)) throw InputError("keypoint field objective: sigma must be > 0");
}

double KeypointFieldObjective::Evaluate(const Eigen::VectorXd& q, Eigen::VectorXd* grad) const {
  ForwardKinematics(model_, &data_, q);
  if (grad) ComputeKeypointJacobians(model_, &data_);
  const double inv2s2 = 0.5 / (w_.sigma * w_.sigma);
  const double wt = w_.target / target_.size();
  const double wo = obstacle_.empty() ? 0.0 : w_.obstacle / obstacle_.size();
  const int nq = model_.nq();
  double s = -w_.posture * (q - q_home_).squaredNorm() / nq;
  if (grad) *grad = (-2.0 * w_.posture / nq) * (q - q_home_);
  for (int k = 0; k < data_.keypoints_W.cols(); ++k) {
    const Vec3 K = data_.keypoints_W.col(k);
    Vec3 dK = Vec3::Zero();  // ds/dK_k (3)
    // term  w exp(-|K - p|^2 / 2 sigma^2):  d/dK = -w exp(.) (K - p) / sigma^2 = -2 inv2s2 w exp(.) (K - p)
    for (const Vec3& p : target_) {
      const Vec3 d = K - p;
      const double g = wt * std::exp(-inv2s2 * d.squaredNorm());
      s += g;
      dK -= (2.0 * inv2s2 * g) * d;
    }
    for (const Vec3& p : obstacle_) {
      const Vec3 d = K - p;
      const double g = wo * std::exp(-inv2s2 * d.squaredNorm());
      s -= g;
      dK += (2.0 * inv2s2 * g) * d;
    }
    if (grad) grad->noalias() += data_.keypoint_jacobians.middleRows(3 * k, 3).transpose() * dK;  // J_k^T dK
  }
  return s;
}

}  // namespace wts
