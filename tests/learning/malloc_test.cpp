// Scoring allocates nothing after warm-up (no allocation in the hot path): malloc is counted (glibc: this
// program's malloc forwards to __libc_malloc, which free() pairs with), Eigen's and operator new's
// allocations included.
#include <gtest/gtest.h>

#include <cstddef>
#include <random>
#include <string>

#include "learning/model.h"
#include "tests/sanitizer.h"

#if defined(__GLIBC__) && !WTS_UNDER_ASAN
#define WTS_COUNT_MALLOC 1
extern "C" void* __libc_malloc(std::size_t);
namespace {
thread_local long g_mallocs = 0;
}
extern "C" void* malloc(std::size_t n) {
  ++g_mallocs;
  return __libc_malloc(n);
}
#endif

namespace wts::learning {
namespace {

#ifdef WTS_COUNT_MALLOC
MatrixX3<float> Cloud(int n, std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  MatrixX3<float> m(n, 3);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(u(rng));
  return m;
}

TEST(Malloc, ScoreAllocatesNothingAfterWarmUp) {
  // "graph+messages": the graph model with position messages (docs/network.md), which ours_vs_naive.sh uses.
  for (const std::string arch : {"graph", "graph+messages", "pointnet-joint", "pointnet-cartesian"}) {
    ModelConfig c;
    c.architecture = arch == "graph+messages" ? "graph" : arch;
    c.preset = "small";
    if (arch == "graph+messages") c.overrides = {{"position_messages", true}};
    auto m = MakeModel<float>(c, 1);
    auto ws = m->MakeWorkspace();
    std::mt19937_64 rng(2);
    SceneClouds<float> scene;
    scene.target = Cloud(600, rng, 0, 0.2);
    scene.obstacle = Cloud(1500, rng, -0.2, 0.4);
    auto enc = m->Encode(scene, *ws);
    RobotInput<float> a, b;
    a.q = VectorX<float>::Zero(7);
    b.q = VectorX<float>::Ones(7);
    a.keypoints = Cloud(8, rng, -0.2, 0.5);
    b.keypoints = Cloud(8, rng, -0.2, 0.5);
    RobotGradient<float> grad;
    m->Score(*enc, a, &grad, *ws);  // warm-up sizes every buffer
    const long before = g_mallocs;
    const float za = m->Score(*enc, a, &grad, *ws);
    const float zb = m->Score(*enc, b, &grad, *ws);
    const float zc = m->Score(*enc, b, nullptr, *ws);
    EXPECT_EQ(g_mallocs - before, 0) << arch;
    EXPECT_NE(za, zb) << arch;  // the counted calls did real work
    EXPECT_EQ(zb, zc) << arch;
    // the counter works: a fresh workspace allocates
    auto fresh = m->MakeWorkspace();
    const long before_fresh = g_mallocs;
    m->Score(*enc, a, &grad, *fresh);
    EXPECT_GT(g_mallocs - before_fresh, 0) << arch;
  }
}
#else
TEST(Malloc, ScoreAllocatesNothingAfterWarmUp) {
  GTEST_SKIP() << "malloc counting needs glibc without ASan";
}
#endif

}  // namespace
}  // namespace wts::learning
