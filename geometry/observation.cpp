#include "geometry/observation.h"

#include <chrono>

#include "geometry/rng.h"
#include "geometry/stopwatch.h"

namespace wts {
Observation Observe(const Raycaster& raycaster, const std::vector<DepthCamera>& cameras,
                    const ObserveOptions& options, uint64_t key) {
  Observation obs;
  obs.views.resize(cameras.size());
  std::vector<SensorView> sensor_views;
  for (size_t i = 0; i < cameras.size(); ++i) {
    CameraView& view = obs.views[i];
    view.camera = cameras[i];
    auto t0 = std::chrono::steady_clock::now();
    raycaster.Render(view.camera, &view.image, options.threads);
    obs.render_ms += MsSince(t0);

    t0 = std::chrono::steady_clock::now();
    const uint64_t camera_key = StreamKey({key, 0xCA3E7A, i});
    ApplyDepthNoise(options.noise, view.camera.K, StreamKey({camera_key, 1}), &view.image);
    DistortSegmentation(options.noise, StreamKey({camera_key, 2}), &view.image);
    obs.noise_ms += MsSince(t0);

    t0 = std::chrono::steady_clock::now();
    view.cloud = BackProject(view.image, view.camera, raycaster.Segments());
    obs.cloud_ms += MsSince(t0);
    sensor_views.push_back({view.cloud, view.camera.X_WC.translation()});
  }
  auto t0 = std::chrono::steady_clock::now();
  SegmentedCloud fused;  // appended in place: no intermediate copies of the full-resolution views
  for (const CameraView& v : obs.views) fused.Append(v.cloud);
  if (options.voxel > 0) {
    VoxelDownsample(fused, options.voxel, &obs.cloud);
  } else {
    obs.cloud = std::move(fused);
  }
  obs.cloud_ms += MsSince(t0);

  t0 = std::chrono::steady_clock::now();
  obs.cuboids = EstimateCuboids(obs.cloud, options.cuboids);
  obs.cuboid_ms = MsSince(t0);

  if (options.build_occupancy) {
    t0 = std::chrono::steady_clock::now();
    obs.occupancy = BuildOccupancy(sensor_views, options.occupancy);
    obs.occupancy_ms = MsSince(t0);
  }
  return obs;
}

}  // namespace wts
