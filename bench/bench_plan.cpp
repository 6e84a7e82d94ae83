// RRT-Connect planning time from model.Home() to a viewing configuration, in the perceived world of env 2, 4
// and 6 scenes (goal: median under 50 ms in env 6).
//   ./build/<dir>/bench/bench_plan
// Per env, 100 problems (scene seeds 0..99): the scene, the head camera observation (noise-free, cuboids +
// OctoMap) and a viewing configuration of the target are prepared outside the timed loop: up to 4 from
// SampleViewingConfigurations on the TRUE world with the observed target cloud, the first one that is also
// free in the perceived world at the planner's margin (true-world views often touch the perceived cuboids or
// voxels). Each iteration plans all of them with a 1 s budget. Counters: median / p90 of PlanResult::plan_ms
// (RRT-Connect only) and of the total wall time of PlanPath (shortcutting, interpolation, final check) over
// solved problems; success = solved / problems with a goal, success_valid = solved / problems whose start
// (home) and goal are both free in the perceived world; the statuses; no_goal = no usable view found.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <vector>

#include "geometry/scene.h"
#include "perception/observation.h"
#include "perception/raycaster.h"
#include "planning/planner.h"
#include "robot/collision.h"
#include "robot/viewing.h"

namespace {

using wts::PlanStatus;

constexpr int kProblems = 100;
constexpr uint64_t kPurposeBench = 0xBE7C;

struct Problem {
  wts::CollisionWorld perceived;
  wts::CollisionWorld perceived_leaf_boxes;  // the same, as episodes use it (Occupancy::LeafBoxes)
  Eigen::VectorXd goal;                      // empty: no viewing configuration found
};

struct EnvProblems {
  wts::RobotModel model = wts::RobotModel::Shipped("sawyer");
  std::vector<Problem> problems;
};

const EnvProblems& Problems(int env) {
  static std::map<int, std::unique_ptr<EnvProblems>> cache;
  auto& slot = cache[env];
  if (slot) return *slot;
  slot = std::make_unique<EnvProblems>();
  slot->model.X_WB = wts::RobotBasePose();
  const wts::DepthCamera head = wts::HeadCamera();
  for (int i = 0; i < kProblems; ++i) {
    const uint64_t seed = static_cast<uint64_t>(i);
    const wts::Scene scene = wts::GenerateScene(wts::EnvSpec{.type = env}, seed);
    const wts::Raycaster raycaster(scene);
    const wts::Observation obs = wts::Observe(raycaster, {head}, wts::ObserveOptions{},
                                              wts::StreamKey({kPurposeBench, seed, uint64_t(env)}));
    Problem problem;
    problem.perceived = wts::CollisionWorld::FromObservation(obs.cuboids, obs.occupancy.get());
    problem.perceived_leaf_boxes = wts::CollisionWorld::FromObservation(
        obs.cuboids, obs.occupancy.get(), wts::CollisionWorld::Occupancy::LeafBoxes);
    const wts::CollisionWorld truth = wts::CollisionWorld::FromScene(scene);
    wts::RobotCollider collider(slot->model, truth);
    wts::CollisionOptions perceived_options;
    perceived_options.margin = wts::PlanOptions{}.margin;
    wts::RobotCollider perceived_collider(slot->model, problem.perceived, perceived_options);
    wts::RobotData data(slot->model);
    wts::Rng rng({kPurposeBench, seed, uint64_t(env), 1});
    for (const Eigen::VectorXd& q : wts::SampleViewingConfigurations(
             slot->model, collider, obs.cloud.Points(wts::Role::Target), 4, rng)) {
      if (perceived_collider.InCollision(&data, q)) continue;
      problem.goal = q;
      break;
    }
    slot->problems.push_back(std::move(problem));
  }
  return *slot;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())))];
}

void BM_PlanHomeToView(benchmark::State& state) {
  const int env = static_cast<int>(state.range(0));
  const bool leaf_boxes = state.range(1) != 0;  // 0: the OcTree (the default); 1: leaf boxes (episodes')
  const EnvProblems& set = Problems(env);
  wts::PlanOptions options;
  std::vector<double> plan_ms, total_ms;
  std::map<PlanStatus, int> statuses;
  int with_goal = 0;
  long checks = 0, attempts = 0;
  double all_plan_ms = 0;  // every run's planning time, solved or not (for checks per second)
  for (auto _ : state) {
    for (size_t i = 0; i < set.problems.size(); ++i) {
      const Problem& p = set.problems[i];
      if (p.goal.size() == 0) continue;
      ++with_goal;
      options.seed = i;
      const auto t0 = std::chrono::steady_clock::now();
      const wts::PlanResult r = wts::PlanPath(set.model, leaf_boxes ? p.perceived_leaf_boxes : p.perceived,
                                              set.model.Home(), p.goal, options);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      ++statuses[r.status];
      checks += r.validity_checks;
      all_plan_ms += r.plan_ms;
      attempts += r.attempts;
      if (r.status == PlanStatus::Solved) {
        plan_ms.push_back(r.plan_ms);
        total_ms.push_back(ms);
      }
    }
  }
  const double runs = std::max(1, with_goal);
  state.counters["plan_median_ms"] = Percentile(plan_ms, 0.5);
  state.counters["plan_p90_ms"] = Percentile(plan_ms, 0.9);
  state.counters["total_median_ms"] = Percentile(total_ms, 0.5);
  state.counters["total_p90_ms"] = Percentile(total_ms, 0.9);
  state.counters["success"] = statuses[PlanStatus::Solved] / runs;
  state.counters["success_valid"] =
      statuses[PlanStatus::Solved] /
      std::max(1.0, runs - statuses[PlanStatus::InvalidStart] - statuses[PlanStatus::InvalidGoal]);
  state.counters["timeout"] = statuses[PlanStatus::Timeout];
  state.counters["invalid_goal"] = statuses[PlanStatus::InvalidGoal];
  state.counters["invalid_start"] = statuses[PlanStatus::InvalidStart];
  state.counters["failed"] = statuses[PlanStatus::Failed];
  state.counters["no_goal"] = static_cast<double>(set.problems.size()) * state.iterations() - with_goal;
  state.counters["checks_per_plan"] = checks / runs;
  // The rate that turns PlanOptions::max_checks into seconds on this machine.
  state.counters["checks_per_s"] = all_plan_ms > 0 ? checks / (all_plan_ms / 1000.0) : 0.0;
  state.counters["rrt_runs_per_plan"] =
      attempts / std::max(1.0, runs - statuses[PlanStatus::InvalidStart] - statuses[PlanStatus::InvalidGoal]);
}
BENCHMARK(BM_PlanHomeToView)
    ->ArgNames({"env", "leaf_boxes"})
    ->ArgsProduct({{2, 4, 6}, {0, 1}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
