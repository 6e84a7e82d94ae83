#include "robot/fcl_shapes.h"

#include <cmath>
#include <string>
#include <vector>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>

#include "core/error.h"
#include "geometry/mesh_io.h"

namespace wts {
namespace {

// The hull of every vertex moved to the 8 corners of a cube of half size m: the Minkowski sum of the hull and
// the cube, which holds every point within m of the hull.
TriMesh InflatedHull(const TriMesh& hull, double m) {
  Eigen::Matrix3Xd points(3, 8 * hull.NumVertices());
  for (int i = 0; i < hull.NumVertices(); ++i)
    for (int k = 0; k < 8; ++k)
      points.col(8 * i + k) = hull.V.col(i) + m * Vec3(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);
  return ConvexHull(points);
}

}  // namespace

std::shared_ptr<fcl::CollisionGeometryd> MakeFclShape(const LinkShape& shape, double margin) {
  if (!(margin >= 0.0) || !std::isfinite(margin)) {
    throw InputError("collision margin must be finite and >= 0, got " + std::to_string(margin));
  }
  const double m = margin;
  switch (shape.type) {
    case ShapeType::Sphere:
      return std::make_shared<fcl::Sphered>(shape.size.x() + m);
    case ShapeType::Cylinder:
      return std::make_shared<fcl::Cylinderd>(shape.size.x() + m, shape.size.y() + 2 * m);
    case ShapeType::Capsule:
      return std::make_shared<fcl::Capsuled>(shape.size.x() + m, shape.size.y());
    case ShapeType::Box:
      return std::make_shared<fcl::Boxd>(shape.size.x() + 2 * m, shape.size.y() + 2 * m,
                                         shape.size.z() + 2 * m);
    case ShapeType::Convex:
      if (!shape.hull) throw InputError("convex link shape without a hull");
      return MakeFclConvex(m > 0.0 ? InflatedHull(shape.hull->hull, m) : shape.hull->hull);
  }
  throw InputError("unknown link shape type " + std::to_string(static_cast<int>(shape.type)));
}

}  // namespace wts
