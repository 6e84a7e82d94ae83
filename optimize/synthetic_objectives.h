#pragma once
// Analytic StartObjectives with known optima and exact gradients: the toy problems of the tests and the
// smooth stand-in for the learned affordance in bench/bench_optimize.cpp. Each owns its FK buffers: one
// per thread.
#include <vector>

#include <Eigen/Core>

#include "optimize/start_problem.h"
#include "robot/kinematics.h"
#include "robot/robot_model.h"

namespace wts {

// s(q) = -|q - q_star|^2; ds/dq = -2 (q - q_star). Maximum 0 at q_star.
class QuadraticObjective final : public StartObjective {
 public:
  explicit QuadraticObjective(Eigen::VectorXd q_star) : q_star_(std::move(q_star)) {}
  double Evaluate(const Eigen::VectorXd& q, Eigen::VectorXd* grad) const override;

 private:
  Eigen::VectorXd q_star_;  // (nq)
};

// s(q) = -|p_W(q) - goal_W|^2 - lambda |q - q_home|^2 for the point p_L fixed in `link`;
// ds/dq = -2 (p_W - goal_W)^T J_p - 2 lambda (q - q_home) (J_p the (3, nq) linear rows of the point
// Jacobian). Pulls e.g. the tool centre toward a goal; lambda > 0 (posture weight) makes the maximiser
// unique for a 7-joint arm (without it 4 directions are flat, which stalls Ipopt's L-BFGS).
class PointGoalObjective final : public StartObjective {
 public:
  PointGoalObjective(const RobotModel& model, int link, const Vec3& p_L, const Vec3& goal_W,
                     double posture_weight = 0.0);
  double Evaluate(const Eigen::VectorXd& q, Eigen::VectorXd* grad) const override;

 private:
  const RobotModel& model_;
  int link_;
  Vec3 p_L_, goal_W_;
  double lambda_;
  Eigen::VectorXd q_home_;
  mutable RobotData data_;
  mutable Eigen::Matrix<double, 6, Eigen::Dynamic> J_;  // (6, nq)
};

// A smooth affordance-like field over the robot's key points with the per-call cost of a small network:
//   s(q) = sum_k [ a sum_t exp(-|K_k - t|^2 / 2 sigma^2) / N_t  -  b sum_o exp(-|K_k - o|^2 / 2 sigma^2) /
//   N_o ]
//          - c |q - q_home|^2 / nq
// over the key points K_k(q) (W), target points t (N_t) and obstacle points o (N_o), with gradient
// ds/dq = sum_k (ds/dK_k)^T J_k, ds/dK_k = sum_p -w_p exp(.) (K_k - p) / sigma^2, plus -2 c (q - q_home) /
// nq.
class KeypointFieldObjective final : public StartObjective {
 public:
  struct Weights {
    double target = 4.0, obstacle = 1.0, posture = 0.1;  // a, b, c
    double sigma = 0.15;                                 // m
  };
  KeypointFieldObjective(const RobotModel& model, std::vector<Vec3> target_W, std::vector<Vec3> obstacle_W,
                         const Weights& weights);
  double Evaluate(const Eigen::VectorXd& q, Eigen::VectorXd* grad) const override;

 private:
  const RobotModel& model_;
  std::vector<Vec3> target_, obstacle_;
  Weights w_;
  Eigen::VectorXd q_home_;
  mutable RobotData data_;
};

}  // namespace wts
