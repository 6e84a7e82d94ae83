#include "optimize/affordance_objective.h"

#include <string>

#include "core/error.h"

namespace wts {

template <typename T>
AffordanceObjective<T>::AffordanceObjective(const RobotModel& robot,
                                            const learning::AffordanceModel<T>& model,
                                            const learning::SceneEncoding<T>& encoding)
    : robot_(robot), model_(model), encoding_(encoding), data_(robot), workspace_(model.MakeWorkspace()) {
  const learning::ModelConfig& config = model.config();
  const int nk = static_cast<int>(robot.keypoints().size());
  if (config.dof != robot.nq())
    throw InputError("affordance objective: the model expects dof " + std::to_string(config.dof) +
                     ", robot " + robot.name() + " has " + std::to_string(robot.nq()) + " joints");
  if (config.num_keypoints != nk)
    throw InputError("affordance objective: the model expects " + std::to_string(config.num_keypoints) +
                     " key points, robot " + robot.name() + " has " + std::to_string(nk));
  input_.q.resize(robot.nq());
  input_.keypoints.resize(nk, 3);
  gradient_.dlogit_dq.setZero(robot.nq());
  gradient_.dlogit_dkeypoints.setZero(nk, 3);
}

template <typename T>
double AffordanceObjective<T>::Evaluate(const Eigen::VectorXd& q, Eigen::VectorXd* grad) const {
  ForwardKinematics(robot_, &data_, q);
  const Isometry3 X_BW = robot_.X_WB.inverse();
  const int nk = static_cast<int>(input_.keypoints.rows());
  for (int k = 0; k < nk; ++k)
    input_.keypoints.row(k) = (X_BW * data_.keypoints_W.col(k)).transpose().template cast<T>();
  input_.q = q.cast<T>();
  const double logit =
      static_cast<double>(model_.Score(encoding_, input_, grad ? &gradient_ : nullptr, *workspace_));
  if (grad == nullptr) return logit;
  ComputeKeypointJacobians(robot_, &data_);
  grad->resize(q.size());
  // Direct term: the model reads q itself (pointnet-joint); zero (or empty) for models that do not.
  if (gradient_.dlogit_dq.size() == q.size()) {
    *grad = gradient_.dlogit_dq.template cast<double>();
  } else {
    grad->setZero();
  }
  // Chain rule through the key points: K_B = R_BW K_W + t, so dlogit/dK_W = R_BW^T dlogit/dK_B = R_WB g_B,
  // and dlogit/dq += J_k^T (R_WB g_B) with J_k = d K_W,k / dq (3, nq).
  const Mat3 R_WB = robot_.X_WB.linear();
  for (int k = 0; k < nk; ++k) {
    const Vec3 g_W = R_WB * gradient_.dlogit_dkeypoints.row(k).transpose().template cast<double>();
    grad->noalias() += data_.keypoint_jacobians.middleRows(3 * k, 3).transpose() * g_W;
  }
  return logit;
}

template class AffordanceObjective<float>;
template class AffordanceObjective<double>;

}  // namespace wts
