#include "geometry/fcl_convex.h"

#include <vector>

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

}  // namespace wts
