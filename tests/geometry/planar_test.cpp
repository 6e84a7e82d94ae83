#include "geometry/planar.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace wts {
namespace {

using Vec2 = Eigen::Vector2d;

TEST(Planar, HullDropsInteriorAndCollinearPoints) {
  std::vector<Vec2> points = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0}, {0.5, 0.5}, {1, 0.5}, {0, 0}};
  const std::vector<Vec2> hull = ConvexHull2(points);
  ASSERT_EQ(hull.size(), 4u);
  double twice_area = 0;
  for (size_t i = 0; i < hull.size(); ++i) {
    const Vec2& a = hull[i];
    const Vec2& b = hull[(i + 1) % hull.size()];
    twice_area += a.x() * b.y() - a.y() * b.x();
  }
  EXPECT_NEAR(twice_area, 2.0, 1e-12);  // counter-clockwise
  EXPECT_EQ(ConvexHull2({{0, 0}, {1, 1}, {2, 2}}).size(), 2u);
  EXPECT_EQ(ConvexHull2({{3, 3}, {3, 3}}).size(), 1u);
}

// Minimum over hull edges by brute force: O(h^2), the reference for the rotating calipers.
double BruteForceMinArea(const std::vector<Vec2>& points) {
  const std::vector<Vec2> hull = ConvexHull2(points);
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < hull.size(); ++i) {
    const Vec2 d = (hull[(i + 1) % hull.size()] - hull[i]).normalized();
    const Vec2 m(-d.y(), d.x());
    double u0 = 1e9, u1 = -1e9, v0 = 1e9, v1 = -1e9;
    for (const Vec2& p : hull) {
      u0 = std::min(u0, d.dot(p));
      u1 = std::max(u1, d.dot(p));
      v0 = std::min(v0, m.dot(p));
      v1 = std::max(v1, m.dot(p));
    }
    best = std::min(best, (u1 - u0) * (v1 - v0));
  }
  return best;
}

TEST(Planar, RotatingCalipersMatchesBruteForce) {
  std::mt19937 rng(11);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 3 + trial % 60;
    const Vec2 scale(1.0 + trial % 5, 0.2 + 0.1 * (trial % 7));
    const double angle = 0.1 * trial;
    const Eigen::Rotation2Dd R(angle);
    std::vector<Vec2> points;
    for (int i = 0; i < n; ++i) points.push_back(R * Vec2(scale.x() * gauss(rng), scale.y() * gauss(rng)));
    const Rectangle2 r = MinAreaRectangle(points);
    const double area = 4 * r.half_extents.x() * r.half_extents.y();
    EXPECT_NEAR(area, BruteForceMinArea(points), 1e-9 * std::max(1.0, area)) << "trial " << trial;
    // Every point lies in the rectangle.
    const Eigen::Rotation2Dd R_r(r.angle);
    for (const Vec2& p : points) {
      const Vec2 q = R_r.inverse() * (p - r.centre);
      EXPECT_LE(std::abs(q.x()), r.half_extents.x() + 1e-9);
      EXPECT_LE(std::abs(q.y()), r.half_extents.y() + 1e-9);
    }
  }
}

}  // namespace
}  // namespace wts
