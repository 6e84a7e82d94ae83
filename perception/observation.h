#pragma once
// The observation every method is given: noisy, segmented, fused clouds from the robot's
// cameras, the known-obstacle cuboids and the occupancy map. One call composes the sensing stages:
//   render (Embree) -> depth noise -> segmentation distortion -> back-projection -> fusion ->
//   voxel down-sampling -> cuboids + OctoMap.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <octomap/OcTree.h>

#include "geometry/camera.h"
#include "perception/cuboid.h"
#include "perception/depth_noise.h"
#include "perception/occupancy.h"
#include "perception/point_cloud.h"
#include "perception/raycaster.h"

namespace wts {

// What the head camera cut off at its image's top border (docs/architecture.md, "Sensing"). The head camera
// (a fixed mount at 0.7 m, looking down at the table) sees a 1.06 m shelf only up to ~0.55 m; its upper
// boards were free space to the planner, and in env 5 and 6 most `path_collision` failures were the arm
// crossing them. A segment with pixels in the top border rows continues beyond the image, upwards (the
// image's up is the world's up for the head camera), by an unknown amount: the space over it is unseen,
// not free. Cut segments whose cuboids lie within group_distance of one another are one object (a shelf's
// side boards and back board; union-find), and each object adds one cuboid: its members' minimum-area xy
// rectangle, from the highest member top up to `ceiling`. The target is never cut into a region (the skill
// must reach it); neither is the table.
struct UnseenOptions {
  bool enabled = true;
  int border_rows = 2;           // the image's top rows that count as its border
  int min_border_pixels = 5;     // a segment with at least this many pixels there is cut by the border
  double group_distance = 0.03;  // m: cut segments' cuboids this near each other are one object
  double ceiling = 1.5;          // m, world z: the unseen region reaches this high (above the robot's reach)
  bool IsValid(std::string* why) const;
};

// The unseen regions over `cuboids` (EstimateCuboids of the fused cloud) that `image`'s top border cuts, as
// cuboids with segment 0 (no segment: collision worlds name them "unseen_<label>") and the label Structure if
// a member is one, else Obstacle. Sorted by their lowest member segment id: deterministic.
// Throws InputError for invalid options.
std::vector<Cuboid> UnseenAbove(const DepthImage& image, const std::vector<Cuboid>& cuboids,
                                const UnseenOptions& options);

struct ObserveOptions {
  NoiseOptions noise;    // model None by default; the CLI defaults to the paper's (kinect)
  double voxel = 0.005;  // fused cloud down-sampling (m); 0 = keep every point
  CuboidOptions cuboids;
  UnseenOptions unseen;  // appended to the cuboids: what the first camera's top border cuts off
  OccupancyOptions occupancy;
  bool build_occupancy = true;
  int threads = 0;  // ray casting threads (0 = all cores)
};

struct CameraView {
  DepthCamera camera;
  DepthImage image;      // after noise and segmentation distortion
  SegmentedCloud cloud;  // back-projected, full resolution
};

struct Observation {
  std::vector<CameraView> views;
  SegmentedCloud cloud;         // fused and down-sampled
  std::vector<Cuboid> cuboids;  // table first, then obstacles and structure boards, then the unseen
                                // regions above what the first camera's top border cuts (UnseenAbove)
  std::unique_ptr<octomap::OcTree> occupancy;
  double render_ms = 0, noise_ms = 0, cloud_ms = 0, cuboid_ms = 0, occupancy_ms = 0;
};

// `key` keys the noise streams (one sub-stream per camera): same key, same observation, any thread count.
Observation Observe(const Raycaster& raycaster, const std::vector<DepthCamera>& cameras,
                    const ObserveOptions& options, uint64_t key);

// The stages after the sensor, on images already taken (a recorded observation, perception/recorded.h, or
// Observe's rendered and distorted ones): back-projection with the segment table (segment id s > 0 is
// segments[s - 1]; its role labels the points), fusion, down-sampling, cuboids, unseen regions, occupancy.
// `views` hold each camera and its image (their clouds are filled here); options.noise and options.threads
// are not used. Observe is its render and noise stages followed by this call, so the same images give the
// same observation.
Observation ObserveImages(std::vector<CameraView> views, const std::vector<SegmentInfo>& segments,
                          const ObserveOptions& options);

}  // namespace wts
