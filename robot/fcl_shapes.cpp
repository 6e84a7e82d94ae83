#include "robot/fcl_shapes.h"

#include <cmath>
#include <string>
#include <vector>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>

#include "core/error.h"

namespace wts {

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
  }
  throw InputError("unknown link shape type " + std::to_string(static_cast<int>(shape.type)));
}

}  // namespace wts
