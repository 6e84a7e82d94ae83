#pragma once
// The learned affordance as a StartObjective: s(q) = logit(scene encoding, robot input(q)) of an
// AffordanceModel (learning/model.h). learning/ knows no robot, so the robot input is built here:
//   K_B(q) = X_BW * FK_keypoints_W(q)      (R, 3) key points in the robot base frame, model's order
//   ds/dq  = dlogit/dq + sum_k (R_WB dlogit/dK_k)^T J_k(q)
// with J_k the (3, nq) key point Jacobian in W (robot/kinematics.h) and R_WB the base rotation (the
// encoding's clouds must be in the base frame too, learning/model.h).
#include <memory>

#include "learning/model.h"
#include "optimize/start_problem.h"
#include "robot/kinematics.h"
#include "robot/robot_model.h"

namespace wts {

template <typename T>  // float (checkpoints) or double (gradient checks)
class AffordanceObjective final : public StartObjective {
 public:
  // robot, model and encoding must outlive the objective. Throws InputError when the model's dof or key
  // point count differs from the robot's.
  AffordanceObjective(const RobotModel& robot, const learning::AffordanceModel<T>& model,
                      const learning::SceneEncoding<T>& encoding);
  // Not thread-safe: the objective owns its FK buffers and the model Workspace (one objective per thread).
  double Evaluate(const Eigen::VectorXd& q, Eigen::VectorXd* grad) const override;

 private:
  const RobotModel& robot_;
  const learning::AffordanceModel<T>& model_;
  const learning::SceneEncoding<T>& encoding_;
  mutable RobotData data_;
  mutable std::unique_ptr<learning::Workspace<T>> workspace_;
  mutable learning::RobotInput<T> input_;        // q (nq), keypoints (R, 3) in B
  mutable learning::RobotGradient<T> gradient_;  // dlogit/dq (nq), dlogit/dK (R, 3) in B
};

extern template class AffordanceObjective<float>;
extern template class AffordanceObjective<double>;

}  // namespace wts
