// Generated scenes seen through the perception stack: the target is visible to the head camera with the real
// renderer (not the generator's own check). Generation is single-threaded and keyed by (env, seed):
// tests/geometry/scene_test.cpp SameSeedGivesByteIdenticalJson.
#include <gtest/gtest.h>

#include <string>

#include "geometry/camera.h"
#include "geometry/scene.h"
#include "perception/depth_image.h"
#include "perception/raycaster.h"

namespace wts {
namespace {

class GeneratedSceneVisibility : public ::testing::TestWithParam<int> {};

TEST_P(GeneratedSceneVisibility, TargetSeenByTheHeadCameraFiftySeeds) {
  const int env = GetParam();
  const DepthCamera head = HeadCamera(320, 192);
  DepthImage image;
  for (uint64_t seed = 0; seed < 50; ++seed) {
    SCOPED_TRACE("env " + std::to_string(env) + " seed " + std::to_string(seed));
    const Scene scene = GenerateScene(EnvSpec{.type = env}, seed);
    const Raycaster caster(scene);
    caster.Render(head, &image, 1);
    int target_pixels = 0;
    for (uint16_t id : image.segment)
      target_pixels += id > 0 && caster.Segments()[id - 1].role == Role::Target;
    EXPECT_GE(target_pixels, 20);
  }
}

INSTANTIATE_TEST_SUITE_P(AllEnvs, GeneratedSceneVisibility, ::testing::Range(1, 7));

}  // namespace
}  // namespace wts
