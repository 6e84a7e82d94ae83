// Sawyer collision checks per configuration (FK included) against an env-6 scene (shelf + obstacles, seed 1):
//   - the PERCEIVED world: Observe with the head camera at 640x480 -> cuboids + OcTree at 1 cm;
//   - the same cuboids without the OcTree;
//   - the TRUE world (every object's convex parts);
// plus FK alone and MinDistance, over 4096 random configurations within the joint limits (cycled).
// For scale: a bare FCL arm of 8 capsules vs 30 boxes in a DynamicAABBTree manager takes 2.5-3.9 us per
// configuration on this machine (docs/benchmarks.md, "Collision checks").
//
//   bench_collision [--benchmark_repetitions=3]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <memory>
#include <vector>

#include "core/rng.h"
#include "geometry/camera.h"
#include "geometry/scene.h"
#include "perception/observation.h"
#include "perception/raycaster.h"
#include "robot/collision.h"
#include "robot/kinematics.h"

namespace wts {
namespace {

struct Setup {
  RobotModel model = RobotModel::Shipped("sawyer");
  Scene scene;
  CollisionWorld perceived, perceived_boxes, cuboids, truth;
  std::vector<Eigen::VectorXd> qs;
  size_t n_cuboids = 0, n_leaves = 0;

  Setup() {
    model.X_WB = RobotBasePose();
    scene = GenerateScene(EnvSpec{.type = 6}, 1);
    const Raycaster raycaster(scene);
    ObserveOptions options;
    options.occupancy.resolution = 0.01;
    const Observation obs = Observe(raycaster, {HeadCamera(640, 480)}, options, 1);
    perceived = CollisionWorld::FromObservation(obs.cuboids, obs.occupancy.get());
    perceived_boxes = CollisionWorld::FromObservation(obs.cuboids, obs.occupancy.get(),
                                                      CollisionWorld::Occupancy::LeafBoxes);
    cuboids = CollisionWorld::FromObservation(obs.cuboids, nullptr);
    truth = CollisionWorld::FromScene(scene);
    n_cuboids = obs.cuboids.size();
    n_leaves = obs.occupancy ? obs.occupancy->getNumLeafNodes() : 0;
    Rng rng(7);
    for (int i = 0; i < 4096; ++i) {
      Eigen::VectorXd q(model.nq());
      for (int j = 0; j < model.nq(); ++j) q[j] = rng.Uniform(model.lower()[j], model.upper()[j]);
      qs.push_back(q);
    }
    std::fprintf(stderr, "env 6 seed 1: %zu objects, %zu cuboids, OcTree %zu leaves\n", scene.objects.size(),
                 n_cuboids, n_leaves);
  }
};

const Setup& GetSetup() {
  static const Setup setup;
  return setup;
}

enum class WorldKind { Perceived, PerceivedLeafBoxes, Cuboids, True };

const CollisionWorld& World(const Setup& s, WorldKind kind) {
  switch (kind) {
    case WorldKind::Perceived:
      return s.perceived;
    case WorldKind::PerceivedLeafBoxes:
      return s.perceived_boxes;
    case WorldKind::Cuboids:
      return s.cuboids;
    case WorldKind::True:
      return s.truth;
  }
  return s.truth;
}

void Report(benchmark::State& state, long hits, long n) {
  // Seconds per configuration (printed with an SI prefix: "3.1u" = 3.1 us).
  state.counters["s_per_config"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["colliding"] = n > 0 ? static_cast<double>(hits) / static_cast<double>(n) : 0.0;
  state.SetItemsProcessed(n);
}

void BM_InCollision(benchmark::State& state, WorldKind kind, double margin, bool self) {
  const Setup& s = GetSetup();
  RobotData data(s.model);
  CollisionOptions options;
  options.margin = margin;
  options.self_collision = self;
  RobotCollider collider(s.model, World(s, kind), options);
  long n = 0, hits = 0;
  for (auto _ : state) {
    const bool hit = collider.InCollision(&data, s.qs[n & 4095]);
    benchmark::DoNotOptimize(hit);
    hits += hit;
    ++n;
  }
  Report(state, hits, n);
}

void BM_MinDistance(benchmark::State& state, WorldKind kind) {
  const Setup& s = GetSetup();
  RobotData data(s.model);
  RobotCollider collider(s.model, World(s, kind));
  long n = 0, hits = 0;
  for (auto _ : state) {
    ForwardKinematics(s.model, &data, s.qs[n & 4095]);
    const double d = collider.MinDistance(data);
    benchmark::DoNotOptimize(d);
    hits += d <= 0;
    ++n;
  }
  Report(state, hits, n);
}

void BM_ForwardKinematicsOnly(benchmark::State& state) {
  const Setup& s = GetSetup();
  RobotData data(s.model);
  long n = 0;
  for (auto _ : state) {
    ForwardKinematics(s.model, &data, s.qs[n & 4095]);
    benchmark::DoNotOptimize(data.X_WL.data());
    ++n;
  }
  Report(state, 0, n);
}

BENCHMARK(BM_ForwardKinematicsOnly);
BENCHMARK_CAPTURE(BM_InCollision, perceived_cuboids_octree, WorldKind::Perceived, 0.0, true);
BENCHMARK_CAPTURE(BM_InCollision, perceived_cuboids_octree_margin2cm, WorldKind::Perceived, 0.02, true);
BENCHMARK_CAPTURE(BM_InCollision, cuboids_only, WorldKind::Cuboids, 0.0, true);
BENCHMARK_CAPTURE(BM_InCollision, true_world, WorldKind::True, 0.0, true);
// World only (no self-collision): comparable with the bare FCL arm above, which has no self-collision.
BENCHMARK_CAPTURE(BM_InCollision, perceived_world_only, WorldKind::Perceived, 0.0, false);
BENCHMARK_CAPTURE(BM_InCollision, perceived_leaf_boxes, WorldKind::PerceivedLeafBoxes, 0.0, true);
BENCHMARK_CAPTURE(BM_InCollision, perceived_leaf_boxes_world_only, WorldKind::PerceivedLeafBoxes, 0.0, false);
BENCHMARK_CAPTURE(BM_InCollision, cuboids_only_world_only, WorldKind::Cuboids, 0.0, false);
BENCHMARK_CAPTURE(BM_InCollision, true_world_only, WorldKind::True, 0.0, false);
BENCHMARK_CAPTURE(BM_MinDistance, cuboids_only, WorldKind::Cuboids);
BENCHMARK_CAPTURE(BM_MinDistance, true_world, WorldKind::True);

}  // namespace
}  // namespace wts

BENCHMARK_MAIN();
