// Oracle feasibility and time per scene: the share of generated scenes the privileged oracle can solve
// (ValidateScene), per env type and task, over seeds 0-19. A measurement, not a test.
//   ./build/default/bench/bench_oracle
//   ./build/default/bench/bench_oracle --per_scene [--scenes=N] [--env=E]
//       one line per scene (feasible, reason, grasps found / tried, ms, the tried grasps' failure reasons
//       counted), then a table per env and task: feasible count and median / max ms per scene.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "geometry/scene.h"
#include "sim/scene_validation.h"

namespace {

wts::RobotModel Sawyer() {
  wts::RobotModel model = wts::RobotModel::Shipped("sawyer");
  model.X_WB = wts::RobotBasePose();
  return model;
}

void BM_ValidateScene(benchmark::State& state) {
  const int env = static_cast<int>(state.range(0));
  const wts::Task task = state.range(1) == 0 ? wts::Task::Grasp : wts::Task::Place;
  const wts::RobotModel model = Sawyer();
  int feasible = 0, scenes = 0;
  for (auto _ : state) {
    for (uint64_t seed = 0; seed < 20; ++seed, ++scenes) {
      state.PauseTiming();
      const wts::Scene scene = wts::GenerateScene(wts::EnvSpec{.type = env, .task = task}, seed);
      state.ResumeTiming();
      feasible += wts::ValidateScene(scene, model).feasible;
    }
  }
  state.SetLabel(task == wts::Task::Grasp ? "grasp" : "place");
  state.counters["feasible"] = static_cast<double>(feasible) / scenes;
  state.counters["s_per_scene"] = benchmark::Counter(
      static_cast<double>(scenes), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_ValidateScene)
    ->ArgsProduct({{1, 2, 3, 4, 5, 6}, {0, 1}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// Failure reasons without the per-object suffix noise: kept whole (they name link and object).
int PerScene(int first, int scenes, int only_env, const wts::ValidateOptions& options) {
  const wts::RobotModel model = Sawyer();
  std::printf("%-4s %-5s %-4s %-3s %7s %5s %5s  %s\n", "env", "task", "seed", "ok", "ms", "found", "tried",
              "reason (or the lift used) | tried grasps' failures, stage/reason x count");
  struct Row {
    int env;
    const char* task;
    int feasible;
    std::vector<double> ms;
  };
  std::vector<Row> rows;
  for (const wts::Task task : {wts::Task::Grasp, wts::Task::Place}) {
    for (int env = 1; env <= 6; ++env) {
      if (only_env > 0 && env != only_env) continue;
      Row row{env, wts::ToString(task), 0, {}};
      for (int seed = first; seed < first + scenes; ++seed) {
        const wts::Scene scene = wts::GenerateScene(wts::EnvSpec{.type = env, .task = task}, seed);
        const auto t0 = std::chrono::steady_clock::now();
        const wts::OracleResult r = wts::ValidateScene(scene, model, options);
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        row.feasible += r.feasible;
        row.ms.push_back(ms);
        std::map<std::string, int> counts;
        for (const std::string& f : r.failures) ++counts[f];
        std::string failures;
        for (const auto& [f, n] : counts) failures += " " + f + "x" + std::to_string(n);
        static const char* const kLifts[] = {"lift_up", "lift_short", "lift_retreat"};
        const char* what = !r.feasible                ? r.reason.c_str()
                           : task == wts::Task::Grasp ? kLifts[static_cast<int>(r.grasp_plan.lift)]
                                                      : "-";
        std::printf("%-4d %-5s %-4d %-3s %7.1f %5d %5d  %s |%s\n", env, wts::ToString(task), seed,
                    r.feasible ? "yes" : "no", ms, r.grasps_found, r.grasps_tried, what, failures.c_str());
      }
      rows.push_back(std::move(row));
    }
  }
  std::printf("\n%-4s %-5s %9s %10s %8s\n", "env", "task", "feasible", "median_ms", "max_ms");
  for (Row& row : rows) {
    std::sort(row.ms.begin(), row.ms.end());
    const double median = row.ms.empty() ? 0 : row.ms[row.ms.size() / 2];
    std::printf("%-4d %-5s %5d/%-3d %10.1f %8.1f\n", row.env, row.task, row.feasible,
                static_cast<int>(row.ms.size()), median, row.ms.empty() ? 0 : row.ms.back());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  bool per_scene = false;
  int first = 0, scenes = 20, env = 0;
  wts::ValidateOptions options;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--per_scene") == 0)
      per_scene = true;
    else if (std::strncmp(argv[i], "--scenes=", 9) == 0)
      scenes = std::atoi(argv[i] + 9);
    else if (std::strncmp(argv[i], "--first=", 8) == 0)
      first = std::atoi(argv[i] + 8);
    else if (std::strncmp(argv[i], "--env=", 6) == 0)
      env = std::atoi(argv[i] + 6);
    else if (std::strncmp(argv[i], "--ik_attempts=", 14) == 0)
      options.arm.ik_attempts = std::atoi(argv[i] + 14);
    else if (std::strncmp(argv[i], "--max_tried=", 12) == 0)
      options.max_grasps_tried = std::atoi(argv[i] + 12);
    else if (std::strncmp(argv[i], "--angles=", 9) == 0)
      options.grasp.num_approach_angles = std::atoi(argv[i] + 9);
    else if (std::strncmp(argv[i], "--samples=", 10) == 0)
      options.grasp.num_samples = options.grasp.num_directed_samples = std::atoi(argv[i] + 10);
    else if (std::strncmp(argv[i], "--inward_weight=", 16) == 0)
      options.grasp.inward_weight = std::atof(argv[i] + 16);
    else if (std::strcmp(argv[i], "--full_lift_only") == 0)
      options.arm.min_lift_height = options.arm.retreat_distance = 0;
    else if (std::strncmp(argv[i], "--max_grasps=", 13) == 0)
      options.grasp.max_grasps = std::atoi(argv[i] + 13);
  }
  if (per_scene) return PerScene(first, scenes, env, options);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
