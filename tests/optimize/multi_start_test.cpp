// Multi-start: keeps the feasible result with the highest score, is deterministic, and turns "no start" and
// "nothing feasible" into statuses with reasons.
#include "optimize/multi_start.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"
#include "geometry/scene.h"
#include "optimize/synthetic_objectives.h"
#include "robot/robot_source.h"

namespace wts {
namespace {

RobotModel Sawyer() {
  return LoadRobot(RobotSource{});  // the shipped Sawyer at RobotBasePose()
}

const Vec3 kTarget(0.0, 0.0, 0.05);

// Two bumps in joint space: s(q) = log(exp(-|q - a|^2 / 2) + h exp(-|q - b|^2 / 2)), a global maximum near
// a (s ~ 0) and a lower local one near b (s ~ log h). ds/dq = -(e_a (q - a) + h e_b (q - b)) / (e_a + h e_b).
class TwoBumps final : public StartObjective {
 public:
  TwoBumps(Eigen::VectorXd a, Eigen::VectorXd b, double h) : a_(std::move(a)), b_(std::move(b)), h_(h) {}
  double Evaluate(const Eigen::VectorXd& q, Eigen::VectorXd* grad) const override {
    const double ea = std::exp(-0.5 * (q - a_).squaredNorm()),
                 eb = h_ * std::exp(-0.5 * (q - b_).squaredNorm());
    if (grad) *grad = -(ea * (q - a_) + eb * (q - b_)) / (ea + eb);
    return std::log(ea + eb);
  }

 private:
  Eigen::VectorXd a_, b_;
  double h_;
};

class MultiStart : public ::testing::TestWithParam<StartSolverType> {
 protected:
  RobotModel model = Sawyer();
  Eigen::VectorXd a = model.lower() + 0.3 * (model.upper() - model.lower());
  Eigen::VectorXd b = model.lower() + 0.7 * (model.upper() - model.lower());
  TwoBumps objective{a, b, 0.5};
  StartOptimizerOptions Options() const {
    StartOptimizerOptions options;
    options.solver = GetParam();
    return options;
  }
  static StartProblemOptions Free() {
    StartProblemOptions options;
    options.camera_constraints = false;
    options.self_clearance = false;  // the two bumps only: the solves stay iteration-bound under sanitizers
    return options;
  }
};

TEST_P(MultiStart, KeepsTheFeasibleResultWithTheHighestScore) {
  const StartProblem problem(model, objective, {}, kTarget, Free());
  StartOptimizer optimizer(problem, Options());
  const Eigen::VectorXd near_b = b + Eigen::VectorXd::Constant(model.nq(), 0.05);
  const Eigen::VectorXd near_a = a - Eigen::VectorXd::Constant(model.nq(), 0.05);
  StartOptimizerSummary summary;
  const StartResult r = optimizer.Optimize({near_b, near_a, near_b}, &summary);
  ASSERT_EQ(summary.runs.size(), 3u);
  EXPECT_EQ(summary.best, 1) << summary.BriefReport();
  EXPECT_EQ(summary.feasible_runs, 3);
  EXPECT_EQ(summary.status, StartStatus::Converged) << summary.BriefReport();
  EXPECT_EQ(r.q, summary.runs[1].q);
  EXPECT_GT(r.score, summary.runs[0].score + 0.3);  // log 0.5 = -0.69 at b's bump
  EXPECT_LT((r.q - a).norm(), 0.05);
}

TEST_P(MultiStart, UsesAtMostMaxStartsAndIsDeterministic) {
  const StartProblem problem(model, objective, {}, kTarget, Free());
  StartOptimizer optimizer(problem, Options());
  std::vector<Eigen::VectorXd> starts;
  for (int i = 0; i < 5; ++i)
    starts.push_back(model.lower() + (0.2 + 0.12 * i) * (model.upper() - model.lower()));
  StartOptimizerSummary first, second;
  const StartResult r1 = optimizer.Optimize(starts, &first);
  StartOptimizer again(problem, Options());
  const StartResult r2 = again.Optimize(starts, &second);
  EXPECT_EQ(first.runs.size(), 3u);
  EXPECT_EQ(r1.q, r2.q);
  EXPECT_EQ(first.best, second.best);
  for (size_t i = 0; i < first.runs.size(); ++i) EXPECT_EQ(first.runs[i].q, second.runs[i].q);
}

TEST_P(MultiStart, NoneFeasibleIsAStatusWithAReason) {
  StartProblemOptions options;
  options.min_distance = options.max_distance = 5.0;  // unreachable camera distance
  const StartProblem problem(model, objective, {}, kTarget, options);
  StartOptimizerOptions fast = Options();
  fast.ipopt.max_iterations = fast.ceres.max_iterations = 40;  // the iteration cap binds, not the time cap
  fast.ipopt.max_time_s = fast.ceres.max_time_s = 30;
  StartOptimizer optimizer(problem, fast);
  StartOptimizerSummary summary;
  const StartResult r = optimizer.Optimize({a, b, model.Home()}, &summary);
  EXPECT_EQ(summary.status, StartStatus::Infeasible) << summary.BriefReport();
  EXPECT_EQ(r.status, StartStatus::Infeasible);
  EXPECT_EQ(summary.best, -1);
  EXPECT_EQ(summary.feasible_runs, 0);
  EXPECT_NE(summary.reason.find("none of 3 starts feasible"), std::string::npos) << summary.reason;
  EXPECT_NE(summary.reason.find("camera"), std::string::npos) << summary.reason;
  EXPECT_FALSE(r.feasible);
}

TEST_P(MultiStart, NoStartIsAStatusAndABadStartAnError) {
  const StartProblem problem(model, objective, {}, kTarget, Free());
  StartOptimizer optimizer(problem, Options());
  StartOptimizerSummary summary;
  const StartResult r = optimizer.Optimize({}, &summary);
  EXPECT_EQ(r.status, StartStatus::Error);
  EXPECT_EQ(summary.status, StartStatus::Error);
  EXPECT_NE(summary.reason.find("no start"), std::string::npos);
  Eigen::VectorXd bad = a;
  bad[2] = std::nan("");
  try {
    optimizer.Optimize({a, bad});
    ADD_FAILURE() << "NaN start accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("start 1"), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(IpoptAndCeres, MultiStart,
                         ::testing::Values(StartSolverType::Ipopt, StartSolverType::Ceres),
                         [](const auto& info) { return std::string(ToString(info.param)); });

TEST(StartOptimizerOptions, ValidatesAndParses) {
  EXPECT_EQ(ParseStartSolverType("ipopt"), StartSolverType::Ipopt);
  EXPECT_EQ(ParseStartSolverType("ceres"), StartSolverType::Ceres);
  EXPECT_THROW(ParseStartSolverType("snopt"), InputError);
  StartOptimizerOptions options;
  options.max_starts = 0;
  std::string why;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("max_starts"), std::string::npos);
  const RobotModel model = Sawyer();
  const QuadraticObjective objective(model.Home());
  const StartProblem problem(model, objective, {}, kTarget);
  EXPECT_THROW(StartOptimizer(problem, options), InputError);
}

}  // namespace
}  // namespace wts
