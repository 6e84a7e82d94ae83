#include "geometry/fcl_shapes.h"

#include <cmath>
#include <string>
#include <vector>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>

#include "geometry/error.h"

namespace wts {

std::shared_ptr<fcl::Convexd> MakeFclConvex(const TriMesh& hull) {
  auto vertices = std::make_shared<std::vector<Eigen::Vector3d>>();
  vertices->reserve(hull.NumVertices());
  for (int i = 0; i < hull.NumVertices(); ++i) vertices->push_back(hull.V.col(i));
  // FCL's face list: for each face, its vertex count then the indices.
  auto faces = std::make_shared<std::vector<int>>();
  faces->reserve(4 * hull.NumFaces());
  for (int f = 0; f < hull.NumFaces(); ++f) {
    faces->push_back(3);
    for (int k = 0; k < 3; ++k) faces->push_back(hull.F(k, f));
  }
  return std::make_shared<fcl::Convexd>(vertices, hull.NumFaces(), faces);
}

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
      return std::make_shared<fcl::Boxd>(shape.size.x() + 2 * m, shape.size.y() + 2 * m, shape.size.z() + 2 * m);
  }
  throw InputError("unknown link shape type " + std::to_string(static_cast<int>(shape.type)));
}

}  // namespace wts
