// Oracle feasibility and time per scene: the share of generated scenes the privileged oracle can solve
// (ValidateScene), per env type and task, over seeds 0-19. A measurement, not a test.
//   ./build/default/bench/bench_oracle
#include <benchmark/benchmark.h>

#include "geometry/scene.h"
#include "sim/grasp_oracle.h"

namespace {

void BM_ValidateScene(benchmark::State& state) {
  const int env = static_cast<int>(state.range(0));
  const wts::Task task = state.range(1) == 0 ? wts::Task::Grasp : wts::Task::Place;
  wts::RobotModel model = wts::RobotModel::Shipped("sawyer");
  model.X_WB = wts::RobotBasePose();
  int feasible = 0, scenes = 0;
  for (auto _ : state) {
    for (uint64_t seed = 0; seed < 20; ++seed, ++scenes) {
      const wts::Scene scene = wts::GenerateScene(wts::EnvSpec{.type = env, .task = task}, seed);
      feasible += wts::ValidateScene(scene, model).feasible;
    }
  }
  state.SetLabel(task == wts::Task::Grasp ? "grasp" : "place");
  state.counters["feasible"] = static_cast<double>(feasible) / scenes;
  state.counters["s_per_scene"] =
      benchmark::Counter(static_cast<double>(scenes), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_ValidateScene)->ArgsProduct({{1, 2, 3, 4, 5, 6}, {0, 1}})->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
