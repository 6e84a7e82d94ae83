#pragma once
// Primitive closed meshes (outward normals). Frames: centred at the origin unless stated; axes along z.
#include <vector>

#include <Eigen/Core>

#include "geometry/mesh.h"

namespace wts {

TriMesh MakeBox(const Vec3& size);                                      // centred, edges along x y z
TriMesh MakeCylinder(double radius, double height, int segments = 32);  // centred, axis z
TriMesh MakeFrustum(double r_bottom, double r_top, double height, int segments = 32);  // base at z=0
TriMesh MakeCone(double radius, double height, int segments = 32);  // base at z=0, apex at z=height
TriMesh MakeSphere(double radius, int subdivisions = 3);            // icosphere, vertices on the sphere
TriMesh MakeCapsule(double radius, double length,
                    int segments = 24);  // centred, axis z, length between caps' centres

// Surface of revolution about z of a closed profile polygon in (r, z), r >= 0, listed counter-clockwise
// in the (r, z) half-plane. Points with r == 0 become single poles. The result is closed and outward.
TriMesh MakeRevolved(const std::vector<Eigen::Vector2d>& profile_rz, int segments = 32);
// The vertex MakeRevolved places for profile point (r, z) at angle 2 pi k / segments (k taken modulo
// segments), bit-identical, so that convex parts built from the same profile contain the mesh's vertices.
Vec3 RevolvePoint(const Eigen::Vector2d& rz, int k, int segments);

}  // namespace wts
