// The solver callbacks allocate nothing after warm-up: constraint values and Jacobians (both
// aggregations, camera rows), the synthetic objectives and the Ceres cost function. This program's malloc
// counts calls while a flag is set and forwards to glibc's (__libc_malloc), so Eigen's and the standard
// library's allocations are both seen. Not under AddressSanitizer, which owns malloc itself.
#include <atomic>
#include <cstddef>
#include <functional>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "tests/sanitizer.h"

#if !WTS_UNDER_ASAN

#include "geometry/scene.h"
#include "optimize/ceres_solver.h"
#include "optimize/synthetic_objectives.h"

extern "C" void* __libc_malloc(size_t size);

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_mallocs{0};
}  // namespace

extern "C" void* malloc(size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}

namespace wts {
namespace {

// Number of malloc calls made by f.
template <typename F>
long CountMallocs(F&& f) {
  g_mallocs = 0;
  g_counting = true;
  f();
  g_counting = false;
  return g_mallocs.load();
}

Cuboid Box(const Vec3& centre, const Vec3& half) {
  Cuboid c;
  c.X_WB = MakePose(centre);
  c.half_extents = half;
  return c;
}

TEST(Allocation, TheCounterSeesEigenAllocations) {
  // The check must be able to fail: a fresh dynamic vector is one malloc.
  const long n = CountMallocs([] {
    Eigen::VectorXd v(64);
    v.setOnes();
    EXPECT_EQ(v.sum(), 64.0);
  });
  EXPECT_GE(n, 1);
}

TEST(Allocation, EvaluationsAllocateNothingAfterWarmUp) {
  RobotModel model = RobotModel::Shipped("sawyer");
  model.X_WB = RobotBasePose();
  const std::vector<Cuboid> cuboids = {Box(Vec3(0, 0, -0.02), Vec3(0.5, 0.7, 0.02)),
                                       Box(Vec3(0.1, -0.2, 0.06), Vec3(0.04, 0.08, 0.06))};
  const KeypointFieldObjective field(model, {Vec3(0, 0, 0.05)}, {Vec3(0.1, -0.2, 0.1)}, {});
  const PointGoalObjective point(model, model.tool_link(), Vec3::Zero(), Vec3(0, 0, 0.1), 0.01);
  const QuadraticObjective quadratic(model.Home());
  for (ClearanceAggregation aggregation :
       {ClearanceAggregation::PerPair, ClearanceAggregation::PerCuboidSoftMin}) {
    SCOPED_TRACE(ToString(aggregation));
    StartProblemOptions options;
    options.aggregation = aggregation;
    options.clearance_margin = 0.3;  // active penalties in the cost function below
    const StartProblem problem(model, field, cuboids, Vec3(0, 0, 0.05), options);
    StartProblemData data(problem);
    StartCostFunction cost(problem, &data);
    cost.set_weight(1e4);
    Eigen::VectorXd q = model.Home();
    q[1] += 0.3;
    std::vector<double> residuals(cost.num_residuals()), jacobian(cost.num_residuals() * model.nq());
    const double* parameters[] = {q.data()};
    double* jacobians[] = {jacobian.data()};
    auto constraints_jacobian = [&] { problem.EvaluateConstraints(q, true, &data); };
    auto constraints = [&] { problem.EvaluateConstraints(q, false, &data); };
    auto field_gradient = [&] { problem.Score(q, true, &data); };
    auto point_gradient = [&] { point.Evaluate(q, &data.score_grad); };
    auto quadratic_gradient = [&] { quadratic.Evaluate(q, &data.score_grad); };
    auto cost_jacobian = [&] { cost.Evaluate(parameters, residuals.data(), jacobians); };
    auto cost_residuals = [&] { cost.Evaluate(parameters, residuals.data(), nullptr); };
    const std::vector<std::pair<const char*, std::function<void()>>> calls = {
        {"EvaluateConstraints with Jacobian", constraints_jacobian},
        {"EvaluateConstraints", constraints},
        {"KeypointFieldObjective gradient", field_gradient},
        {"PointGoalObjective gradient", point_gradient},
        {"QuadraticObjective gradient", quadratic_gradient},
        {"StartCostFunction Jacobian", cost_jacobian},
        {"StartCostFunction residuals", cost_residuals}};
    for (const auto& [name, call] : calls) {
      call();  // warm-up
      EXPECT_EQ(CountMallocs(call), 0) << name;
    }
  }
}

}  // namespace
}  // namespace wts

#endif  // !WTS_UNDER_ASAN
