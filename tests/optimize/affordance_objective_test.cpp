// The learned-affordance adapter: d logit / dq through FK and the key point Jacobians (plus the direct q
// term) against central finite differences, for an analytic model with known derivatives and for the real
// graph and pointnet-joint networks; and the adapter plugged into a solve. Built only with wts::learning.

#include "optimize/affordance_objective.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/rng.h"
#include "geometry/scene.h"
#include "optimize/ipopt_solver.h"
#include "tests/finite_difference.h"

namespace wts {
namespace {

using learning::AffordanceModel;
using learning::MatrixX3;
using learning::VectorX;

// logit = sum_k a_k . K_k + b sum_k |K_k - c|^2 + u . q: dlogit/dK_k = a_k + 2 b (K_k - c), dlogit/dq = u.
// A complete (if tiny) AffordanceModel, so the adapter is tested against derivatives known in closed form.
class AnalyticModel final : public AffordanceModel<double> {
 public:
  AnalyticModel(int dof, int num_keypoints) : params_(3 * num_keypoints + dof + 1) {
    config_.architecture = "analytic";
    config_.dof = dof;
    config_.num_keypoints = num_keypoints;
    for (int i = 0; i < params_.size(); ++i) params_[i] = std::sin(1.3 * i + 0.2);  // fixed, non-trivial
  }
  const learning::ModelConfig& config() const override { return config_; }
  Eigen::Map<VectorX<double>> parameters() override { return {params_.data(), params_.size()}; }
  Eigen::Map<const VectorX<double>> parameters() const override { return {params_.data(), params_.size()}; }
  std::vector<std::string> parameter_names() const override { return {"a", "u", "b"}; }
  std::unique_ptr<learning::Workspace<double>> MakeWorkspace() const override {
    return std::make_unique<learning::Workspace<double>>();
  }
  std::unique_ptr<learning::SceneEncoding<double>> Encode(const learning::SceneClouds<double>&,
                                                          learning::Workspace<double>&) const override {
    return std::make_unique<learning::SceneEncoding<double>>();
  }
  double Score(const learning::SceneEncoding<double>&, const learning::RobotInput<double>& robot,
               learning::RobotGradient<double>* grad, learning::Workspace<double>&) const override {
    const int R = config_.num_keypoints;
    const Eigen::Vector3d c(0.1, 0.0, 0.2);
    double logit = 0.0;
    if (grad) {
      grad->dlogit_dkeypoints.resize(R, 3);
      grad->dlogit_dq = params_.segment(3 * R, config_.dof);
    }
    for (int k = 0; k < R; ++k) {
      const Eigen::Vector3d K = robot.keypoints.row(k).transpose(), a = params_.segment<3>(3 * k);
      const double b = params_[params_.size() - 1];
      logit += a.dot(K) + b * (K - c).squaredNorm();
      if (grad) grad->dlogit_dkeypoints.row(k) = (a + 2 * b * (K - c)).transpose();
    }
    return logit + params_.segment(3 * R, config_.dof).dot(robot.q);
  }
  double ForwardBackward(const learning::SceneClouds<double>& clouds,
                         std::span<const learning::RobotInput<double>> robots, std::span<const double> labels,
                         double pos_weight, double loss_scale, Eigen::Ref<VectorX<double>> grad_accum,
                         std::vector<double>* logits, learning::Workspace<double>& ws) const override {
    // BCEWithLogits: dl/dz = (1 - y) sigmoid(z) - w y (1 - sigmoid(z)); dz/dparams = (K, q, sum |K - c|^2).
    const int R = config_.num_keypoints;
    const Eigen::Vector3d c(0.1, 0.0, 0.2);
    const auto encoding = Encode(clouds, ws);
    double total = 0.0;
    if (logits) logits->clear();
    for (size_t s = 0; s < robots.size(); ++s) {
      const double z = Score(*encoding, robots[s], nullptr, ws), y = labels[s];
      const double p = 1.0 / (1.0 + std::exp(-z));
      total += -(pos_weight * y * std::log(p) + (1 - y) * std::log1p(-p));
      if (logits) logits->push_back(z);
      const double dz = loss_scale * ((1 - y) * p - pos_weight * y * (1 - p));
      double sq = 0.0;
      for (int k = 0; k < R; ++k) {
        const Eigen::Vector3d K = robots[s].keypoints.row(k).transpose();
        grad_accum.segment<3>(3 * k) += dz * K;
        sq += (K - c).squaredNorm();
      }
      grad_accum.segment(3 * R, config_.dof) += dz * robots[s].q;
      grad_accum[grad_accum.size() - 1] += dz * sq;
    }
    return total;
  }

 private:
  learning::ModelConfig config_;
  VectorX<double> params_;
};

RobotModel SawyerRotatedBase() {
  RobotModel model = RobotModel::Shipped("sawyer");
  // A base frame that is not a pure translation, so the R_WB in the chain rule is exercised.
  model.X_WB = MakePose(Vec3(-0.75, 0.1, 0.05), RotationRpy(0.1, -0.05, 0.4));
  return model;
}

double GradientError(const StartObjective& objective, const Eigen::VectorXd& q) {
  Eigen::VectorXd grad;
  objective.Evaluate(q, &grad);
  const Eigen::VectorXd numeric =
      NumericalGradient([&](const Eigen::VectorXd& x) { return objective.Evaluate(x, nullptr); }, q);
  double worst = 0.0;
  for (int i = 0; i < q.size(); ++i) {
    worst = std::max(worst, std::abs(grad[i] - numeric[i]) / std::max(std::abs(numeric[i]), 1.0));
  }
  return worst;
}

Eigen::VectorXd RandomConfiguration(const RobotModel& model, Rng& rng) {
  Eigen::VectorXd q(model.nq());
  for (int i = 0; i < model.nq(); ++i) q[i] = rng.Uniform(model.lower()[i] + 0.1, model.upper()[i] - 0.1);
  return q;
}

TEST(AffordanceObjective, ChainRuleMatchesFiniteDifferencesForAnAnalyticModel) {
  const RobotModel robot = SawyerRotatedBase();
  const AnalyticModel model(robot.nq(), static_cast<int>(robot.keypoints().size()));
  auto ws = model.MakeWorkspace();
  const auto encoding = model.Encode({}, *ws);
  const AffordanceObjective<double> objective(robot, model, *encoding);
  Rng rng(4);
  for (int trial = 0; trial < 5; ++trial)
    EXPECT_LT(GradientError(objective, RandomConfiguration(robot, rng)), 1e-7);
  // The key points reach the model in the base frame: with K_B the logit is the same whatever X_WB.
  RobotModel moved = robot;
  moved.X_WB = MakePose(Vec3(2, -1, 0.5), RotationRpy(0.3, 0.2, -1.0));
  const AffordanceObjective<double> moved_objective(moved, model, *encoding);
  const Eigen::VectorXd q = robot.Home();
  EXPECT_NEAR(objective.Evaluate(q, nullptr), moved_objective.Evaluate(q, nullptr), 1e-9);
}

learning::SceneClouds<double> RandomClouds(Rng& rng, int nt, int no) {
  learning::SceneClouds<double> clouds;
  clouds.target.resize(nt, 3);
  clouds.obstacle.resize(no, 3);
  for (int i = 0; i < nt; ++i)
    clouds.target.row(i) << 0.75 + rng.Uniform(-0.04, 0.04), rng.Uniform(-0.04, 0.04), rng.Uniform(0, 0.1);
  for (int i = 0; i < no; ++i)
    clouds.obstacle.row(i) << 0.75 + rng.Uniform(-0.3, 0.3), rng.Uniform(-0.3, 0.3), rng.Uniform(0, 0.2);
  return clouds;
}

TEST(AffordanceObjective, ChainRuleMatchesFiniteDifferencesForTheRealNetworks) {
  const RobotModel robot = SawyerRotatedBase();
  for (const char* architecture : {"graph", "pointnet-joint"}) {
    SCOPED_TRACE(architecture);
    learning::ModelConfig config;
    config.architecture = architecture;
    config.dof = robot.nq();
    config.num_keypoints = static_cast<int>(robot.keypoints().size());
    config.overrides = {{"max1", 32}, {"max2", 8}, {"G", 16}, {"a", 8}, {"b", 16}, {"C", 16}};  // small: fast
    const auto model = learning::MakeModel<double>(config, 3);
    auto ws = model->MakeWorkspace();
    Rng rng(8);
    const auto encoding = model->Encode(RandomClouds(rng, 60, 120), *ws);
    const AffordanceObjective<double> objective(robot, *model, *encoding);
    for (int trial = 0; trial < 3; ++trial)
      EXPECT_LT(GradientError(objective, RandomConfiguration(robot, rng)), 1e-6);
  }
}

TEST(AffordanceObjective, PlugsIntoTheSolver) {
  RobotModel robot = RobotModel::Shipped("sawyer");
  robot.X_WB = RobotBasePose();
  const AnalyticModel model(robot.nq(), static_cast<int>(robot.keypoints().size()));
  auto ws = model.MakeWorkspace();
  const auto encoding = model.Encode({}, *ws);
  const AffordanceObjective<double> objective(robot, model, *encoding);
  StartProblemOptions options;
  options.camera_constraints = false;
  const StartProblem problem(robot, objective, {}, Vec3(0, 0, 0.05), options);
  StartProblemData data(problem);
  IpoptStartOptions ipopt;
  ipopt.max_iterations = 30;
  ipopt.max_time_s = 30;
  IpoptStartSolver solver(ipopt);
  const StartResult r = solver.Solve(problem, robot.Home(), &data);
  EXPECT_NE(r.status, StartStatus::Error) << r.BriefReport();
  EXPECT_GT(r.score, objective.Evaluate(robot.Home(), nullptr));
  EXPECT_NEAR(r.score, objective.Evaluate(r.q, nullptr), 1e-12);
}

TEST(AffordanceObjective, AMismatchedModelIsAClearError) {
  const RobotModel robot = SawyerRotatedBase();
  const AnalyticModel wrong_dof(6, static_cast<int>(robot.keypoints().size()));
  auto ws = wrong_dof.MakeWorkspace();
  const auto encoding = wrong_dof.Encode({}, *ws);
  try {
    AffordanceObjective<double> objective(robot, wrong_dof, *encoding);
    ADD_FAILURE() << "accepted a 6-dof model for a 7-joint robot";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dof 6"), std::string::npos) << e.what();
  }
  const AnalyticModel wrong_keypoints(robot.nq(), 3);
  EXPECT_THROW(AffordanceObjective<double>(robot, wrong_keypoints, *encoding), InputError);
}

}  // namespace
}  // namespace wts
