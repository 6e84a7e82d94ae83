#pragma once
// Segmented point clouds in the world frame, their fusion and down-sampling, and the cuboids that are the
// paper's "known obstacles" (the table plus a box per segmented obstacle).
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "geometry/camera.h"
#include "geometry/depth_image.h"
#include "geometry/scene.h"

namespace wts {

struct SegmentInfo;

using PointLabel = Role;  // table / target / obstacle / structure

struct SegmentedCloud {
  std::vector<Eigen::Vector3f> points;   // (N) world frame, m
  std::vector<PointLabel> labels;        // (N)
  std::vector<uint16_t> segments;        // (N) segment id (1 + index into the segment table)

  size_t Size() const { return points.size(); }
  size_t Count(PointLabel label) const;
  std::vector<Eigen::Vector3f> Points(PointLabel label) const;
  void Append(const SegmentedCloud& other);
};

// Back-projects every valid pixel to the world frame; labels from the segment table (ids of 0 are dropped).
SegmentedCloud BackProject(const DepthImage& image, const DepthCamera& camera,
                           const std::vector<SegmentInfo>& segments);

// Concatenation of several views.
SegmentedCloud Fuse(const std::vector<SegmentedCloud>& views);

// One point per occupied voxel (the centroid of its points; label and segment by majority, ties to the
// smallest id). Output order is sorted by voxel key: deterministic.
// The label is the majority label of the voxel's points and the segment the majority segment among the
// points with that label, so label and segment always agree. Throws InputError for voxel <= 0 or not finite,
// a non-finite point, or a point too far out for the voxel size (|p| / voxel >= 2^20).
SegmentedCloud VoxelDownsample(const SegmentedCloud& cloud, double voxel);
// Same, into *out (its buffers are reused: fresh memory is slow here, machine-notes.md). out != &cloud.
void VoxelDownsample(const SegmentedCloud& cloud, double voxel, SegmentedCloud* out);

// Box with a yaw-only orientation (objects rest on horizontal supports): centre X_WB, half extents in B.
struct Cuboid {
  Isometry3 X_WB = Isometry3::Identity();
  Vec3 half_extents = Vec3::Zero();
  PointLabel label = Role::Obstacle;
  int segment = 0;
  bool Contains(const Vec3& p_W, double margin = 0.0) const;
};

struct CuboidOptions {
  int min_points = 10;              // segments with fewer points give no cuboid
  double table_thickness = 0.04;    // the table cuboid extends this far below the fitted top
  double padding = 0.0;             // added to every half extent
  double trim_fraction = 0.03;      // obstacle/structure boxes: outlier trim per axis (0 = every point)
};

// The table (from its points: top plane height and footprint) and one minimum-area gravity-aligned box per
// obstacle and structure segment (2-D convex hull + rotating calipers on the xy projection, z from the
// points). The target gets no cuboid (it is what the skill must reach).
// Throws InputError for a non-finite point.
std::vector<Cuboid> EstimateCuboids(const SegmentedCloud& cloud, const CuboidOptions& options = {});

// 2-D helpers of EstimateCuboids, exposed for tests.
// Convex hull by Andrew's monotone chain: counter-clockwise, no repeated or collinear vertices (1 or 2
// vertices for degenerate input, none for none).
std::vector<Eigen::Vector2d> ConvexHull2(std::vector<Eigen::Vector2d> points);
// Minimum-area enclosing rectangle (rotating calipers over the hull's edges): centre, half extents along the
// rectangle's axes, and angle of its first axis in [0, pi/2).
struct Rectangle2 {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  Eigen::Vector2d half_extents = Eigen::Vector2d::Zero();
  double angle = 0.0;  // rad, first axis = (cos, sin)
};
Rectangle2 MinAreaRectangle(const std::vector<Eigen::Vector2d>& points);
// The cuboid of a rectangle extruded over [z_min, z_max], every half extent padded (EstimateCuboids' boxes,
// UnseenAbove's regions).
Cuboid MakeCuboid(const Rectangle2& rect, double z_min, double z_max, double padding, PointLabel label,
                  int segment);

}  // namespace wts
