// UnseenAbove (perception/observation.h): the space over what the head camera's top border cuts off.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "geometry/camera.h"
#include "geometry/scene.h"
#include "geometry/transform.h"
#include "perception/observation.h"
#include "perception/raycaster.h"

namespace wts {
namespace {

Cuboid Box(double x, double y, double z, double hx, double hy, double hz, double yaw, Role label,
           int segment) {
  Cuboid c;
  c.X_WB = YawPose(x, y, z, yaw);
  c.half_extents = Vec3(hx, hy, hz);
  c.label = label;
  c.segment = segment;
  return c;
}

// An image whose top row holds `pixels[s]` returns of segment s (the rest of the image: nothing).
DepthImage TopRow(const std::vector<std::pair<int, int>>& pixels) {
  DepthImage image;
  image.Resize(64, 48);
  int u = 0;
  for (const auto& [segment, count] : pixels) {
    for (int k = 0; k < count; ++k, ++u) {
      image.segment[image.Index(u, 0)] = static_cast<uint16_t>(segment);
      image.depth[image.Index(u, 0)] = 1.0f;
    }
  }
  return image;
}

bool Inside(const Cuboid& c, const Vec3& p, double tolerance = 1e-9) {
  return c.Contains(p, tolerance);
}

TEST(Unseen, CutSegmentsThatTouchAreOneRegionFromTheirHighestTopToTheCeiling) {
  const double yaw = 0.4;
  const Vec3 ax(std::cos(yaw), std::sin(yaw), 0), ay(-std::sin(yaw), std::cos(yaw), 0);
  // A shelf's two side boards (segments 3, 4: 40 cm apart, cut) and its back board (5, cut) joining them; a
  // board of it below the border (6, not cut); a box far off (7, cut: a region of its own); a box with too
  // few border pixels (8); the table (1) and a target-labelled segment (2) in the border are never regions.
  const Vec3 c(0.2, -0.1, 0);
  std::vector<Cuboid> cuboids = {
      Box(0, 0, -0.02, 0.5, 0.7, 0.02, 0, Role::Table, 1),
      Box((c + 0.2 * ay).x(), (c + 0.2 * ay).y(), 0.27, 0.12, 0.01, 0.27, yaw, Role::Structure, 3),
      Box((c - 0.2 * ay).x(), (c - 0.2 * ay).y(), 0.25, 0.12, 0.01, 0.25, yaw, Role::Structure, 4),
      Box((c + 0.11 * ax).x(), (c + 0.11 * ax).y(), 0.24, 0.01, 0.2, 0.24, yaw, Role::Structure, 5),
      Box(c.x(), c.y(), 0.33, 0.12, 0.2, 0.01, yaw, Role::Structure, 6),
      Box(-0.3, 0.4, 0.1, 0.03, 0.03, 0.1, 0.0, Role::Obstacle, 7),
      Box(-0.3, -0.4, 0.1, 0.03, 0.03, 0.1, 0.0, Role::Obstacle, 8),
  };
  const DepthImage image = TopRow({{1, 20}, {2, 9}, {3, 6}, {4, 5}, {5, 7}, {7, 5}, {8, 4}});
  UnseenOptions options;
  const std::vector<Cuboid> regions = UnseenAbove(image, cuboids, options);
  ASSERT_EQ(regions.size(), 2u);
  const Cuboid& shelf = regions[0];
  EXPECT_EQ(shelf.segment, 0);
  EXPECT_EQ(shelf.label, Role::Structure);
  // From the highest member top (segment 3: 0.54 m) to the ceiling.
  EXPECT_NEAR(shelf.X_WB.translation().z() - shelf.half_extents.z(), 0.54, 1e-9);
  EXPECT_NEAR(shelf.X_WB.translation().z() + shelf.half_extents.z(), options.ceiling, 1e-9);
  // Its footprint covers every member's, and is the shelf's (40 cm + 2 board thicknesses by 24 cm).
  for (int m : {1, 2, 3}) {
    const Cuboid& b = cuboids[m];
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) {
        const Vec3 corner = b.X_WB * Vec3(sx * b.half_extents.x(), sy * b.half_extents.y(), 0);
        EXPECT_TRUE(Inside(shelf, Vec3(corner.x(), corner.y(), 1.0), 1e-6)) << "member " << m;
      }
    }
  }
  EXPECT_NEAR(2 * shelf.half_extents.head<2>().maxCoeff(), 0.42, 1e-6);
  EXPECT_NEAR(2 * shelf.half_extents.head<2>().minCoeff(), 0.24, 1e-6);
  // Nothing seen is inside it: the uncut board 6 and the members themselves end below it.
  EXPECT_FALSE(Inside(shelf, Vec3(c.x(), c.y(), 0.34)));
  EXPECT_TRUE(Inside(shelf, Vec3(c.x(), c.y(), 0.72)));  // where the shelf's next board would be

  const Cuboid& box = regions[1];
  EXPECT_EQ(box.label, Role::Obstacle);
  EXPECT_TRUE(Inside(box, Vec3(-0.3, 0.4, 0.5)));
  EXPECT_FALSE(Inside(box, Vec3(-0.3, 0.4, 0.19)));
  EXPECT_NEAR(box.half_extents.x(), 0.03, 1e-9);

  // Side boards 10 cm apart from the back board do not join it (group_distance 3 cm).
  cuboids[3] = Box((c + 0.25 * ax).x(), (c + 0.25 * ax).y(), 0.24, 0.01, 0.2, 0.24, yaw, Role::Structure, 5);
  EXPECT_EQ(UnseenAbove(image, cuboids, options).size(), 4u);  // 3, 4, 5 and 7 each alone
  options.enabled = false;
  EXPECT_TRUE(UnseenAbove(image, cuboids, options).empty());
  options.enabled = true;
  options.ceiling = 0.15;  // below every cut top: no region
  EXPECT_TRUE(UnseenAbove(image, cuboids, options).empty());
  options.min_border_pixels = 0;
  EXPECT_THROW(UnseenAbove(image, cuboids, options), InputError);
  options.min_border_pixels = 5;
  options.ceiling = std::nan("");
  EXPECT_THROW(UnseenAbove(image, cuboids, options), InputError);
}

// A shelf taller than the head camera sees: its upper boards were free space in the perceived world; with
// the rule they are inside an unseen region, and the region starts above every structure point observed.
TEST(Unseen, TheUpperBoardsOfATallShelfAreNotFreeSpace) {
  int checked = 0;
  for (uint64_t seed : {1u, 2u}) {
    const Scene scene = GenerateScene(EnvSpec{.type = 5}, seed);
    const Raycaster raycaster(scene);
    ObserveOptions observe;
    observe.build_occupancy = false;
    const Observation with = Observe(raycaster, {HeadCamera(848, 480)}, observe, 3);
    observe.unseen.enabled = false;
    const Observation without = Observe(raycaster, {HeadCamera(848, 480)}, observe, 3);
    std::vector<Cuboid> regions;
    for (const Cuboid& c : with.cuboids) {
      if (c.segment == 0) regions.push_back(c);
    }
    ASSERT_EQ(regions.size(), 1u) << "seed " << seed;
    ASSERT_EQ(with.cuboids.size(), without.cuboids.size() + 1) << "seed " << seed;
    double seen_top = -1;
    for (size_t i = 0; i < with.cloud.points.size(); ++i) {
      if (with.cloud.labels[i] == Role::Structure)
        seen_top = std::max(seen_top, double(with.cloud.points[i].z()));
    }
    EXPECT_GE(regions[0].X_WB.translation().z() - regions[0].half_extents.z(), seen_top - 1e-6);
    for (const SceneObject& o : scene.objects) {
      if (o.role != Role::Structure) continue;
      for (const ConvexPart& part : o.model.parts) {
        const Vec3 lo = part.hull.V.rowwise().minCoeff(), hi = part.hull.V.rowwise().maxCoeff();
        if ((o.X_WO * Vec3(0, 0, lo.z())).z() < seen_top + 0.05) continue;  // a part seen (at least its base)
        const Vec3 centre = o.X_WO * (0.5 * (lo + hi));
        ++checked;
        EXPECT_TRUE(Inside(regions[0], centre)) << "seed " << seed;
        bool in_any = false;
        for (const Cuboid& c : without.cuboids) in_any = in_any || Inside(c, centre);
        EXPECT_FALSE(in_any) << "seed " << seed << ": an unseen board was in the perceived world already";
      }
    }
  }
  EXPECT_GE(checked, 2);  // the two shelves have upper boards above what the camera sees
}

}  // namespace
}  // namespace wts
