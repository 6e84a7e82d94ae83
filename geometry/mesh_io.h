#pragma once
// Mesh files in and out through CGAL's IO (implemented in cgal_mesh.cpp): OBJ, OFF, PLY, STL, chosen by the
// file extension. User meshes (ShapeNet, YCB, ...) come in this way.
#include <filesystem>
#include <vector>

#include "geometry/mesh.h"

namespace wts {

// Reads a polygon mesh, triangulates polygons, orients a polygon soup consistently where possible.
// Throws InputError("<file>: <reason>") for a missing, unreadable, malformed or empty file; never crashes.
TriMesh ReadMesh(const std::filesystem::path& file);

// The vertices the faces of a mesh file use (unused ones left out), read with CGAL's IO as ReadMesh reads
// them but without repairing or orienting the faces, and without ReadMesh's 100 m coordinate limit (the
// caller scales them and checks the result): what a convex hull needs of a possibly messy soup. Throws
// InputError("<file>: <reason>") like ReadMesh for a missing, unreadable, malformed or empty file.
Eigen::Matrix3Xd ReadMeshVertices(const std::filesystem::path& file);

// Writes by extension (.obj .off .ply .stl), full double precision, atomically (temp name, then rename).
// Throws IoError naming the file on failure, InputError for an unknown extension.
void WriteMesh(const TriMesh& mesh, const std::filesystem::path& file);

// Convex hull of points with CGAL::convex_hull_3. Throws InputError if fewer than 4 non-coplanar points.
TriMesh ConvexHull(const Eigen::Matrix3Xd& points);

// Properties checked with CGAL's Polygon Mesh Processing.
struct MeshReport {
  bool closed = false;             // every edge has two faces
  bool outward = false;            // closed and positively oriented (positive volume)
  bool self_intersecting = false;  // only computed when requested (it is slow on large meshes)
  double volume = 0.0;             // PMP::volume when closed, else 0
  double area = 0.0;
};
MeshReport InspectMesh(const TriMesh& mesh, bool check_self_intersection = false);

}  // namespace wts
