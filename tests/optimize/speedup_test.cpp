// The solver speed-ups (docs/optimize.md, "Speed"): the gradient computed with every value and kept for the
// solver's gradient call at the same point (Ipopt's and Ceres' gradient_with_value) changes no iterate, only
// the number of objective evaluations; the cached Ceres Jacobians equal fresh ones; Ipopt's stall stop ends
// a feasible run whose objective no longer improves, and never an infeasible one.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "fixtures.h"
#include "geometry/scene.h"
#include "optimize/ceres_solver.h"
#include "optimize/ipopt_solver.h"
#include "optimize/synthetic_objectives.h"

namespace wts {
namespace {

using optimize_test::Box;
using optimize_test::Sawyer;

// The tool pulled into a box on a table, no camera rows: clearance rows active at the optimum.
struct BoxPull {
  RobotModel model = Sawyer();
  PointGoalObjective objective{model, model.tool_link(), Vec3::Zero(), Vec3(0.0, 0.0, 0.1), 0.01};
  StartProblemOptions Options() const {
    StartProblemOptions o;
    o.camera_constraints = false;
    o.self_clearance = false;  // from home, where the self rows' covers overlap (docs/optimize.md)
    return o;
  }
  StartProblem problem{model,
                       objective,
                       {Box(Vec3(0, 0, -0.02), Vec3(0.5, 0.7, 0.02), Role::Table),
                        Box(Vec3(0, 0, 0.1), Vec3(0.05, 0.05, 0.1))},
                       Vec3(0.0, 0.0, 0.05),
                       Options()};
};

IpoptStartOptions Ipopt(bool gradient_with_value, int stall_iterations = 0) {
  IpoptStartOptions o;
  o.max_iterations = 200;
  o.max_time_s = 30.0;  // iteration caps bind: no dependence on the machine's load
  o.gradient_with_value = gradient_with_value;
  o.stall_iterations = stall_iterations;
  return o;
}

TEST(Speedup, IpoptGradientWithValueChangesNoIterateAndSavesEvaluations) {
  BoxPull t;
  StartProblemData data(t.problem);
  IpoptStartSolver slow(Ipopt(false)), fast(Ipopt(true));
  const StartResult a = slow.Solve(t.problem, t.model.Home(), &data);
  const StartResult b = fast.Solve(t.problem, t.model.Home(), &data);
  EXPECT_EQ(a.status, StartStatus::Converged) << a.BriefReport();
  EXPECT_EQ(b.status, a.status) << b.BriefReport();
  EXPECT_EQ(b.iterations, a.iterations);
  EXPECT_EQ((b.q - a.q).cwiseAbs().maxCoeff(), 0.0) << "the same evaluations must give the same iterates";
  EXPECT_EQ(b.score, a.score);
  // slow: one value-only evaluation per trial point plus one with the gradient per accepted iterate; fast:
  // every evaluation carries the gradient, and accepted points are not evaluated again.
  EXPECT_LT(b.evaluations, a.evaluations) << a.BriefReport() << " vs " << b.BriefReport();
  EXPECT_EQ(b.gradient_evaluations, b.evaluations);
  EXPECT_LT(a.gradient_evaluations, a.evaluations);
  EXPECT_GT(b.constraint_evaluations, 0);
}

TEST(Speedup, CeresGradientWithValueChangesNoIterate) {
  BoxPull t;
  StartProblemData data(t.problem);
  CeresStartOptions o;
  o.max_iterations = 1000;
  o.max_time_s = 30.0;
  o.gradient_with_value = false;
  CeresStartSolver slow(o);
  o.gradient_with_value = true;
  CeresStartSolver fast(o);
  const StartResult a = slow.Solve(t.problem, t.model.Home(), &data);
  const StartResult b = fast.Solve(t.problem, t.model.Home(), &data);
  EXPECT_TRUE(a.feasible) << a.BriefReport();
  EXPECT_EQ(b.status, a.status) << b.BriefReport();
  EXPECT_EQ(b.iterations, a.iterations);
  EXPECT_EQ((b.q - a.q).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(b.score, a.score);
  // Every evaluation of the fast one carries the Jacobians; the slow one's residual-only ones do not.
  EXPECT_EQ(b.gradient_evaluations, b.evaluations);
  EXPECT_LT(a.gradient_evaluations, a.evaluations);
}

TEST(Speedup, CachedCeresJacobiansEqualFreshOnes) {
  BoxPull t;
  StartProblemData data_a(t.problem), data_b(t.problem);
  StartCostFunction fresh(t.problem, &data_a, false), cached(t.problem, &data_b, true);
  fresh.set_weight(1e4);
  cached.set_weight(1e4);
  const int nq = t.problem.nq(), nr = 1 + t.problem.num_constraints();
  std::vector<double> ra(nr), rb(nr), ja(nr * nq), jb(nr * nq);
  double* jac_a[] = {ja.data()};
  double* jac_b[] = {jb.data()};
  // A point with the tool inside the box (active penalties), then another, then back to the first.
  Eigen::VectorXd q1 = t.model.Home(), q2 = t.model.Home();
  q2[1] += 0.4;
  q2[3] -= 0.3;
  for (const Eigen::VectorXd* q : {&q1, &q2, &q2, &q1}) {
    const double* p[] = {q->data()};
    ASSERT_TRUE(
        cached.Evaluate(p, rb.data(), nullptr));        // residuals only: the Jacobians are computed and kept
    ASSERT_TRUE(cached.Evaluate(p, rb.data(), jac_b));  // served from the cache
    ASSERT_TRUE(fresh.Evaluate(p, ra.data(), jac_a));   // without gradient_with_value: residuals + Jacobians
    for (int i = 0; i < nr; ++i) EXPECT_EQ(ra[i], rb[i]) << "residual " << i;
    for (int i = 0; i < nr * nq; ++i) EXPECT_EQ(ja[i], jb[i]) << "Jacobian entry " << i;
  }
  EXPECT_EQ(cached.reused(), 4);
  EXPECT_EQ(cached.evaluations(), 4);
  EXPECT_EQ(fresh.reused(), 1);  // only the repeated Jacobian request at q2
  EXPECT_EQ(fresh.evaluations(), 3);
  // A Jacobian request at a point the cache does not hold is evaluated afresh.
  Eigen::VectorXd q3 = q1;
  q3[0] += 1e-9;
  const double* p3[] = {q3.data()};
  ASSERT_TRUE(cached.Evaluate(p3, rb.data(), jac_b));
  EXPECT_EQ(cached.reused(), 4);
  EXPECT_EQ(cached.evaluations(), 5);
}

TEST(Speedup, IpoptStallStopEndsAFeasibleRunThatNoLongerImproves) {
  // A 3-D goal for a 7-joint arm with no posture term: flat in the null space, Ipopt creeps for ~60
  // iterations; with a 1e-2 (m^2) stall tolerance it stops once 5 iterations gain less than that.
  const RobotModel model = Sawyer();
  const PointGoalObjective objective(model, model.tool_link(), Vec3::Zero(), Vec3(0.5, 0.3, 0.4), 0.0);
  StartProblemOptions po;
  po.camera_constraints = false;
  const StartProblem problem(model, objective, {}, Vec3(0.0, 0.0, 0.05), po);
  StartProblemData data(problem);
  IpoptStartSolver plain(Ipopt(true, 0));
  IpoptStartOptions so = Ipopt(true, 5);
  so.stall_tolerance = 1e-2;
  IpoptStartSolver stalling(so);
  const StartResult a = plain.Solve(problem, model.Home(), &data);
  const StartResult b = stalling.Solve(problem, model.Home(), &data);
  ASSERT_TRUE(a.feasible) << a.BriefReport();
  EXPECT_EQ(b.status, StartStatus::Converged) << b.BriefReport();
  EXPECT_NE(b.message.find("stalled"), std::string::npos) << b.message;
  EXPECT_TRUE(b.feasible);
  EXPECT_LT(b.iterations, a.iterations) << a.BriefReport() << " vs " << b.BriefReport();
  EXPECT_GE(b.iterations, 5);
  // The best feasible iterate: better than the (feasible) start, and within a few stall tolerances of the
  // full run's optimum.
  EXPECT_GT(b.score, objective.Evaluate(problem.Clamp(model.Home()), nullptr)) << b.BriefReport();
  EXPECT_GE(b.score, a.score - 3 * so.stall_tolerance) << a.BriefReport() << " vs " << b.BriefReport();
}

TEST(Speedup, IpoptStallStopNeverEndsAnInfeasibleRun) {
  // The camera cannot be 5-6 m from the target: infeasible throughout, however flat the objective.
  const RobotModel model = Sawyer();
  const QuadraticObjective objective(model.Home());
  StartProblemOptions po;
  po.min_distance = 5.0;
  po.max_distance = 6.0;
  const StartProblem problem(model, objective, {}, Vec3(0.0, 0.0, 0.05), po);
  StartProblemData data(problem);
  IpoptStartOptions so = Ipopt(true, 2);
  so.stall_tolerance = 1.0;
  so.max_iterations = 50;
  IpoptStartSolver solver(so);
  const StartResult r = solver.Solve(problem, model.Home(), &data);
  EXPECT_FALSE(r.feasible) << r.BriefReport();
  EXPECT_NE(r.status, StartStatus::Converged);
  EXPECT_EQ(r.message.find("stalled"), std::string::npos) << r.message;
}

TEST(Speedup, InvalidStallOptionsNameTheField) {
  IpoptStartOptions o;
  o.stall_iterations = -1;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("stall_iterations"), std::string::npos) << why;
  o = IpoptStartOptions();
  o.stall_tolerance = std::nan("");
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("stall_tolerance"), std::string::npos) << why;
}

}  // namespace
}  // namespace wts
