#include "perception/cuboid.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <utility>

#include "core/error.h"

namespace wts {
namespace {

using Vec2 = Eigen::Vector2d;

// ---- yaw boxes --------------------------------------------------------------------------------------
// Gravity-aligned box around the points of `indices`: min-area rectangle of their xy, z from min to max.
struct YawBox {
  Rectangle2 rect;
  double z_min = 0, z_max = 0;
};

YawBox FitYawBox(const SegmentedCloud& cloud, const std::vector<uint32_t>& indices, std::vector<Vec2>* xy) {
  YawBox box;
  xy->clear();
  box.z_min = std::numeric_limits<double>::infinity();
  box.z_max = -box.z_min;
  for (const uint32_t i : indices) {
    const Eigen::Vector3f& p = cloud.points[i];
    xy->emplace_back(p.x(), p.y());
    box.z_min = std::min(box.z_min, static_cast<double>(p.z()));
    box.z_max = std::max(box.z_max, static_cast<double>(p.z()));
  }
  box.rect = MinAreaRectangle(*xy);
  return box;
}

// ---- outlier trimming -------------------------------------------------------------------------------
// Segmentation bleeding (a band of the target's pixels labelled as the board behind it) and the mixed
// pixels at depth edges put a few points far off a thin board; the min-area box around them swallowed the
// target, or a 2 cm side board came out 16 cm thick. The box is refitted to the points within the
// [q, 1 - q] quantile range along each of its axes (and z), widened by max(5 mm, 10 % of the range). Which
// axes matters: the first fit's are tilted by the outliers themselves, and trimming along tilted axes keeps
// them (a slab of points at an angle to its own axes has a wide quantile range on both). So the trimming
// frame is the yaw whose quantile rectangle has the least area over a 3-degree sweep of [0, 90), if that is
// less than half the first fit's (see below), else the first fit's; the refit's yaw then replaces it until
// the kept points no longer change (at most four rounds). Deterministic: a fixed sweep, ties to the first.

struct TrimScratch {
  std::vector<double> u, v, z, sorted;
  std::vector<uint32_t> sample, kept, previous;
};

// [lo, hi]: the q and 1 - q quantiles of *values (copied into *sorted), widened as above.
void QuantileRange(const std::vector<double>& values, double q, std::vector<double>* sorted, double* lo,
                   double* hi) {
  *sorted = values;
  const size_t n = sorted->size();
  const size_t a = static_cast<size_t>(q * static_cast<double>(n - 1));
  const size_t b = static_cast<size_t>((1.0 - q) * static_cast<double>(n - 1));
  std::nth_element(sorted->begin(), sorted->begin() + static_cast<long>(a), sorted->end());
  *lo = (*sorted)[a];
  std::nth_element(sorted->begin(), sorted->begin() + static_cast<long>(b), sorted->end());
  *hi = (*sorted)[b];
  const double widen = std::max(0.005, 0.1 * (*hi - *lo));
  *lo -= widen;
  *hi += widen;
}

// The widened quantile ranges [u0, u1] x [v0, v1] of the points along the yaw-`angle` axes; the points'
// coordinates along them are left in scratch->u, ->v.
struct QuantileRect {
  double u0, u1, v0, v1;
  double Area() const { return (u1 - u0) * (v1 - v0); }
};
QuantileRect QuantileRectAt(const SegmentedCloud& cloud, const std::vector<uint32_t>& indices, double angle,
                            double q, TrimScratch* scratch) {
  const double c = std::cos(angle), sn = std::sin(angle);
  scratch->u.clear();
  scratch->v.clear();
  for (const uint32_t i : indices) {
    const Eigen::Vector3f& p = cloud.points[i];
    scratch->u.push_back(c * p.x() + sn * p.y());
    scratch->v.push_back(-sn * p.x() + c * p.y());
  }
  QuantileRect r;
  QuantileRange(scratch->u, q, &scratch->sorted, &r.u0, &r.u1);
  QuantileRange(scratch->v, q, &scratch->sorted, &r.v0, &r.v1);
  return r;
}

// The trim above; xy is FitYawBox's scratch.
YawBox TrimmedYawBox(const SegmentedCloud& cloud, const std::vector<uint32_t>& indices, double q,
                     size_t min_points, const YawBox& first, TrimScratch* scratch, std::vector<Vec2>* xy) {
  constexpr int kSweep = 30;  // 3-degree steps over [0, 90)
  // The sweep only picks a frame (the rounds below refine it): quantiles of every k-th point (at most ~500)
  // do for that.
  constexpr size_t kSweepPoints = 500;
  const size_t stride = std::max<size_t>(1, indices.size() / kSweepPoints);
  scratch->sample.clear();
  for (size_t j = 0; j < indices.size(); j += stride) scratch->sample.push_back(indices[j]);
  double angle = first.rect.angle, best_area = std::numeric_limits<double>::infinity(), first_area = 0;
  for (int k = -1; k < kSweep; ++k) {
    const double a = k < 0 ? first.rect.angle : k * (std::numbers::pi / 2) / kSweep;
    const double area = QuantileRectAt(cloud, scratch->sample, a, q, scratch).Area();
    if (k < 0) first_area = area;
    if (area < best_area) {
      best_area = area;
      angle = a;
    }
  }
  // A tilt by outliers inflates the quantile area severalfold (a side board: 7-9 times); for a board or
  // object with 2-D extent it changes by a few percent with the yaw, and its minimum can sit off the true
  // axes (a rotated frame trims a square's corners). So the sweep's frame is taken only if it halves the
  // area.
  if (!(best_area < 0.5 * first_area)) angle = first.rect.angle;
  scratch->z.clear();
  for (const uint32_t i : indices) scratch->z.push_back(cloud.points[i].z());
  double z0, z1;
  QuantileRange(scratch->z, q, &scratch->sorted, &z0, &z1);
  YawBox box = first;
  scratch->previous.clear();
  for (int round = 0; round < 4; ++round) {
    const QuantileRect r = QuantileRectAt(cloud, indices, angle, q, scratch);
    scratch->kept.clear();
    for (size_t j = 0; j < indices.size(); ++j) {
      const double z = cloud.points[indices[j]].z();
      if (scratch->u[j] >= r.u0 && scratch->u[j] <= r.u1 && scratch->v[j] >= r.v0 && scratch->v[j] <= r.v1 &&
          z >= z0 && z <= z1) {
        scratch->kept.push_back(indices[j]);
      }
    }
    if (scratch->kept.size() < min_points || scratch->kept == scratch->previous) break;
    box = FitYawBox(cloud, scratch->kept, xy);
    angle = box.rect.angle;
    std::swap(scratch->kept, scratch->previous);
  }
  return box;
}
}  // namespace

// ---- cuboids ----------------------------------------------------------------------------------------

Cuboid MakeCuboid(const Rectangle2& rect, double z_min, double z_max, double padding, PointLabel label,
                  int segment) {
  Cuboid c;
  c.X_WB = YawPose(rect.centre.x(), rect.centre.y(), 0.5 * (z_min + z_max), rect.angle);
  c.half_extents =
      Vec3(rect.half_extents.x(), rect.half_extents.y(), 0.5 * (z_max - z_min)) + Vec3::Constant(padding);
  c.label = label;
  c.segment = segment;
  return c;
}

bool Cuboid::Contains(const Vec3& p_W, double margin) const {
  const Vec3 p_B = X_WB.inverse(Eigen::Isometry) * p_W;
  return (p_B.cwiseAbs().array() <= (half_extents.array() + margin)).all();
}

std::vector<Cuboid> EstimateCuboids(const SegmentedCloud& cloud, const CuboidOptions& options) {
  CheckCloud(cloud, "EstimateCuboids");
  const size_t min_points = static_cast<size_t>(std::max(options.min_points, 1));

  // Point indices bucketed by segment id (table points pooled apart: one table whatever its segments).
  std::vector<uint32_t> table;
  std::vector<std::vector<uint32_t>> by_segment;
  for (size_t i = 0; i < cloud.Size(); ++i) {
    if (cloud.labels[i] == Role::Table) {
      table.push_back(static_cast<uint32_t>(i));
      continue;
    }
    const uint16_t s = cloud.segments[i];
    if (s >= by_segment.size()) by_segment.resize(s + 1);
    by_segment[s].push_back(static_cast<uint32_t>(i));
  }

  std::vector<Cuboid> cuboids;
  std::vector<Vec2> xy;  // scratch for the hulls
  TrimScratch trim;
  if (table.size() >= min_points) {
    // The top is horizontal (z ~ 0 in W): its height is the median z, robust to points on the edges.
    std::vector<float> z;
    z.reserve(table.size());
    for (const uint32_t i : table) z.push_back(cloud.points[i].z());
    std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
    const double top = z[z.size() / 2];
    int segment = std::numeric_limits<int>::max();
    for (const uint32_t i : table) segment = std::min(segment, static_cast<int>(cloud.segments[i]));
    const YawBox box = FitYawBox(cloud, table, &xy);
    cuboids.push_back(
        MakeCuboid(box.rect, top - options.table_thickness, top, options.padding, Role::Table, segment));
  }
  for (size_t s = 0; s < by_segment.size(); ++s) {
    const std::vector<uint32_t>& indices = by_segment[s];
    if (indices.empty()) continue;
    const PointLabel label = cloud.labels[indices.front()];
    for (const uint32_t i : indices) {
      if (cloud.labels[i] != label) {
        throw InputError("EstimateCuboids: segment " + std::to_string(s) + " has points labelled " +
                         ToString(label) + " and " + ToString(cloud.labels[i]));
      }
    }
    if (label == Role::Target || indices.size() < min_points) continue;
    YawBox box = FitYawBox(cloud, indices, &xy);
    if (options.trim_fraction > 0)
      box = TrimmedYawBox(cloud, indices, options.trim_fraction, min_points, box, &trim, &xy);
    cuboids.push_back(
        MakeCuboid(box.rect, box.z_min, box.z_max, options.padding, label, static_cast<int>(s)));
  }
  return cuboids;
}

}  // namespace wts
