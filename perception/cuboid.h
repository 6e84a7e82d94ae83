#pragma once
// The cuboids that are the paper's "known obstacles": the table plus a gravity-aligned box per segmented
// obstacle and structure, fitted to a segmented cloud.
#include <vector>

#include "geometry/planar.h"
#include "geometry/transform.h"
#include "perception/point_cloud.h"

namespace wts {

// Box with a yaw-only orientation (objects rest on horizontal supports): centre X_WB, half extents in B.
struct Cuboid {
  Isometry3 X_WB = Isometry3::Identity();
  Vec3 half_extents = Vec3::Zero();
  PointLabel label = Role::Obstacle;
  int segment = 0;
  bool Contains(const Vec3& p_W, double margin = 0.0) const;
};

struct CuboidOptions {
  int min_points = 10;            // segments with fewer points give no cuboid
  double table_thickness = 0.04;  // the table cuboid extends this far below the fitted top
  double padding = 0.0;           // added to every half extent
  double trim_fraction = 0.03;    // obstacle/structure boxes: outlier trim per axis (0 = every point)
};

// The table (from its points: top plane height and footprint) and one minimum-area gravity-aligned box per
// obstacle and structure segment (2-D convex hull + rotating calipers on the xy projection, z from the
// points). The target gets no cuboid (it is what the skill must reach).
// Throws InputError for a non-finite point.
std::vector<Cuboid> EstimateCuboids(const SegmentedCloud& cloud, const CuboidOptions& options = {});

// The cuboid of a rectangle extruded over [z_min, z_max], every half extent padded (EstimateCuboids' boxes,
// UnseenAbove's regions).
Cuboid MakeCuboid(const Rectangle2& rect, double z_min, double z_max, double padding, PointLabel label,
                  int segment);

}  // namespace wts
