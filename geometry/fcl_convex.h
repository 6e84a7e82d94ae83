#pragma once
// FCL geometry of a convex part: the convex hulls of object parts as fcl::Convexd (scene generation, the true
// collision world, the oracles).
#include <memory>

#include <fcl/geometry/shape/convex.h>

#include "geometry/mesh.h"

namespace wts {

// A closed convex triangle mesh (outward normals) as an fcl::Convexd, in the mesh's own frame.
std::shared_ptr<fcl::Convexd> MakeFclConvex(const TriMesh& hull);

}  // namespace wts
