#pragma once
// FCL geometry from this project's shapes: convex hulls of object parts (scene generation, the true
// collision world) and robot link primitives (optionally inflated by a safety margin).
#include <memory>

#include <fcl/geometry/collision_geometry.h>
#include <fcl/geometry/shape/convex.h>

#include "geometry/mesh.h"
#include "geometry/robot_model.h"

namespace wts {

// A closed convex triangle mesh (outward normals) as an fcl::Convexd, in the mesh's own frame.
std::shared_ptr<fcl::Convexd> MakeFclConvex(const TriMesh& hull);

// A link primitive in its shape frame S (the caller places it at X_LS): sphere radius r + m; cylinder radius
// r + m and length L + 2m; capsule radius r + m over the same segment length L; box sizes + 2m. So every
// point of the inflated shape is within m of the original and every point within m of it is inside
// (exactly for spheres, capsules and the sides of cylinders; boxes and cylinder rims are inflated to
// the circumscribing box/cylinder of the Minkowski sum). Throws InputError for m < 0.
std::shared_ptr<fcl::CollisionGeometryd> MakeFclShape(const LinkShape& shape, double margin = 0.0);

}  // namespace wts
