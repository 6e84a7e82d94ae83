#pragma once
// FCL geometry of the robot's link primitives (optionally inflated by a safety margin); the convex parts of
// objects are in geometry/fcl_convex.h.
#include <memory>

#include <fcl/geometry/collision_geometry.h>
#include <fcl/geometry/shape/convex.h>

#include "geometry/fcl_convex.h"
#include "robot/robot_model.h"

namespace wts {

// A link shape in its shape frame S (the caller places it at X_LS): sphere radius r + m; cylinder radius
// r + m and length L + 2m; capsule radius r + m over the same segment length L; box sizes + 2m; convex: an
// fcl::Convexd of the hull, with m > 0 the hull of its vertices each moved to the corners of a cube of half
// size m (the Minkowski sum with that cube: CGAL's convex_hull_3 on 8 points per vertex). So every point
// within m of the original is inside the inflated shape, and every point of it is within m of the original
// (exactly for spheres, capsules and the sides of cylinders; boxes and cylinder rims are inflated to the
// circumscribing box/cylinder of the Minkowski sum, convex hulls to within m sqrt(3), at their corners).
// Throws InputError for m < 0.
std::shared_ptr<fcl::CollisionGeometryd> MakeFclShape(const LinkShape& shape, double margin = 0.0);

}  // namespace wts
