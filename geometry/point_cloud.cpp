#include "geometry/point_cloud.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>

#include "geometry/error.h"
#include "geometry/raycaster.h"

namespace wts {
namespace {

constexpr size_t kNumLabels = 4;  // Role::Table .. Role::Structure

// Throws unless the three parallel arrays agree.
void CheckSizes(const SegmentedCloud& cloud, const char* where) {
  if (cloud.labels.size() != cloud.points.size() || cloud.segments.size() != cloud.points.size()) {
    throw InputError(std::string(where) + ": cloud has " + std::to_string(cloud.points.size()) + " points, " +
                     std::to_string(cloud.labels.size()) + " labels and " +
                     std::to_string(cloud.segments.size()) + " segment ids");
  }
}

void CheckLabel(const SegmentedCloud& cloud, size_t i, const char* where) {
  if (static_cast<size_t>(cloud.labels[i]) >= kNumLabels) {
    throw InputError(std::string(where) + ": point " + std::to_string(i) + " has an invalid label " +
                     std::to_string(static_cast<int>(cloud.labels[i])));
  }
}

// Sizes, labels and finite coordinates.
void CheckCloud(const SegmentedCloud& cloud, const char* where) {
  CheckSizes(cloud, where);
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    CheckLabel(cloud, i, where);
    if (!cloud.points[i].allFinite()) {
      throw InputError(std::string(where) + ": point " + std::to_string(i) + " is not finite");
    }
  }
}

// ---- voxel keys -------------------------------------------------------------------------------------
// A voxel is the integer triple floor(p / voxel), each within [-2^20, 2^20). For sorting, the triple is packed
// relative to the cloud's minimum cell, x in the high bits, then y, then z, each in just enough bits: integer
// order of the packed key = lexicographic order of the triple, and the radix sort makes only as many passes
// as the cloud's extent needs (2 for a 1 m scene at 1 cm).
constexpr double kCellLimit = 1 << 20;

struct KeyedIndex {
  uint64_t key;
  uint32_t index;
};

int64_t CellOf(float x, double inv_voxel, size_t i) {
  const double k = std::floor(static_cast<double>(x) * inv_voxel);
  if (!(k >= -kCellLimit && k < kCellLimit)) {
    throw InputError("VoxelDownsample: point " + std::to_string(i) +
                     " is not finite or too far out for this voxel size (|p| / voxel >= 2^20)");
  }
  return static_cast<int64_t>(k);
}

// Stable LSD radix sort of *items by the low `bits` bits of their keys, 11 bits a pass; *spare is scratch.
void RadixSortByKey(std::vector<KeyedIndex>* items, std::vector<KeyedIndex>* spare, int bits) {
  constexpr int kDigitBits = 11;
  constexpr uint64_t kMask = (uint64_t{1} << kDigitBits) - 1;
  std::array<size_t, kMask + 1> start;
  spare->resize(items->size());
  for (int shift = 0; shift < bits; shift += kDigitBits) {
    start.fill(0);
    for (const KeyedIndex& item : *items) ++start[(item.key >> shift) & kMask];
    size_t sum = 0;
    for (size_t& s : start) sum += std::exchange(s, sum);  // exclusive prefix sum
    for (const KeyedIndex& item : *items) (*spare)[start[(item.key >> shift) & kMask]++] = item;
    items->swap(*spare);
  }
}

// Whether summing the group's coordinates in double is exact, hence independent of the order. A float with
// biased exponent e is a multiple of 2^(max(e, 1) - 150) and below 2^(e - 126) in magnitude, so n of them sum
// exactly in 53 bits when (e_max - e_min) + 24 + bit_width(n) <= 53. This fails only for a voxel mixing
// coordinates whose magnitudes differ by 2^22 or more (next to a coordinate plane; fewer than 128 points).
bool SumIsExact(const SegmentedCloud& cloud, const std::vector<uint32_t>& group) {
  const int count_bits = std::bit_width(group.size());
  for (int a = 0; a < 3; ++a) {
    int e_min = 255, e_max = 0;
    for (const uint32_t i : group) {
      const uint32_t bits = std::bit_cast<uint32_t>(cloud.points[i][a]);
      if ((bits & 0x7fffffffu) == 0) continue;  // +-0 adds nothing
      const int e = static_cast<int>((bits >> 23) & 0xffu);
      e_min = std::min(e_min, std::max(e, 1));
      e_max = std::max(e_max, e);
    }
    if (e_max > 0 && e_max - e_min + 24 + count_bits > 53) return false;
  }
  return true;
}

// Total order on a point's content, used to sum a voxel's points in an order independent of the input order
// when the float sum would not be exact (float addition is not associative).
bool ContentLess(const SegmentedCloud& c, uint32_t a, uint32_t b) {
  const Eigen::Vector3f& pa = c.points[a];
  const Eigen::Vector3f& pb = c.points[b];
  for (int k = 0; k < 3; ++k) {
    if (pa[k] != pb[k]) return pa[k] < pb[k];
  }
  if (c.segments[a] != c.segments[b]) return c.segments[a] < c.segments[b];
  return c.labels[a] < c.labels[b];
}

// Majority value of a small sorted range; ties go to the smallest (the first run of maximal length).
template <typename T>
T SortedMajority(const std::vector<T>& sorted) {
  T best = sorted.front();
  size_t best_count = 0;
  for (size_t b = 0; b < sorted.size();) {
    size_t e = b;
    while (e < sorted.size() && sorted[e] == sorted[b]) ++e;
    if (e - b > best_count) {
      best_count = e - b;
      best = sorted[b];
    }
    b = e;
  }
  return best;
}

// ---- 2-D geometry -----------------------------------------------------------------------------------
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

// ---- SegmentedCloud ---------------------------------------------------------------------------------

size_t SegmentedCloud::Count(PointLabel label) const {
  return static_cast<size_t>(std::count(labels.begin(), labels.end(), label));
}

std::vector<Eigen::Vector3f> SegmentedCloud::Points(PointLabel label) const {
  std::vector<Eigen::Vector3f> out;
  out.reserve(Count(label));
  for (size_t i = 0; i < points.size(); ++i) {
    if (labels[i] == label) out.push_back(points[i]);
  }
  return out;
}

void SegmentedCloud::Append(const SegmentedCloud& other) {
  points.insert(points.end(), other.points.begin(), other.points.end());
  labels.insert(labels.end(), other.labels.begin(), other.labels.end());
  segments.insert(segments.end(), other.segments.begin(), other.segments.end());
}

// ---- back-projection and fusion ---------------------------------------------------------------------

SegmentedCloud BackProject(const DepthImage& image, const DepthCamera& camera,
                           const std::vector<SegmentInfo>& segments) {
  if (image.width != camera.K.width || image.height != camera.K.height) {
    throw InputError("BackProject: image is " + std::to_string(image.width) + "x" +
                     std::to_string(image.height) + " but camera '" + camera.name + "' is " +
                     std::to_string(camera.K.width) + "x" + std::to_string(camera.K.height));
  }
  const size_t num_pixels = static_cast<size_t>(image.width) * image.height;
  if (image.depth.size() != num_pixels || image.segment.size() != num_pixels) {
    throw InputError("BackProject: image buffers do not match its size " + std::to_string(image.width) +
                     "x" + std::to_string(image.height));
  }
  auto valid = [&](size_t i) { return image.depth[i] > 0.0f && std::isfinite(image.depth[i]) && image.segment[i] > 0; };
  size_t count = 0;
  for (size_t i = 0; i < num_pixels; ++i) {
    if (!valid(i)) continue;
    if (image.segment[i] > segments.size()) {
      throw InputError("BackProject: segment id " + std::to_string(image.segment[i]) + " out of range (" +
                       std::to_string(segments.size()) + " segments)");
    }
    ++count;
  }
  SegmentedCloud cloud;
  cloud.points.reserve(count);
  cloud.labels.reserve(count);
  cloud.segments.reserve(count);
  const Mat3 R_WC = camera.X_WC.linear();
  const Vec3 p_WC = camera.X_WC.translation();
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const size_t i = image.Index(u, v);
      if (!valid(i)) continue;
      const Vec3 p_C = static_cast<double>(image.depth[i]) * camera.RayC(u, v);  // z-depth * unit-z ray
      cloud.points.push_back((R_WC * p_C + p_WC).cast<float>());
      cloud.labels.push_back(segments[image.segment[i] - 1].role);
      cloud.segments.push_back(image.segment[i]);
    }
  }
  return cloud;
}

SegmentedCloud Fuse(const std::vector<SegmentedCloud>& views) {
  SegmentedCloud fused;
  size_t total = 0;
  for (const SegmentedCloud& view : views) {
    CheckSizes(view, "Fuse");
    total += view.Size();
  }
  fused.points.reserve(total);
  fused.labels.reserve(total);
  fused.segments.reserve(total);
  for (const SegmentedCloud& view : views) fused.Append(view);
  return fused;
}

// ---- voxel down-sampling ----------------------------------------------------------------------------

SegmentedCloud VoxelDownsample(const SegmentedCloud& cloud, double voxel) {
  SegmentedCloud out;
  VoxelDownsample(cloud, voxel, &out);
  return out;
}

void VoxelDownsample(const SegmentedCloud& cloud, double voxel, SegmentedCloud* out) {
  assert(out != nullptr && out != &cloud);
  if (!(voxel > 0.0) || !std::isfinite(voxel)) {
    throw InputError("VoxelDownsample: voxel size must be positive and finite, got " + std::to_string(voxel));
  }
  CheckSizes(cloud, "VoxelDownsample");
  const size_t n = cloud.Size();
  if (n > std::numeric_limits<uint32_t>::max()) throw InputError("VoxelDownsample: too many points");
  // Per-thread scratch, reused across calls (fresh memory is slow here: machine-notes.md).
  thread_local std::vector<KeyedIndex> keyed;  // (N) packed voxel key and point index, sorted by key
  thread_local std::vector<KeyedIndex> spare;  // (N) radix sort scratch
  thread_local std::vector<uint32_t> group;    // indices of one voxel's points
  thread_local std::vector<uint16_t> votes;    // segment ids of one voxel's majority-label points
  const double inv_voxel = 1.0 / voxel;
  Eigen::Array3<int64_t> lo = Eigen::Array3<int64_t>::Constant(std::numeric_limits<int64_t>::max());
  Eigen::Array3<int64_t> hi = Eigen::Array3<int64_t>::Constant(std::numeric_limits<int64_t>::min());
  for (size_t i = 0; i < n; ++i) {
    CheckLabel(cloud, i, "VoxelDownsample");
    for (int a = 0; a < 3; ++a) {
      const int64_t k = CellOf(cloud.points[i][a], inv_voxel, i);
      lo[a] = std::min(lo[a], k);
      hi[a] = std::max(hi[a], k);
    }
  }
  std::array<int, 3> bits{};  // key bits per axis: enough for the cloud's extent in cells
  for (int a = 0; a < 3 && n > 0; ++a) bits[a] = std::bit_width(static_cast<uint64_t>(hi[a] - lo[a]));
  keyed.resize(n);
  for (size_t i = 0; i < n; ++i) {
    uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const int64_t k = static_cast<int64_t>(std::floor(static_cast<double>(cloud.points[i][a]) * inv_voxel));
      key = (key << bits[a]) | static_cast<uint64_t>(k - lo[a]);
    }
    keyed[i] = {key, static_cast<uint32_t>(i)};
  }
  RadixSortByKey(&keyed, &spare, bits[0] + bits[1] + bits[2]);

  out->points.clear();
  out->labels.clear();
  out->segments.clear();
  for (size_t b = 0; b < n;) {
    size_t e = b + 1;
    while (e < n && keyed[e].key == keyed[b].key) ++e;
    group.clear();
    for (size_t k = b; k < e; ++k) group.push_back(keyed[k].index);
    if (group.size() > 2 && !SumIsExact(cloud, group)) {  // two floats sum the same either way
      std::sort(group.begin(), group.end(), [&](uint32_t x, uint32_t y) { return ContentLess(cloud, x, y); });
    }

    Vec3 sum = Vec3::Zero();
    std::array<size_t, kNumLabels> label_count{};
    for (const uint32_t i : group) {
      sum += cloud.points[i].cast<double>();
      ++label_count[static_cast<size_t>(cloud.labels[i])];
    }
    // Majority label (ties to the smallest), then the majority segment among the points with that label.
    const size_t label = static_cast<size_t>(
        std::max_element(label_count.begin(), label_count.end()) - label_count.begin());
    votes.clear();
    for (const uint32_t i : group) {
      if (static_cast<size_t>(cloud.labels[i]) == label) votes.push_back(cloud.segments[i]);
    }
    if (!std::all_of(votes.begin(), votes.end(), [&](uint16_t s) { return s == votes.front(); })) {
      std::sort(votes.begin(), votes.end());
    }
    out->points.push_back((sum / static_cast<double>(group.size())).cast<float>());
    out->labels.push_back(static_cast<PointLabel>(label));
    out->segments.push_back(SortedMajority(votes));
    b = e;
  }
}

// ---- 2-D hull and minimum-area rectangle ------------------------------------------------------------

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
    cuboids.push_back(MakeCuboid(box.rect, top - options.table_thickness, top, options.padding, Role::Table,
                                 segment));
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
    cuboids.push_back(MakeCuboid(box.rect, box.z_min, box.z_max, options.padding, label, static_cast<int>(s)));
  }
  return cuboids;
}

}  // namespace wts
