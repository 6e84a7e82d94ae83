#include "perception/point_cloud.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "perception/raycaster.h"

namespace wts {
namespace {

// A small camera (W=64, H=48) whose principal point is a pixel centre, at a generic pose.
DepthCamera TestCamera() {
  DepthCamera camera;
  camera.name = "test";
  camera.K.width = 64;
  camera.K.height = 48;
  camera.K.fx = 50.0;
  camera.K.fy = 55.0;
  camera.K.cx = 32.5;  // pixel (32, 24) looks straight down the optical axis
  camera.K.cy = 24.5;
  camera.X_WC = MakePose(Vec3(0.1, -0.2, 0.5), RotationRpy(0.3, -0.2, 0.7));
  return camera;
}

// Fronto-parallel plane at z = 1 m in C; segment 1 on the left half, 2 on the right, with the first row
// segment-less and the last column without depth (both dropped).
DepthImage PlaneImage(const DepthCamera& camera) {
  DepthImage image;
  image.Resize(camera.K.width, camera.K.height);
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const size_t i = image.Index(u, v);
      image.depth[i] = u == image.width - 1 ? 0.0f : 1.0f;
      image.segment[i] = v == 0 ? 0 : (u < image.width / 2 ? 1 : 2);
    }
  }
  return image;
}

std::vector<SegmentInfo> TwoSegments() {
  return {{0, -1, Role::Table}, {2, -1, Role::Obstacle}};
}

TEST(PointCloud, BackProjectPlaneLiesOnThePlaneWithLabels) {
  const DepthCamera camera = TestCamera();
  const DepthImage image = PlaneImage(camera);
  const SegmentedCloud cloud = BackProject(image, camera, TwoSegments());
  const size_t expected = static_cast<size_t>(image.width - 1) * (image.height - 1);
  ASSERT_EQ(cloud.Size(), expected);
  ASSERT_EQ(cloud.labels.size(), expected);
  ASSERT_EQ(cloud.segments.size(), expected);
  const Isometry3 X_CW = camera.X_WC.inverse();
  for (size_t i = 0; i < cloud.Size(); ++i) {
    EXPECT_NEAR((X_CW * cloud.points[i].cast<double>()).z(), 1.0, 1e-6) << "point " << i;
  }
  // Row-major order of the valid pixels: (u, v) is at index (v - 1) * (W - 1) + u.
  auto index = [&](int u, int v) { return static_cast<size_t>(v - 1) * (image.width - 1) + u; };
  struct Probe {
    int u, v;
  };
  for (const Probe& q : {Probe{32, 24}, Probe{0, 1}, Probe{62, 47}, Probe{10, 30}}) {
    // Independent of RayC: x_C = (u + 0.5 - cx) / fx * z, y_C = (v + 0.5 - cy) / fy * z, z_C = z.
    const Vec3 p_C((q.u + 0.5 - camera.K.cx) / camera.K.fx, (q.v + 0.5 - camera.K.cy) / camera.K.fy, 1.0);
    const Vec3 p_W = camera.X_WC * p_C;
    const size_t i = index(q.u, q.v);
    EXPECT_LT((cloud.points[i].cast<double>() - p_W).norm(), 1e-6) << "pixel " << q.u << "," << q.v;
    const bool left = q.u < image.width / 2;
    EXPECT_EQ(cloud.labels[i], left ? Role::Table : Role::Obstacle);
    EXPECT_EQ(cloud.segments[i], left ? 1 : 2);
  }
  EXPECT_LT((cloud.points[index(32, 24)].cast<double>() - camera.X_WC * Vec3(0, 0, 1)).norm(), 1e-6);
  EXPECT_EQ(cloud.Count(Role::Table), static_cast<size_t>(image.width / 2) * (image.height - 1));
  EXPECT_EQ(cloud.Points(Role::Obstacle).size(), cloud.Count(Role::Obstacle));
}

TEST(PointCloud, BackProjectRejectsBadInput) {
  const DepthCamera camera = TestCamera();
  DepthImage image = PlaneImage(camera);
  image.segment[image.Index(5, 7)] = 3;  // only 2 segments in the table
  try {
    BackProject(image, camera, TwoSegments());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("segment id 3"), std::string::npos) << e.what();
  }
  DepthImage small;
  small.Resize(32, 24);
  EXPECT_THROW(BackProject(small, camera, TwoSegments()), InputError);
}

TEST(PointCloud, FuseConcatenatesViews) {
  const DepthCamera camera = TestCamera();
  const SegmentedCloud a = BackProject(PlaneImage(camera), camera, TwoSegments());
  const SegmentedCloud fused = Fuse({a, a});
  ASSERT_EQ(fused.Size(), 2 * a.Size());
  EXPECT_EQ(fused.points[a.Size() + 7], a.points[7]);
  EXPECT_EQ(fused.segments[a.Size() + 7], a.segments[7]);
  EXPECT_EQ(Fuse({}).Size(), 0u);
}

// ---- voxel down-sampling ----------------------------------------------------------------------------

void AddPoint(SegmentedCloud* cloud, const Eigen::Vector3f& p, Role label, uint16_t segment) {
  cloud->points.push_back(p);
  cloud->labels.push_back(label);
  cloud->segments.push_back(segment);
}

TEST(VoxelDownsample, GridCountsCentroidsAndKeyOrder) {
  // 8^3 points at spacing 2.5 cm in [-0.1, 0.1) x [0, 0.2) x [0, 0.2): 4 per axis per 10 cm voxel, so 8
  // voxels of 64 points, centroids at the voxel centres (x = -0.05 tests floor for negative coordinates).
  SegmentedCloud cloud;
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 8; ++j) {
      for (int k = 0; k < 8; ++k) {
        AddPoint(&cloud,
                 Eigen::Vector3f(-0.1f + (i + 0.5f) * 0.025f, (j + 0.5f) * 0.025f, (k + 0.5f) * 0.025f),
                 Role::Obstacle, 4);
      }
    }
  }
  const SegmentedCloud down = VoxelDownsample(cloud, 0.1);
  ASSERT_EQ(down.Size(), 8u);
  ASSERT_EQ(down.labels.size(), 8u);
  ASSERT_EQ(down.segments.size(), 8u);
  for (int n = 0; n < 8; ++n) {  // key order: x slowest, z fastest
    const Eigen::Vector3f expected((n & 4) ? 0.05f : -0.05f, (n & 2) ? 0.15f : 0.05f,
                                   (n & 1) ? 0.15f : 0.05f);
    EXPECT_LT((down.points[n] - expected).norm(), 1e-6f) << "voxel " << n;
    EXPECT_EQ(down.labels[n], Role::Obstacle);
    EXPECT_EQ(down.segments[n], 4);
  }
  EXPECT_EQ(VoxelDownsample(cloud, 0.05).Size(), 64u);
  EXPECT_EQ(VoxelDownsample(cloud, 1.0).Size(), 2u);  // x in [-0.1, 0) and [0, 0.1)
}

TEST(VoxelDownsample, MajorityLabelAndSegmentTiesToSmallest) {
  SegmentedCloud cloud;
  const float h = 0.5f;  // voxel size 1: voxel (c, 0, 0) holds points near (c + h, h, h)
  auto at = [&](int c) { return Eigen::Vector3f(c + h, h, h); };
  // voxel 0: 2 obstacle (5) vs 1 table -> obstacle 5
  AddPoint(&cloud, at(0), Role::Obstacle, 5);
  AddPoint(&cloud, at(0), Role::Table, 1);
  AddPoint(&cloud, at(0), Role::Obstacle, 5);
  // voxel 1: target (2) vs obstacle (5), one each -> the smaller label, target
  AddPoint(&cloud, at(1), Role::Obstacle, 5);
  AddPoint(&cloud, at(1), Role::Target, 2);
  // voxel 2: obstacles 7 and 4, one each -> segment 4
  AddPoint(&cloud, at(2), Role::Obstacle, 7);
  AddPoint(&cloud, at(2), Role::Obstacle, 4);
  // voxel 3: table (1) x3 vs obstacles 3 x2 and 4 x2: obstacle wins 4 to 3, then segment 3 (tie to smallest)
  for (int r = 0; r < 3; ++r) AddPoint(&cloud, at(3), Role::Table, 1);
  for (const uint16_t s : {4, 3, 4, 3}) AddPoint(&cloud, at(3), Role::Obstacle, s);
  const SegmentedCloud down = VoxelDownsample(cloud, 1.0);
  ASSERT_EQ(down.Size(), 4u);
  const Role labels[] = {Role::Obstacle, Role::Target, Role::Obstacle, Role::Obstacle};
  const uint16_t segments[] = {5, 2, 4, 3};
  for (size_t v = 0; v < 4; ++v) {
    EXPECT_EQ(down.labels[v], labels[v]) << "voxel " << v;
    EXPECT_EQ(down.segments[v], segments[v]) << "voxel " << v;
  }
}

TEST(VoxelDownsample, IdenticalUnderInputPermutation) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> coord(-0.15f, 0.15f);
  std::uniform_int_distribution<int> segment(1, 6);
  SegmentedCloud cloud;
  for (int i = 0; i < 20000; ++i) {
    const uint16_t s = static_cast<uint16_t>(segment(rng));
    AddPoint(&cloud, Eigen::Vector3f(coord(rng), coord(rng), coord(rng)), static_cast<Role>(s % 4), s);
  }
  const SegmentedCloud a = VoxelDownsample(cloud, 0.02);
  std::vector<size_t> order(cloud.Size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  SegmentedCloud shuffled;
  for (const size_t i : order) AddPoint(&shuffled, cloud.points[i], cloud.labels[i], cloud.segments[i]);
  const SegmentedCloud b = VoxelDownsample(shuffled, 0.02);
  ASSERT_GT(a.Size(), 1000u);
  ASSERT_EQ(a.Size(), b.Size());
  for (size_t i = 0; i < a.Size(); ++i) {
    ASSERT_EQ(a.points[i], b.points[i]) << "point " << i;  // bitwise: float sums in a fixed order
    ASSERT_EQ(a.labels[i], b.labels[i]) << "point " << i;
    ASSERT_EQ(a.segments[i], b.segments[i]) << "point " << i;
  }
  for (size_t i = 1; i < a.Size(); ++i) {  // sorted by voxel key: lexicographic on floor(p / voxel)
    const Eigen::Array3f ka = (a.points[i - 1].array() / 0.02f).floor();
    const Eigen::Array3f kb = (a.points[i].array() / 0.02f).floor();
    ASSERT_TRUE(std::lexicographical_compare(ka.data(), ka.data() + 3, kb.data(), kb.data() + 3)) << i;
  }
  // The reusing overload gives the same result into a used buffer.
  SegmentedCloud reused = cloud;
  VoxelDownsample(shuffled, 0.02, &reused);
  EXPECT_EQ(reused.points, a.points);
}

TEST(VoxelDownsample, IdenticalUnderPermutationWhenFloatSumsAreInexact) {
  // One voxel of 64 points whose x values span 2^53: summed in double, the 62 tiny values vanish when added
  // after `big` and count when added first, and the difference survives the rounding of the centroid to
  // float.
  const float big = 1.0f + 0x1p-23f;
  const float medium = 0x1p-24f - 0x1p-48f;
  const float tiny = 0x1p-53f - 0x1p-76f;
  std::vector<float> big_first = {big};
  big_first.insert(big_first.end(), 62, tiny);
  big_first.push_back(medium);
  std::vector<float> big_last(big_first.begin() + 1, big_first.end());
  big_last.push_back(big);
  auto naive_mean = [](const std::vector<float>& xs) {
    double sum = 0;
    for (const float x : xs) sum += x;
    return static_cast<float>(sum / static_cast<double>(xs.size()));
  };
  ASSERT_NE(naive_mean(big_first), naive_mean(big_last));  // the case is order-sensitive
  auto downsampled_x = [](const std::vector<float>& xs) {
    SegmentedCloud cloud;
    for (const float x : xs) AddPoint(&cloud, Eigen::Vector3f(x, 0.5f, 0.5f), Role::Obstacle, 1);
    const SegmentedCloud down = VoxelDownsample(cloud, 4.0);
    EXPECT_EQ(down.Size(), 1u);
    return down.points.at(0).x();
  };
  EXPECT_EQ(downsampled_x(big_first), downsampled_x(big_last));
}

TEST(VoxelDownsample, RejectsBadVoxelAndPoints) {
  SegmentedCloud cloud;
  AddPoint(&cloud, Eigen::Vector3f(0, 0, 0), Role::Obstacle, 1);
  for (const double voxel : {0.0, -0.01, std::nan(""), std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(VoxelDownsample(cloud, voxel), InputError) << voxel;
  }
  AddPoint(&cloud, Eigen::Vector3f(0, std::nanf(""), 0), Role::Obstacle, 1);
  EXPECT_THROW(VoxelDownsample(cloud, 0.01), InputError);
  EXPECT_EQ(VoxelDownsample(SegmentedCloud{}, 0.01).Size(), 0u);
}

}  // namespace
}  // namespace wts
