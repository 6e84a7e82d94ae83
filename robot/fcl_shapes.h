#pragma once
// FCL geometry of the robot's link primitives (optionally inflated by a safety margin); the convex parts of
// objects are in geometry/fcl_convex.h.
#include <memory>

#include <fcl/geometry/collision_geometry.h>
#include <fcl/geometry/shape/convex.h>

#include "geometry/fcl_convex.h"
#include "robot/robot_model.h"

namespace wts {

// A link primitive in its shape frame S (the caller places it at X_LS): sphere radius r + m; cylinder radius
// r + m and length L + 2m; capsule radius r + m over the same segment length L; box sizes + 2m. So every
// point of the inflated shape is within m of the original and every point within m of it is inside
// (exactly for spheres, capsules and the sides of cylinders; boxes and cylinder rims are inflated to
// the circumscribing box/cylinder of the Minkowski sum). Throws InputError for m < 0.
std::shared_ptr<fcl::CollisionGeometryd> MakeFclShape(const LinkShape& shape, double margin = 0.0);

}  // namespace wts
