#pragma once
// Segmented point clouds in the world frame: back-projection of depth images, fusion of views and voxel
// down-sampling.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "geometry/camera.h"
#include "geometry/scene.h"
#include "perception/depth_image.h"

namespace wts {

struct SegmentInfo;

using PointLabel = Role;  // table / target / obstacle / structure

struct SegmentedCloud {
  std::vector<Eigen::Vector3f> points;  // (N) world frame, m
  std::vector<PointLabel> labels;       // (N)
  std::vector<uint16_t> segments;       // (N) segment id (1 + index into the segment table)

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
// Same, into *out (its buffers are reused: the first touch of freshly mapped memory costs ~11 us per 4 KiB
// page, more than the down-sampling itself). out != &cloud.
void VoxelDownsample(const SegmentedCloud& cloud, double voxel, SegmentedCloud* out);

// Throws InputError naming `where` and the point unless the three arrays have one entry per point, every
// label is a valid PointLabel and every point is finite.
void CheckCloud(const SegmentedCloud& cloud, const char* where);

}  // namespace wts
