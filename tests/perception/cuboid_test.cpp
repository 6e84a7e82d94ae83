#include "perception/cuboid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"

namespace wts {
namespace {

using Vec2 = Eigen::Vector2d;

void AddPoint(SegmentedCloud* cloud, const Eigen::Vector3f& p, Role label, uint16_t segment) {
  cloud->points.push_back(p);
  cloud->labels.push_back(label);
  cloud->segments.push_back(segment);
}

struct TrueBox {
  double x, y, yaw;
  Vec3 half;  // the box rests on z = 0
};

// Points on the faces of `box` visible from any of `eyes` (outward normal facing the eye), on a grid of
// `step` that includes the face edges, as a segment with `label`.
void SampleVisibleFaces(const TrueBox& box, const std::vector<Vec3>& eyes, double step, Role label,
                        uint16_t segment, SegmentedCloud* cloud) {
  const Isometry3 X_WB = YawPose(box.x, box.y, box.half.z(), box.yaw);
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {-1.0, 1.0}) {
      Vec3 n_B = Vec3::Zero();
      n_B[axis] = sign;
      const Vec3 centre_W = X_WB * Vec3(n_B.cwiseProduct(box.half));
      const bool visible = std::any_of(eyes.begin(), eyes.end(), [&](const Vec3& eye) {
        return (eye - centre_W).dot(X_WB.linear() * n_B) > 0;
      });
      if (!visible) continue;
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      const int na = static_cast<int>(std::round(2 * box.half[a] / step));
      const int nb = static_cast<int>(std::round(2 * box.half[b] / step));
      for (int i = 0; i <= na; ++i) {
        for (int j = 0; j <= nb; ++j) {
          Vec3 p_B = n_B.cwiseProduct(box.half);
          p_B[a] = -box.half[a] + 2 * box.half[a] * i / na;
          p_B[b] = -box.half[b] + 2 * box.half[b] * j / nb;
          AddPoint(cloud, (X_WB * p_B).cast<float>(), label, segment);
        }
      }
    }
  }
}

double Yaw(const Cuboid& c) {
  return std::atan2(c.X_WB.linear()(1, 0), c.X_WB.linear()(0, 0));
}

TEST(Cuboid, RotatedBoxFromTwoViewpoints) {
  const std::vector<Vec3> eyes = {Vec3(-0.6, -0.5, 0.8), Vec3(0.9, 0.4, 0.7)};
  // The estimate reports yaw in [0, pi/2): 2.0 rad comes back as 2.0 - pi/2 with the extents swapped.
  for (const double yaw : {0.4, 2.0, -0.3}) {
    const TrueBox box{0.3, -0.1, yaw, Vec3(0.05, 0.03, 0.06)};
    SegmentedCloud cloud;
    SampleVisibleFaces(box, eyes, 0.003, Role::Obstacle, 3, &cloud);
    const std::vector<Cuboid> cuboids = EstimateCuboids(cloud);
    ASSERT_EQ(cuboids.size(), 1u) << yaw;
    const Cuboid& c = cuboids[0];
    EXPECT_EQ(c.label, Role::Obstacle);
    EXPECT_EQ(c.segment, 3);
    EXPECT_LT((c.X_WB.translation() - Vec3(box.x, box.y, box.half.z())).norm(), 0.005) << yaw;
    EXPECT_NEAR(c.X_WB.linear()(2, 2), 1.0, 1e-12);  // yaw-only
    const double quarter = std::numbers::pi / 2;
    const double turns = std::round((yaw - Yaw(c)) / quarter);
    EXPECT_NEAR(Yaw(c), yaw - turns * quarter, 0.01) << yaw;
    EXPECT_GE(Yaw(c), 0.0);
    EXPECT_LT(Yaw(c), quarter);
    const bool swapped = static_cast<int>(std::abs(turns)) % 2 == 1;
    const Vec3 expected = swapped ? Vec3(box.half.y(), box.half.x(), box.half.z()) : box.half;
    EXPECT_LT((c.half_extents - expected).cwiseAbs().maxCoeff(), 0.005)
        << yaw << " " << c.half_extents.transpose();
    EXPECT_TRUE(c.Contains(Vec3(box.x, box.y, 0.06)));
    EXPECT_FALSE(c.Contains(Vec3(box.x, box.y, 0.13)));
    EXPECT_TRUE(c.Contains(Vec3(box.x, box.y, 0.13), 0.02));
  }
}

// A drawer's side board (2 cm thick, 64 cm long, 76 cm tall) seen face-on, with 1 % stray points on either
// side of it at opposite ends, as the mixed pixels at the board's depth edges and segmentation bleeding put
// them: up to 15 cm off the board. Their min-area box is tilted by ~13 degrees; trimming along its axes kept
// a slab at that angle, and a real board of this kind came out 16 cm thick (place env 6, seed 1, episode 26).
TEST(Cuboid, StrayPointsNeitherTiltNorThickenAThinBoard) {
  for (const double yaw : {0.0, 0.5, 1.3}) {
    const Mat3 R = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
    const Vec3 centre(0.1, 0.3, 0.38);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    SegmentedCloud cloud;
    auto add = [&](double u, double v, double z) {
      AddPoint(&cloud, (centre + R * Vec3(u, v, z)).cast<float>(), Role::Structure, 6);
    };
    for (int i = 0; i <= 128; ++i) {
      for (int j = 0; j <= 38; ++j)
        add(-0.32 + 0.005 * i, 0.01 + 0.002 * (unit(rng) - 0.5), -0.38 + 0.02 * j);
    }
    const int stray = static_cast<int>(0.01 * cloud.Size());
    for (int k = 0; k < stray; ++k) {
      add(-0.32 + 0.12 * unit(rng), 0.01 + 0.15 * unit(rng), -0.38 + 0.76 * unit(rng));
      add(0.32 - 0.12 * unit(rng), 0.01 - 0.15 * unit(rng), -0.38 + 0.76 * unit(rng));
    }
    const std::vector<Cuboid> cuboids = EstimateCuboids(cloud);
    ASSERT_EQ(cuboids.size(), 1u);
    const Cuboid& c = cuboids[0];
    // Which box axis is the board's length depends on the reported yaw (in [0, pi/2)).
    const double quarter = std::numbers::pi / 2;
    const double turns = std::round((yaw - Yaw(c)) / quarter);
    EXPECT_NEAR(Yaw(c), yaw - turns * quarter, 0.02) << yaw;
    const bool swapped = static_cast<int>(std::abs(turns)) % 2 == 1;
    const double length = swapped ? c.half_extents.y() : c.half_extents.x();
    const double thickness = swapped ? c.half_extents.x() : c.half_extents.y();
    EXPECT_NEAR(length, 0.32, 0.01) << yaw;
    EXPECT_LT(thickness, 0.01) << yaw;  // the face's points span 2 mm; the box stays within a centimetre
    EXPECT_NEAR(c.half_extents.z(), 0.38, 0.01) << yaw;
    EXPECT_LT((c.X_WB.translation() - (centre + R * Vec3(0, 0.01, 0))).head<2>().norm(), 0.01) << yaw;
  }
}

// A table top at z = 0 over [-0.4, 0.4] x [-0.3, 0.3] with 2 mm noise and a few stray points above it.
void AddTable(SegmentedCloud* cloud) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> noise(-0.002f, 0.002f);
  for (int i = 0; i <= 80; ++i) {
    for (int j = 0; j <= 60; ++j) {
      const float z = (i + j) % 19 == 0 ? 0.05f : noise(rng);
      AddPoint(cloud, Eigen::Vector3f(-0.4f + 0.01f * i, -0.3f + 0.01f * j, z), Role::Table, 1);
    }
  }
}

TEST(Cuboid, TableTopHeightFootprintAndThickness) {
  SegmentedCloud cloud;
  AddTable(&cloud);
  CuboidOptions options;
  options.table_thickness = 0.05;
  const std::vector<Cuboid> cuboids = EstimateCuboids(cloud, options);
  ASSERT_EQ(cuboids.size(), 1u);
  const Cuboid& table = cuboids[0];
  EXPECT_EQ(table.label, Role::Table);
  EXPECT_EQ(table.segment, 1);
  const double top = table.X_WB.translation().z() + table.half_extents.z();
  EXPECT_NEAR(top, 0.0, 0.002);
  EXPECT_NEAR(2 * table.half_extents.z(), 0.05, 1e-9);
  const Vec2 footprint = table.half_extents.head<2>();
  const bool along_x = footprint.x() > footprint.y();
  EXPECT_NEAR(along_x ? footprint.x() : footprint.y(), 0.4, 0.005);
  EXPECT_NEAR(along_x ? footprint.y() : footprint.x(), 0.3, 0.005);
  EXPECT_LT(table.X_WB.translation().head<2>().norm(), 0.005);
}

TEST(Cuboid, MinPointsTargetOrderAndPadding) {
  SegmentedCloud cloud;
  const std::vector<Vec3> eyes = {Vec3(0, 0, 1)};
  SampleVisibleFaces({0.2, 0.2, 0.0, Vec3(0.02, 0.02, 0.02)}, eyes, 0.004, Role::Obstacle, 5, &cloud);
  SampleVisibleFaces({-0.2, 0.1, 0.3, Vec3(0.05, 0.02, 0.1)}, eyes, 0.004, Role::Structure, 3, &cloud);
  SampleVisibleFaces({0.0, 0.0, 0.0, Vec3(0.04, 0.04, 0.05)}, eyes, 0.004, Role::Target, 2, &cloud);
  AddTable(&cloud);
  for (int i = 0; i < 9; ++i) AddPoint(&cloud, Eigen::Vector3f(0.1f, 0.01f * i, 0.1f), Role::Obstacle, 7);
  for (int i = 0; i < 10; ++i) AddPoint(&cloud, Eigen::Vector3f(-0.1f, 0.01f * i, 0.1f), Role::Obstacle, 8);
  CuboidOptions options;
  options.padding = 0.01;
  const std::vector<Cuboid> cuboids = EstimateCuboids(cloud, options);
  // table, then segments 3, 5 and 8 (7 has 9 < 10 points; the target 2 gets none)
  ASSERT_EQ(cuboids.size(), 4u);
  EXPECT_EQ(cuboids[0].label, Role::Table);
  EXPECT_EQ(cuboids[1].segment, 3);
  EXPECT_EQ(cuboids[1].label, Role::Structure);
  EXPECT_EQ(cuboids[2].segment, 5);
  EXPECT_EQ(cuboids[3].segment, 8);
  EXPECT_LT((cuboids[2].half_extents - Vec3(0.03, 0.03, 0.03)).cwiseAbs().maxCoeff(), 1e-5);
  options.min_points = 9;
  EXPECT_EQ(EstimateCuboids(cloud, options).size(), 5u);
}

TEST(Cuboid, RejectsNonFinitePoints) {
  SegmentedCloud cloud;
  AddTable(&cloud);
  cloud.points[17].x() = std::numeric_limits<float>::infinity();
  try {
    EstimateCuboids(cloud);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("point 17"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wts
