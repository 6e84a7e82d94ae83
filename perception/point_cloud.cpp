#include "perception/point_cloud.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "core/error.h"
#include "perception/raycaster.h"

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

// ---- voxel keys -------------------------------------------------------------------------------------
// A voxel is the integer triple floor(p / voxel), each within [-2^20, 2^20). For sorting, the triple is
// packed relative to the cloud's minimum cell, x in the high bits, then y, then z, each in just enough bits:
// integer order of the packed key = lexicographic order of the triple, and the radix sort makes only as many
// passes as the cloud's extent needs (2 for a 1 m scene at 1 cm).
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

void CheckCloud(const SegmentedCloud& cloud, const char* where) {
  CheckSizes(cloud, where);
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    CheckLabel(cloud, i, where);
    if (!cloud.points[i].allFinite()) {
      throw InputError(std::string(where) + ": point " + std::to_string(i) + " is not finite");
    }
  }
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
    throw InputError("BackProject: image buffers do not match its size " + std::to_string(image.width) + "x" +
                     std::to_string(image.height));
  }
  auto valid = [&](size_t i) {
    return image.depth[i] > 0.0f && std::isfinite(image.depth[i]) && image.segment[i] > 0;
  };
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
  // Per-thread scratch, reused across calls (first touch of freshly mapped memory is slow).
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
    const size_t label =
        static_cast<size_t>(std::max_element(label_count.begin(), label_count.end()) - label_count.begin());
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

}  // namespace wts
