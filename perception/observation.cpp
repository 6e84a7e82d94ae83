#include "perception/observation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "core/error.h"
#include "core/rng.h"
#include "core/stopwatch.h"

namespace wts {
namespace {

// A yaw cuboid's footprint: centre, unit axes and half extents in the xy plane.
struct Footprint {
  Eigen::Vector2d centre, axis[2];
  double half[2];
};

Footprint FootprintOf(const Cuboid& c) {
  Footprint f;
  f.centre = c.X_WB.translation().head<2>();
  const Eigen::Matrix2d r = c.X_WB.linear().topLeftCorner<2, 2>();
  for (int k = 0; k < 2; ++k) {
    f.axis[k] = r.col(k).normalized();
    f.half[k] = c.half_extents[k];
  }
  return f;
}

// Whether the two footprints, each grown by `grow` on every side, overlap (separating axes: the four
// rectangle axes).
bool FootprintsMeet(const Footprint& a, const Footprint& b, double grow) {
  const Eigen::Vector2d d = b.centre - a.centre;
  for (const Footprint* f : {&a, &b}) {
    for (const Eigen::Vector2d& n : f->axis) {
      double ra = 0, rb = 0;
      for (int k = 0; k < 2; ++k) {
        ra += (a.half[k] + grow) * std::abs(a.axis[k].dot(n));
        rb += (b.half[k] + grow) * std::abs(b.axis[k].dot(n));
      }
      if (std::abs(d.dot(n)) > ra + rb) return false;
    }
  }
  return true;
}

int Find(std::vector<int>* parent, int i) {
  while ((*parent)[i] != i) i = (*parent)[i] = (*parent)[(*parent)[i]];
  return i;
}

}  // namespace

bool UnseenOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (border_rows < 1) return fail("border_rows must be >= 1");
  if (min_border_pixels < 1) return fail("min_border_pixels must be >= 1");
  if (!(group_distance >= 0.0) || !std::isfinite(group_distance))
    return fail("group_distance must be >= 0 and finite");
  if (!std::isfinite(ceiling)) return fail("ceiling must be finite");
  return true;
}

std::vector<Cuboid> UnseenAbove(const DepthImage& image, const std::vector<Cuboid>& cuboids,
                                const UnseenOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("unseen-region options: " + why);
  std::vector<Cuboid> out;
  if (!options.enabled || image.width <= 0 || image.height <= 0) return out;
  std::map<int, int> border;  // segment id -> pixels with a return in the border rows
  const int rows = std::min(options.border_rows, image.height);
  for (int v = 0; v < rows; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const size_t i = image.Index(u, v);
      if (image.segment[i] != 0 && image.depth[i] > 0.0f) ++border[image.segment[i]];
    }
  }
  std::vector<int> cut;  // indices into cuboids
  for (size_t i = 0; i < cuboids.size(); ++i) {
    const Cuboid& c = cuboids[i];
    if (c.label != Role::Obstacle && c.label != Role::Structure) continue;
    const auto it = border.find(c.segment);
    if (it != border.end() && it->second >= options.min_border_pixels) cut.push_back(static_cast<int>(i));
  }
  std::sort(cut.begin(), cut.end(), [&](int a, int b) { return cuboids[a].segment < cuboids[b].segment; });
  const int n = static_cast<int>(cut.size());
  std::vector<Footprint> feet;
  for (const int i : cut) feet.push_back(FootprintOf(cuboids[i]));
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (!FootprintsMeet(feet[a], feet[b], 0.5 * options.group_distance)) continue;
      const int ra = Find(&parent, a), rb = Find(&parent, b);
      parent[std::max(ra, rb)] = std::min(ra, rb);  // a group's root is its first member
    }
  }
  for (int root = 0; root < n; ++root) {  // groups in order of their lowest segment id (cut is sorted)
    if (Find(&parent, root) != root) continue;
    std::vector<Eigen::Vector2d> corners;
    double top = -std::numeric_limits<double>::infinity();
    bool structure = false;
    for (int m = 0; m < n; ++m) {
      if (Find(&parent, m) != root) continue;
      const Footprint& f = feet[m];
      for (const double s0 : {-1.0, 1.0}) {
        for (const double s1 : {-1.0, 1.0})
          corners.push_back(f.centre + s0 * f.half[0] * f.axis[0] + s1 * f.half[1] * f.axis[1]);
      }
      const Cuboid& c = cuboids[cut[m]];
      top = std::max(top, c.X_WB.translation().z() + c.half_extents.z());
      structure = structure || c.label == Role::Structure;
    }
    if (!(options.ceiling > top)) continue;
    out.push_back(MakeCuboid(MinAreaRectangle(corners), top, options.ceiling, 0.0,
                             structure ? Role::Structure : Role::Obstacle, 0));
  }
  return out;
}
Observation Observe(const Raycaster& raycaster, const std::vector<DepthCamera>& cameras,
                    const ObserveOptions& options, uint64_t key) {
  std::vector<CameraView> views(cameras.size());
  double render_ms = 0, noise_ms = 0;
  for (size_t i = 0; i < cameras.size(); ++i) {
    CameraView& view = views[i];
    view.camera = cameras[i];
    auto t0 = std::chrono::steady_clock::now();
    raycaster.Render(view.camera, &view.image, options.threads);
    render_ms += MsSince(t0);

    t0 = std::chrono::steady_clock::now();
    const uint64_t camera_key = StreamKey({key, 0xCA3E7A, i});
    ApplyDepthNoise(options.noise, view.camera.K, StreamKey({camera_key, 1}), &view.image);
    DistortSegmentation(options.noise, StreamKey({camera_key, 2}), &view.image);
    noise_ms += MsSince(t0);
  }
  Observation obs = ObserveImages(std::move(views), raycaster.Segments(), options);
  obs.render_ms = render_ms;
  obs.noise_ms = noise_ms;
  return obs;
}

Observation ObserveImages(std::vector<CameraView> views, const std::vector<SegmentInfo>& segments,
                          const ObserveOptions& options) {
  Observation obs;
  obs.views = std::move(views);
  std::vector<SensorView> sensor_views;
  auto t0 = std::chrono::steady_clock::now();
  for (CameraView& view : obs.views) {
    view.cloud = BackProject(view.image, view.camera, segments);
    sensor_views.push_back({view.cloud, view.camera.X_WC.translation()});
  }
  SegmentedCloud fused;  // appended in place: no intermediate copies of the full-resolution views
  for (const CameraView& v : obs.views) fused.Append(v.cloud);
  if (options.voxel > 0) {
    VoxelDownsample(fused, options.voxel, &obs.cloud);
  } else {
    obs.cloud = std::move(fused);
  }
  obs.cloud_ms = MsSince(t0);

  t0 = std::chrono::steady_clock::now();
  obs.cuboids = EstimateCuboids(obs.cloud, options.cuboids);
  if (!obs.views.empty()) {
    const std::vector<Cuboid> unseen = UnseenAbove(obs.views.front().image, obs.cuboids, options.unseen);
    obs.cuboids.insert(obs.cuboids.end(), unseen.begin(), unseen.end());
  }
  obs.cuboid_ms = MsSince(t0);

  if (options.build_occupancy) {
    t0 = std::chrono::steady_clock::now();
    obs.occupancy = BuildOccupancy(sensor_views, options.occupancy);
    obs.occupancy_ms = MsSince(t0);
  }
  return obs;
}

}  // namespace wts
