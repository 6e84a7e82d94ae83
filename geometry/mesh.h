#pragma once
// Triangle meshes as flat Eigen arrays: the currency type between CGAL (construction, hulls, IO,
// validation; confined to cgal_*.cpp), Embree (ray casting), FCL (collision) and Bullet (physics, in sim/).
// Why not CGAL::Surface_mesh at the API: see docs/architecture.md ("Meshes"). geometry/cgal_mesh.h converts
// both ways for code that wants CGAL's algorithms.
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/rng.h"
#include "geometry/transform.h"

namespace wts {

struct TriMesh {
  Eigen::Matrix3Xd V;  // (3, n_vertices) metres, in the mesh's own frame
  Eigen::Matrix3Xi F;  // (3, n_faces) vertex indices, counter-clockwise seen from outside (outward normals)

  int NumVertices() const { return static_cast<int>(V.cols()); }
  int NumFaces() const { return static_cast<int>(F.cols()); }
  bool Empty() const { return V.cols() == 0 || F.cols() == 0; }

  // Appends `other` transformed by X (other's frame expressed in this mesh's frame).
  void Append(const TriMesh& other, const Isometry3& X = Isometry3::Identity());
  TriMesh Transformed(const Isometry3& X) const;
  Eigen::AlignedBox3d Bounds() const;
};

// Volume by the divergence theorem (positive for a closed mesh with outward normals).
double SignedVolume(const TriMesh& mesh);
// Total surface area.
double SurfaceArea(const TriMesh& mesh);
// Throws InputError("<what>: ...") if the mesh is empty, has non-finite coordinates or bad indices.
void CheckMeshValid(const TriMesh& mesh, const std::string& what);

// Vertex k (0..2) of face f.
inline Vec3 FaceVertex(const TriMesh& m, int f, int k) {
  return m.V.col(m.F(k, f));
}

// Area-weighted uniform points on a mesh's surface (the grasp oracle's samples, the privileged experts'
// view of a target). Keeps a reference: `mesh` must outlive it and have at least one face.
class SurfaceSampler {
 public:
  explicit SurfaceSampler(const TriMesh& mesh);
  // A point on the surface, frame of the mesh; *face receives its face.
  Vec3 Sample(Rng& rng, int* face) const;

 private:
  const TriMesh& mesh_;
  std::vector<double> cumulative_;  // (n_faces) cumulative areas
};

// A convex polytope given by its hull mesh; also kept as half-spaces for point-inside tests.
// Convex parts are how objects are handed to FCL and Bullet (the paper: convex decomposition of meshes).
struct ConvexPart {
  TriMesh hull;             // closed convex mesh, outward normals, frame of the owning object
  Eigen::Matrix4Xd planes;  // (4, n_faces) rows n_x n_y n_z d with n.p + d <= 0 inside

  static ConvexPart FromHull(TriMesh hull);  // computes planes from the faces (merging coplanar ones)
  bool Contains(const Vec3& p, double tolerance = 0.0) const;  // point inside (shrunk by tolerance)
  // Signed distance to the nearest face plane: < 0 inside. Exact inside; a lower bound outside.
  double PlaneDistance(const Vec3& p) const;
};

}  // namespace wts
