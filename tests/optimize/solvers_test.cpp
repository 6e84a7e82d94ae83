// Both solvers (Ipopt TNLP and Ceres penalty) on toy problems with known answers: the unconstrained optimum,
// an active joint bound, an active clearance constraint, the camera constraints, infeasible problems, NaN.
// Plus ceres::GradientChecker on the Ceres cost function (and the checker failing on a wrong Jacobian).
#include <algorithm>
#include <cmath>
#include <memory>

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/rng.h"
#include "fixtures.h"
#include "geometry/scene.h"
#include "optimize/ceres_solver.h"
#include "optimize/ipopt_solver.h"
#include "optimize/synthetic_objectives.h"
#include "robot/collision.h"
#include "robot/viewing.h"

namespace wts {
namespace {

using optimize_test::Box;
using optimize_test::Sawyer;

Cuboid Table() {
  return Box(Vec3(0, 0, -0.02), Vec3(0.5, 0.7, 0.02), Role::Table);
}

const Vec3 kTarget(0.0, 0.0, 0.05);

// Iteration caps bind, not time caps: the outcome must not depend on the load of the machine.
std::unique_ptr<StartSolver> MakeSolver(const std::string& name, int max_iterations = 200) {
  if (name == "ipopt") {
    IpoptStartOptions options;
    options.max_iterations = max_iterations;
    options.max_time_s = 30.0;
    return std::make_unique<IpoptStartSolver>(options);
  }
  CeresStartOptions options;
  options.max_iterations = 5 * max_iterations;  // LM iterations are ~30x cheaper than Ipopt's
  options.max_time_s = 30.0;
  return std::make_unique<CeresStartSolver>(options);
}

constexpr double kPosture = 0.01;  // posture weight of the toy pulls: a unique maximiser

class Solvers : public ::testing::TestWithParam<std::string> {
 protected:
  RobotModel model = Sawyer();
  std::unique_ptr<StartSolver> solver = MakeSolver(GetParam());
};

StartProblemOptions NoCamera(ClearanceAggregation aggregation = ClearanceAggregation::PerCuboidSoftMin) {
  StartProblemOptions options;
  options.camera_constraints = false;
  options.self_clearance = false;  // home folds the arm closer than the sphere covers allow
  options.aggregation = aggregation;
  return options;
}

// A configuration inside the bounds, away from them.
Eigen::VectorXd Inside(const RobotModel& model, double t) {
  return model.lower() + (0.3 + 0.4 * t) * (model.upper() - model.lower());
}

TEST_P(Solvers, FindTheUnconstrainedOptimum) {
  const Eigen::VectorXd q_star = Inside(model, 0.3);
  const QuadraticObjective objective(q_star);
  const StartProblem problem(model, objective, {}, kTarget, NoCamera());
  StartProblemData data(problem);
  const StartResult r = solver->Solve(problem, model.Home(), &data);
  EXPECT_EQ(r.status, StartStatus::Converged) << r.BriefReport();
  EXPECT_TRUE(r.feasible);
  EXPECT_LT((r.q - q_star).norm(), 1e-3) << r.BriefReport();
  EXPECT_NEAR(r.score, 0.0, 1e-6);
  EXPECT_EQ(r.objective, -r.score);
  EXPECT_GT(r.iterations, 0);
}

TEST_P(Solvers, StopAtAnActiveJointBound) {
  Eigen::VectorXd q_star = Inside(model, 0.5);
  q_star[1] = model.upper()[1] + 0.3;  // beyond the limit: the optimum is on the margin-shrunk bound
  const QuadraticObjective objective(q_star);
  const StartProblem problem(model, objective, {}, kTarget, NoCamera());
  StartProblemData data(problem);
  const StartResult r = solver->Solve(problem, model.Home(), &data);
  EXPECT_EQ(r.status, StartStatus::Converged) << r.BriefReport();
  EXPECT_NEAR(r.q[1], problem.upper()[1], 1e-4);
  EXPECT_LE(r.q[1], model.upper()[1] - problem.options().joint_margin + 1e-8);
  for (int i = 0; i < model.nq(); ++i)
    if (i != 1) {
      EXPECT_NEAR(r.q[i], q_star[i], 1e-3) << "joint " << i;
    }
}

// The trust region (StartProblemOptions::start_radius): a joint whose optimum is within the radius of the
// start reaches it; one whose optimum is farther stops on the radius. Separable objective: the answer is the
// clamp.
TEST_P(Solvers, StayWithinTheStartRadius) {
  const Eigen::VectorXd q0 = Inside(model, 0.5);
  Eigen::VectorXd q_star = q0;
  const double offsets[] = {0.05, -0.15, 0.13, -0.02,
                            0.12, 0.0,   -0.04};  // 3 beyond the radius, by 0.02-0.05 rad
  for (int i = 0; i < model.nq(); ++i) q_star[i] += offsets[i];
  const QuadraticObjective objective(q_star);
  StartProblemOptions options = NoCamera();
  options.start_radius = 0.1;
  const StartProblem problem(model, objective, {}, kTarget, options);
  Eigen::VectorXd lower, upper;
  problem.StartBounds(q0, &lower, &upper);
  EXPECT_LT((lower - (q0.array() - 0.1).matrix()).norm(), 1e-12);  // q0 is far from the joint limits
  EXPECT_LT((upper - (q0.array() + 0.1).matrix()).norm(), 1e-12);
  StartProblemData data(problem);
  const StartResult r = solver->Solve(problem, q0, &data);
  EXPECT_EQ(r.status, StartStatus::Converged) << r.BriefReport();
  EXPECT_TRUE(r.feasible);
  for (int i = 0; i < model.nq(); ++i) {
    EXPECT_NEAR(r.q[i], std::clamp(q_star[i], q0[i] - 0.1, q0[i] + 0.1), 1e-3)
        << "joint " << i << ": " << r.BriefReport();
    EXPECT_LE(std::abs(r.q[i] - q0[i]), 0.1 + 1e-6) << "joint " << i;
  }
  // Without a radius the same solver reaches q_star: the radius, not the solver, stopped it.
  const StartProblem free_problem(model, objective, {}, kTarget, NoCamera());
  StartProblemData free_data(free_problem);
  EXPECT_LT((solver->Solve(free_problem, q0, &free_data).q - q_star).norm(), 1e-3);
}

TEST_P(Solvers, KeepTheClearanceMarginWhenPulledIntoABox) {
  for (ClearanceAggregation aggregation :
       {ClearanceAggregation::PerPair, ClearanceAggregation::PerCuboidSoftMin}) {
    SCOPED_TRACE(ToString(aggregation));
    // The tool centre is pulled to the middle of a box on the table: the optimum presses against the box
    // with exactly the clearance margin left.
    const Cuboid box = Box(Vec3(0.0, 0.0, 0.1), Vec3(0.08, 0.08, 0.1));
    const PointGoalObjective objective(model, model.tool_link(), Vec3::Zero(), Vec3(0.0, 0.0, 0.1), kPosture);
    const StartProblemOptions options = NoCamera(aggregation);
    const StartProblem problem(model, objective, {Table(), box}, kTarget, options);
    StartProblemData data(problem);
    problem.EvaluateConstraints(model.Home(), false, &data);
    ASSERT_EQ(problem.MaxViolation(model.Home(), data), 0.0) << "home must be a feasible start";
    const double start_score = objective.Evaluate(model.Home(), nullptr);
    const StartResult r = solver->Solve(problem, model.Home(), &data);
    EXPECT_TRUE(r.feasible) << r.BriefReport();
    EXPECT_TRUE(r.status == StartStatus::Converged) << r.BriefReport();
    EXPECT_GT(r.score, start_score);
    // The exact clearance (min over link spheres) to the box is at least the margin, and the box
    // constraint is active: within 1 mm of its bound (PerPair: some link's; softmin: the aggregate's).
    problem.EvaluateConstraints(r.q, false, &data);
    ClearanceResult exact;
    Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.nq());
    ComputeClearance(model, data.robot, problem.spheres(), {box}, false, &exact, &J);
    EXPECT_GE(exact.g.minCoeff(), options.clearance_margin - problem.options().feasibility_tolerance);
    double box_row = std::numeric_limits<double>::infinity();
    for (int i = 0; i < problem.num_constraints(); ++i)
      if (problem.constraint_info()[i].cuboid == 1) box_row = std::min(box_row, data.c[i]);
    EXPECT_LT(box_row, 1e-3) << "the box constraint should be active";
    EXPECT_GE(box_row, -problem.options().feasibility_tolerance);
  }
}

TEST_P(Solvers, KeepTheTargetInViewOfTheWristCamera) {
  // Pull the tool far to the side while the camera constraints hold it on the target; start from a viewing
  // configuration as the multi-start does.
  const Cuboid table = Table();
  const CollisionWorld world = CollisionWorld::FromObservation({table}, nullptr);
  RobotCollider collider(model, world);
  Rng rng(21);
  const std::vector<Eigen::Vector3f> target_points = {kTarget.cast<float>()};
  ViewingOptions viewing;
  viewing.min_in_image = 0.0;
  const auto starts = SampleViewingConfigurations(model, collider, target_points, 1, rng, viewing);
  ASSERT_EQ(starts.size(), 1u);
  const PointGoalObjective objective(model, model.tool_link(), Vec3::Zero(), Vec3(0.2, 0.6, 0.6), kPosture);
  StartProblemOptions options = StartProblemOptions::WithViewing(viewing);
  options.self_clearance = false;  // the camera rows are under test; with the self rows too, Ceres's penalty
                                   // rounds reach the 30 s cap under the sanitizers
  const StartProblem problem(model, objective, {table}, kTarget, options);
  StartProblemData data(problem);
  const StartResult r = solver->Solve(problem, starts[0], &data);
  EXPECT_TRUE(r.feasible) << r.BriefReport();
  EXPECT_EQ(r.status, StartStatus::Converged) << r.BriefReport();
  EXPECT_GT(r.score, objective.Evaluate(starts[0], nullptr));
  RobotData robot(model);
  ForwardKinematics(model, &robot, r.q);
  const ViewQuality view = EvaluateView(model, robot, target_points, viewing);
  const double tol = problem.options().feasibility_tolerance;
  EXPECT_LE(view.axis_angle_deg, viewing.max_axis_angle_deg + tol * 180 / M_PI * 1.01);
  EXPECT_GE(view.distance, viewing.min_distance - tol);
  EXPECT_LE(view.distance, viewing.max_distance + tol);
  // The pull is sideways: some camera constraint must be active at the optimum.
  problem.EvaluateConstraints(r.q, false, &data);
  EXPECT_LT(data.c.tail<3>().minCoeff(), 1e-3);
}

TEST_P(Solvers, ReportAnImpossibleCameraDistanceAsInfeasible) {
  const QuadraticObjective objective(Inside(model, 0.5));
  StartProblemOptions options;
  options.min_distance = options.max_distance = 5.0;  // the arm reaches ~1.3 m
  const StartProblem problem(model, objective, {Table()}, kTarget, options);
  StartProblemData data(problem);
  solver = MakeSolver(GetParam(), 40);
  const StartResult r = solver->Solve(problem, model.Home(), &data);
  EXPECT_FALSE(r.feasible);
  EXPECT_NE(r.status, StartStatus::Converged) << r.BriefReport();
  EXPECT_TRUE(r.status == StartStatus::Infeasible || r.status == StartStatus::IterationLimit ||
              r.status == StartStatus::TimeLimit)
      << r.BriefReport();
  EXPECT_GT(r.max_violation, 3.0);
  EXPECT_NE(r.worst_constraint.find("camera"), std::string::npos) << r.worst_constraint;
}

TEST_P(Solvers, ReportABoxAroundTheWholeRobotAsInfeasible) {
  const QuadraticObjective objective(Inside(model, 0.5));
  const StartProblem problem(model, objective, {Box(Vec3(-0.75, 0, 0.5), Vec3(2.5, 2.5, 2.5))}, kTarget,
                             NoCamera());
  StartProblemData data(problem);
  solver = MakeSolver(GetParam(), 40);
  const StartResult r = solver->Solve(problem, model.Home(), &data);
  EXPECT_FALSE(r.feasible);
  EXPECT_NE(r.status, StartStatus::Converged) << r.BriefReport();
  EXPECT_NE(r.status, StartStatus::Error) << r.BriefReport();
  EXPECT_GT(r.max_violation, 1.0);
}

class NanObjective final : public StartObjective {
 public:
  double Evaluate(const Eigen::VectorXd& q, Eigen::VectorXd* grad) const override {
    if (grad) grad->setConstant(q.size(), std::nan(""));
    return std::nan("");
  }
};

TEST_P(Solvers, TurnANanObjectiveIntoAnErrorStatus) {
  const NanObjective objective;
  const StartProblem problem(model, objective, {Table()}, kTarget);
  StartProblemData data(problem);
  const StartResult r = solver->Solve(problem, model.Home(), &data);
  EXPECT_EQ(r.status, StartStatus::Error) << r.BriefReport();
  EXPECT_FALSE(r.feasible);
  EXPECT_NE(r.message.find("not finite"), std::string::npos) << r.message;
}

TEST_P(Solvers, RejectANanOrShortStart) {
  const QuadraticObjective objective(model.Home());
  const StartProblem problem(model, objective, {}, kTarget);
  StartProblemData data(problem);
  Eigen::VectorXd q = model.Home();
  q[0] = std::nan("");
  EXPECT_THROW(solver->Solve(problem, q, &data), InputError);
  EXPECT_THROW(solver->Solve(problem, Eigen::VectorXd::Zero(3), &data), InputError);
}

TEST_P(Solvers, AreDeterministic) {
  const PointGoalObjective objective(model, model.tool_link(), Vec3::Zero(), Vec3(0.0, 0.0, 0.1), kPosture);
  const StartProblem problem(model, objective, {Table(), Box(Vec3(0.0, 0.0, 0.1), Vec3(0.08, 0.08, 0.1))},
                             kTarget, NoCamera());
  StartProblemData data(problem);
  const StartResult a = solver->Solve(problem, model.Home(), &data);
  std::unique_ptr<StartSolver> other = MakeSolver(GetParam());
  StartProblemData other_data(problem);
  const StartResult b = other->Solve(problem, model.Home(), &other_data);
  EXPECT_EQ(a.q, b.q);
  EXPECT_EQ(a.iterations, b.iterations);
}

INSTANTIATE_TEST_SUITE_P(IpoptAndCeres, Solvers, ::testing::Values("ipopt", "ceres"),
                         [](const auto& info) { return info.param; });

TEST(SolverOptions, InvalidOptionsNameTheField) {
  IpoptStartOptions ipopt;
  ipopt.max_time_s = -1;
  try {
    IpoptStartSolver solver(ipopt);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("max_time_s"), std::string::npos);
  }
  CeresStartOptions ceres;
  ceres.weight_factor = 1.0;
  try {
    CeresStartSolver solver(ceres);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("weight_factor"), std::string::npos);
  }
}

// Wraps the cost function and perturbs one Jacobian entry: GradientChecker must reject it.
class WrongJacobianCost final : public ceres::CostFunction {
 public:
  explicit WrongJacobianCost(const ceres::CostFunction& inner) : inner_(inner) {
    set_num_residuals(inner.num_residuals());
    *mutable_parameter_block_sizes() = inner.parameter_block_sizes();
  }
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    if (!inner_.Evaluate(p, r, J)) return false;
    if (J && J[0]) J[0][2] += 0.05;  // residual 0, joint 2
    return true;
  }

 private:
  const ceres::CostFunction& inner_;
};

TEST(CeresCost, AnalyticJacobiansPassGradientChecker) {
  const RobotModel model = Sawyer();
  const KeypointFieldObjective objective(model, {kTarget}, {Vec3(0.1, -0.2, 0.1)}, {});
  for (ClearanceAggregation aggregation :
       {ClearanceAggregation::PerPair, ClearanceAggregation::PerCuboidSoftMin}) {
    SCOPED_TRACE(ToString(aggregation));
    StartProblemOptions options;
    options.aggregation = aggregation;
    options.clearance_margin = 0.3;  // large: many penalty rows are active (non-zero Jacobian rows)
    const StartProblem problem(
        model, objective, {Table(), Box(Vec3(0.1, -0.2, 0.06), Vec3(0.04, 0.08, 0.06))}, kTarget, options);
    StartProblemData data(problem);
    StartCostFunction cost(problem, &data);
    cost.set_weight(1e3);
    ceres::NumericDiffOptions numeric;
    // GradientChecker differentiates with Ridders' extrapolation, from a first step of 1e-2 |x| by default:
    // 0.02 rad moves a link by centimetres, across the switches of the closest sphere. Start at 1e-4.
    numeric.ridders_relative_initial_step_size = 1e-4;
    ceres::GradientChecker checker(&cost, static_cast<const std::vector<const ceres::Manifold*>*>(nullptr),
                                   numeric);
    WrongJacobianCost wrong(cost);
    ceres::GradientChecker wrong_checker(
        &wrong, static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), numeric);
    Rng rng(17);
    int active_rows = 0;
    StartProblemOptions zero_margin = options;
    zero_margin.clearance_margin = 0.0;
    const StartProblem outside(model, objective, problem.cuboids(), kTarget, zero_margin);
    StartProblemData outside_data(outside);
    for (int trial = 0; trial < 4; ++trial) {
      // Random configurations with every sphere outside every cuboid (where the box SDF is C1; inside, its
      // max over faces has kinks), as near a feasible optimum; the 0.3 m margin makes penalties active.
      Eigen::VectorXd q(model.nq());
      do {
        for (int i = 0; i < model.nq(); ++i)
          q[i] = rng.Uniform(model.lower()[i] + 0.2, model.upper()[i] - 0.2);
        outside.EvaluateConstraints(q, false, &outside_data);
      } while (outside_data.c.head(outside.num_constraints() - 3).minCoeff() <= 0.0);
      const double* parameters[] = {q.data()};
      // Probe's own verdict is relative to max(|user|, |numeric|) per entry, which entries of ~1e-12 (the
      // softmin tails of far spheres) fail on Ridders' 1e-13 noise; judge with Drake's floor instead:
      // |user - numeric| / max(|numeric|, 1).
      ceres::GradientChecker::ProbeResults results;
      checker.Probe(parameters, 1e-6, &results);
      ASSERT_TRUE(results.return_value);
      ASSERT_EQ(results.jacobians.size(), 1u);
      const Eigen::MatrixXd& user = results.jacobians[0];
      const Eigen::MatrixXd& numeric = results.numeric_jacobians[0];
      ASSERT_EQ(user.rows(), cost.num_residuals());
      EXPECT_LT(((user - numeric).array().abs() / numeric.array().abs().max(1.0)).maxCoeff(), 1e-6)
          << results.error_log;
      for (int i = 1; i < cost.num_residuals(); ++i) active_rows += results.residuals[i] > 0;
      ceres::GradientChecker::ProbeResults wrong_results;
      EXPECT_FALSE(wrong_checker.Probe(parameters, 1e-6, &wrong_results));
      const Eigen::MatrixXd& wrong_user = wrong_results.jacobians[0];
      EXPECT_GT(((wrong_user - wrong_results.numeric_jacobians[0]).array().abs() /
                 wrong_results.numeric_jacobians[0].array().abs().max(1.0))
                    .maxCoeff(),
                1e-2);
    }
    EXPECT_GT(active_rows, 0) << "no penalty row was active: the test would not check them";
  }
}

TEST(CeresCost, ResidualsAreTheSoftplusAndThePenalties) {
  const RobotModel model = Sawyer();
  const QuadraticObjective objective(model.Home() + Eigen::VectorXd::Constant(model.nq(), 0.1));
  StartProblemOptions options;
  options.min_distance = options.max_distance = 5.0;  // camera rows violated by ~4.x m
  options.self_clearance = false;                     // the residuals counted below: objective + 3 camera
  const StartProblem problem(model, objective, {}, kTarget, options);
  StartProblemData data(problem);
  StartCostFunction cost(problem, &data);
  cost.set_weight(4.0);
  ASSERT_EQ(cost.num_residuals(), 4);
  const Eigen::VectorXd q = model.Home();
  const double* parameters[] = {q.data()};
  double r[4];
  ASSERT_TRUE(cost.Evaluate(parameters, r, nullptr));
  const double s = objective.Evaluate(q, nullptr);
  EXPECT_NEAR(0.5 * r[0] * r[0], std::log1p(std::exp(-s)), 1e-12);  // r0^2 / 2 = softplus(-s)
  problem.EvaluateConstraints(q, false, &data);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r[1 + i], 2.0 * std::max(0.0, -data.c[i]), 1e-12);
  EXPECT_GT(r[2], 0.0);
}

}  // namespace
}  // namespace wts
