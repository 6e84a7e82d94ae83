#pragma once
// The observation every method is given (DESIGN.md): noisy, segmented, fused clouds from the robot's
// cameras, the known-obstacle cuboids and the occupancy map. One call composes the sensing stages:
//   render (Embree) -> depth noise -> segmentation distortion -> back-projection -> fusion ->
//   voxel down-sampling -> cuboids + OctoMap.
#include <cstdint>
#include <memory>
#include <vector>

#include <octomap/OcTree.h>

#include "geometry/camera.h"
#include "geometry/depth_noise.h"
#include "geometry/occupancy.h"
#include "geometry/point_cloud.h"
#include "geometry/raycaster.h"

namespace wts {

struct ObserveOptions {
  NoiseOptions noise;               // model None by default; the CLI defaults to the paper's (kinect)
  double voxel = 0.005;             // fused cloud down-sampling (m); 0 = keep every point
  CuboidOptions cuboids;
  OccupancyOptions occupancy;
  bool build_occupancy = true;
  int threads = 0;                  // ray casting threads (0 = all cores)
};

struct CameraView {
  DepthCamera camera;
  DepthImage image;                 // after noise and segmentation distortion
  SegmentedCloud cloud;             // back-projected, full resolution
};

struct Observation {
  std::vector<CameraView> views;
  SegmentedCloud cloud;             // fused and down-sampled
  std::vector<Cuboid> cuboids;      // table first, then obstacles and structure boards
  std::unique_ptr<octomap::OcTree> occupancy;
  double render_ms = 0, noise_ms = 0, cloud_ms = 0, cuboid_ms = 0, occupancy_ms = 0;
};

// `key` keys the noise streams (one sub-stream per camera): same key, same observation, any thread count.
Observation Observe(const Raycaster& raycaster, const std::vector<DepthCamera>& cameras,
                    const ObserveOptions& options, uint64_t key);

}  // namespace wts
