// TriMesh operations and convex parts as half-spaces. No CGAL here (see cgal_mesh.cpp).
#include "geometry/mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace wts {

void TriMesh::Append(const TriMesh& other, const Isometry3& X) {
  const Eigen::Index n0 = V.cols();
  const Eigen::Index f0 = F.cols();
  V.conservativeResize(3, n0 + other.V.cols());
  F.conservativeResize(3, f0 + other.F.cols());
  // V_this = X * V_other (each column a point of `other`, expressed in this mesh's frame).
  V.rightCols(other.V.cols()) = X * other.V;
  F.rightCols(other.F.cols()) = other.F.array() + static_cast<int>(n0);
}

TriMesh TriMesh::Transformed(const Isometry3& X) const {
  TriMesh out;
  out.V = X * V;
  out.F = F;
  return out;
}

Eigen::AlignedBox3d TriMesh::Bounds() const {
  Eigen::AlignedBox3d box;  // empty box when there are no vertices
  if (V.cols() > 0) {
    box.min() = V.rowwise().minCoeff();
    box.max() = V.rowwise().maxCoeff();
  }
  return box;
}

double SignedVolume(const TriMesh& mesh) {
  // Divergence theorem: sum over faces of the signed tetrahedra (origin, a, b, c), a.(b x c) / 6.
  double six_v = 0.0;
  for (Eigen::Index f = 0; f < mesh.F.cols(); ++f) {
    const Vec3 a = mesh.V.col(mesh.F(0, f));
    const Vec3 b = mesh.V.col(mesh.F(1, f));
    const Vec3 c = mesh.V.col(mesh.F(2, f));
    six_v += a.dot(b.cross(c));
  }
  return six_v / 6.0;
}

double SurfaceArea(const TriMesh& mesh) {
  double twice_area = 0.0;
  for (Eigen::Index f = 0; f < mesh.F.cols(); ++f) {
    const Vec3 a = mesh.V.col(mesh.F(0, f));
    twice_area += (mesh.V.col(mesh.F(1, f)) - a).cross(mesh.V.col(mesh.F(2, f)) - a).norm();
  }
  return 0.5 * twice_area;
}

void CheckMeshValid(const TriMesh& mesh, const std::string& what) {
  if (mesh.V.cols() == 0) throw InputError(what + ": mesh has no vertices");
  if (mesh.F.cols() == 0) throw InputError(what + ": mesh has no faces");
  for (Eigen::Index i = 0; i < mesh.V.cols(); ++i) {
    if (!mesh.V.col(i).allFinite()) {
      throw InputError(what + ": vertex " + std::to_string(i) + " has a non-finite coordinate");
    }
  }
  const int n = mesh.NumVertices();
  for (Eigen::Index f = 0; f < mesh.F.cols(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int idx = mesh.F(k, f);
      if (idx < 0 || idx >= n) {
        throw InputError(what + ": face " + std::to_string(f) + " has vertex index " + std::to_string(idx) +
                         " out of range (" + std::to_string(n) + " vertices)");
      }
    }
  }
}

ConvexPart ConvexPart::FromHull(TriMesh hull) {
  // Two face planes are the same half-space when their unit normals agree within kNormalTol (cosine
  // distance) and their offsets within kOffsetTol metres: hull triangulations split each flat facet into
  // several triangles, and a duplicated plane only costs time in Contains. Planes are sorted so that equal
  // ones are neighbours (O(n log n); a near-equal pair split by the sort order is merely kept twice).
  constexpr double kNormalTol = 1e-9;
  constexpr double kOffsetTol = 1e-9;
  std::vector<Eigen::Vector4d> all;
  all.reserve(static_cast<size_t>(hull.F.cols()));
  for (Eigen::Index f = 0; f < hull.F.cols(); ++f) {
    const Vec3 a = hull.V.col(hull.F(0, f));
    const Vec3 b = hull.V.col(hull.F(1, f));
    const Vec3 c = hull.V.col(hull.F(2, f));
    const Vec3 cross = (b - a).cross(c - a);
    const double norm = cross.norm();
    if (!(norm > 0.0)) continue;  // degenerate triangle: no plane
    const Vec3 n = cross / norm;
    // Offset from the centroid: less rounding than from a single corner.
    all.emplace_back(n.x(), n.y(), n.z(), -n.dot((a + b + c) / 3.0));
  }
  std::sort(all.begin(), all.end(), [](const Eigen::Vector4d& p, const Eigen::Vector4d& q) {
    return std::lexicographical_compare(p.data(), p.data() + 4, q.data(), q.data() + 4);
  });
  ConvexPart part;
  part.planes.resize(4, static_cast<Eigen::Index>(all.size()));
  Eigen::Index n_planes = 0;
  for (const Eigen::Vector4d& plane : all) {
    if (n_planes > 0) {
      const auto last = part.planes.col(n_planes - 1);
      if (1.0 - plane.head<3>().dot(last.head<3>()) < kNormalTol &&
          std::abs(plane(3) - last(3)) < kOffsetTol) {
        continue;
      }
    }
    part.planes.col(n_planes++) = plane;
  }
  part.planes.conservativeResize(4, n_planes);
  part.hull = std::move(hull);
  return part;
}

double ConvexPart::PlaneDistance(const Vec3& p) const {
  if (planes.cols() == 0) return std::numeric_limits<double>::infinity();  // an empty part contains nothing
  return (planes.topRows<3>().transpose() * p + planes.row(3).transpose()).maxCoeff();
}

bool ConvexPart::Contains(const Vec3& p, double tolerance) const {
  return PlaneDistance(p) <= -tolerance;
}

SurfaceSampler::SurfaceSampler(const TriMesh& mesh) : mesh_(mesh) {
  if (mesh.NumFaces() == 0) throw InputError("surface sampler: the mesh has no faces");
  double total = 0.0;
  for (int f = 0; f < mesh.NumFaces(); ++f) {
    const Vec3 a = FaceVertex(mesh, f, 0);
    total += 0.5 * (FaceVertex(mesh, f, 1) - a).cross(FaceVertex(mesh, f, 2) - a).norm();
    cumulative_.push_back(total);
  }
}

Vec3 SurfaceSampler::Sample(Rng& rng, int* face) const {
  const double r = rng.Uniform() * cumulative_.back();
  const int f =
      static_cast<int>(std::upper_bound(cumulative_.begin(), cumulative_.end(), r) - cumulative_.begin());
  *face = std::min(f, mesh_.NumFaces() - 1);
  const double s = std::sqrt(rng.Uniform()), t = rng.Uniform();
  const Vec3 a = FaceVertex(mesh_, *face, 0), b = FaceVertex(mesh_, *face, 1),
             c = FaceVertex(mesh_, *face, 2);
  return (1.0 - s) * a + s * (1.0 - t) * b + s * t * c;
}

}  // namespace wts
