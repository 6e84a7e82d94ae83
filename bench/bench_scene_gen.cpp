// Scene generation time per environment type: median over 100 seeds (goal: env 6 under 20 ms).
//   ./build/default/bench/bench_scene_gen --benchmark_repetitions=1
// Each iteration generates one scene with the next seed, so the reported per-iteration time is the mean;
// the median over seeds is reported as the "median_ms" counter, computed from per-seed timings.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "geometry/scene.h"

namespace {

void BM_GenerateScene(benchmark::State& state) {
  const int env = static_cast<int>(state.range(0));
  std::vector<double> ms;
  uint64_t seed = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    wts::Scene scene = wts::GenerateScene(wts::EnvSpec{.type = env}, seed++ % 100);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    benchmark::DoNotOptimize(scene.objects.data());
  }
  std::sort(ms.begin(), ms.end());
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["p90_ms"] = ms[ms.size() * 9 / 10];
}
BENCHMARK(BM_GenerateScene)->DenseRange(1, 6)->Iterations(100)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
