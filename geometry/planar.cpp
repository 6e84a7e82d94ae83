#include "geometry/planar.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <utility>

namespace wts {
namespace {

using Vec2 = Eigen::Vector2d;

double Cross(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Rectangle with first axis `axis` (unit) spanning [u0, u1] along it and [v0, v1] along its left normal,
// with the angle reduced to [0, pi/2) (a quarter turn swaps the half extents).
Rectangle2 MakeRectangle(const Vec2& axis, double u0, double u1, double v0, double v1) {
  const Vec2 normal(-axis.y(), axis.x());
  Rectangle2 r;
  r.centre = axis * (0.5 * (u0 + u1)) + normal * (0.5 * (v0 + v1));
  r.half_extents = Vec2(0.5 * (u1 - u0), 0.5 * (v1 - v0));
  constexpr double kQuarter = std::numbers::pi / 2;
  double angle = std::atan2(axis.y(), axis.x());
  const double quarters = std::floor(angle / kQuarter);
  angle -= quarters * kQuarter;
  if (static_cast<int64_t>(quarters) % 2 != 0) std::swap(r.half_extents.x(), r.half_extents.y());
  if (angle >= kQuarter) {  // rounding
    angle -= kQuarter;
    std::swap(r.half_extents.x(), r.half_extents.y());
  }
  r.angle = angle;
  return r;
}

}  // namespace

std::vector<Eigen::Vector2d> ConvexHull2(std::vector<Eigen::Vector2d> points) {
  auto less = [](const Vec2& a, const Vec2& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); };
  std::sort(points.begin(), points.end(), less);
  points.erase(std::unique(points.begin(), points.end()), points.end());
  const size_t n = points.size();
  if (n < 3) return points;
  std::vector<Vec2> hull(2 * n);
  size_t k = 0;
  for (size_t i = 0; i < n; ++i) {  // lower chain, left to right
    while (k >= 2 && Cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (size_t i = n - 1, t = k + 1; i-- > 0;) {  // upper chain, right to left
    while (k >= t && Cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);  // the last point repeats the first
  return hull;
}

Rectangle2 MinAreaRectangle(const std::vector<Eigen::Vector2d>& points) {
  const std::vector<Vec2> hull = ConvexHull2(points);
  const size_t n = hull.size();
  if (n == 0) return {};
  if (n == 1) {
    Rectangle2 r;
    r.centre = hull[0];
    return r;
  }
  if (n == 2) {
    const Vec2 axis = (hull[1] - hull[0]).normalized();
    const double v = Vec2(-axis.y(), axis.x()).dot(hull[0]);
    return MakeRectangle(axis, axis.dot(hull[0]), axis.dot(hull[1]), v, v);
  }
  // Rotating calipers: one side of the minimum rectangle lies on a hull edge. For edge (i, i+1) with unit
  // direction d and inward normal m (the hull is counter-clockwise), the vertices extreme along +d (j),
  // +m (k) and -d (l) only move forward as i advances, so the whole sweep is O(n). Indices grow unbounded
  // and are taken mod n.
  auto at = [&](size_t i) -> const Vec2& { return hull[i % n]; };
  size_t j = 1, k = 1, l = 1;
  double best_area = std::numeric_limits<double>::infinity();
  Rectangle2 best;
  for (size_t i = 0; i < n; ++i) {
    const Vec2 d = (at(i + 1) - at(i)).normalized();
    const Vec2 m(-d.y(), d.x());
    j = std::max(j, i + 1);
    while (j < i + n && d.dot(at(j + 1)) > d.dot(at(j))) ++j;
    k = std::max(k, j);
    while (k < i + n && m.dot(at(k + 1)) > m.dot(at(k))) ++k;
    l = std::max(l, k);
    while (l < i + n && d.dot(at(l + 1)) < d.dot(at(l))) ++l;
    const double u0 = d.dot(at(l)), u1 = d.dot(at(j));
    const double v0 = m.dot(at(i)), v1 = m.dot(at(k));
    const double area = (u1 - u0) * (v1 - v0);
    if (area < best_area) {
      best_area = area;
      best = MakeRectangle(d, u0, u1, v0, v1);
    }
  }
  return best;
}

}  // namespace wts
