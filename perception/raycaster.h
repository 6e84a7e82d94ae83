#pragma once
// Embree 3 ray caster, built once per scene (Model/Data split: the committed Embree scene is shared and
// read-only; each render call keeps its own ray packets). Renders z-depth and a per-pixel segment id in
// coherent 4x4 packets (rtcIntersect16 with RTC_INTERSECT_CONTEXT_FLAG_COHERENT), multi-threaded over tiles.
// Where several faces are at the nearest hit's distance (within 1e-5 of it, relative: coplanar faces of
// overlapping boards), the pixel's segment is the smallest of their ids, found by a second, occlusion query
// over that interval: Embree's own choice among them depends on its BVH, which is not reproducible.
#include <memory>
#include <vector>

#include "geometry/camera.h"
#include "geometry/scene.h"
#include "perception/depth_image.h"

namespace wts {

// What a segment id stands for. Objects are one segment each; structures (drawer, shelf) are one segment
// per board (convex part), as an unknown-object segmenter splits furniture into planar pieces.
struct SegmentInfo {
  int object = -1;  // index into Scene::objects
  int part = -1;    // convex part index for structures, -1 for whole objects
  Role role = Role::Obstacle;
};

class Raycaster {
 public:
  explicit Raycaster(const Scene& scene);
  ~Raycaster();
  Raycaster(const Raycaster&) = delete;
  Raycaster& operator=(const Raycaster&) = delete;

  // Renders into *image (resized, buffers reused; every pixel is overwritten). threads: 0 = all cores, 1 =
  // the calling thread only. The result is identical whatever the thread count and from run to run. Hits
  // closer than camera.min_depth get depth 0 but keep their segment id; nothing is hit beyond max_depth.
  // Throws InputError for invalid intrinsics, depth range or thread count.
  void Render(const DepthCamera& camera, DepthImage* image, int threads = 0) const;

  // Single ray in the world frame; returns the hit distance along `dir` (normalised or not: t is in units of
  // |dir|) or +inf, and the segment id (0 = none) if `segment` is given, with Render's rule for equal
  // distances.
  double CastRay(const Vec3& origin, const Vec3& dir, uint16_t* segment = nullptr) const;

  const std::vector<SegmentInfo>& Segments() const { return segments_; }
  size_t NumTriangles() const { return num_triangles_; }
  // Segments with a face coplanar with, facing the same way as, and overlapping another segment's face:
  // the ones whose hits get the equal-distance query (see above).
  size_t NumTieProneSegments() const;

  struct Impl;  // Embree handles (RAII), see raycaster.cpp

 private:
  std::unique_ptr<Impl> impl_;
  std::vector<SegmentInfo> segments_;
  size_t num_triangles_ = 0;
};

}  // namespace wts
