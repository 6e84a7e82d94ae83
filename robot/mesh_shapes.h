#pragma once
// Collision meshes of URDF links: where a <mesh filename="..."> is (package://, file:// and plain paths), and
// the mesh as the shape the collision code uses, its convex hull (ShapeType::Convex).
//
// Every <mesh> becomes ONE convex hull of its vertices (CGAL's convex_hull_3 on the vertices CGAL's IO reads
// from an STL, OBJ, PLY or OFF file, or Assimp reads from a COLLADA .dae, the URDF scale applied). Vendors'
// collision meshes are simplified envelopes of the links and mostly convex already; where a link is concave
// (a C-shaped bracket, a fork) its hull is coarser than its mesh, which makes collision checks and clearances
// conservative, never optimistic. A robot that needs such a link tighter lists a convex decomposition of it
// as several <collision> elements, one hull each.
#include <filesystem>
#include <string>
#include <vector>

#include "robot/robot_model.h"

namespace wts {

// The package directories searched for package:// filenames: `package_paths`, then the entries of the
// ROS_PACKAGE_PATH environment variable (colon separated, empty entries skipped), in order.
std::vector<std::filesystem::path> PackageSearchPath(const std::vector<std::filesystem::path>& package_paths);

// The file a URDF mesh filename names. package://PKG/REST: D/PKG/REST for the first D of `search` that has a
// directory PKG, or that is itself a directory named PKG (then D/REST). file://PATH and PATH: PATH, a
// relative one against base_dir. Throws InputError("<where>: collision mesh filename '<uri>': ...") for an
// empty filename, a package:// without package or path, another scheme (http://), or a package no directory
// of `search` holds (the message lists them).
std::filesystem::path ResolveMeshFilename(const std::string& uri, const std::filesystem::path& base_dir,
                                          const std::vector<std::filesystem::path>& search,
                                          const std::string& where);

// A convex link shape at X_LS: the hull of the points (3 x n, in the shape frame S), size = the full sizes
// of its bounding box in S. Throws InputError("<where>: ...") for a non-finite point or fewer than 4
// non-coplanar points.
LinkShape MakeConvexShape(const Eigen::Matrix3Xd& points_S, const Isometry3& X_LS, const std::string& where);

// The shape of <mesh filename="uri" scale="scale"/> at X_LS: the filename resolved (ResolveMeshFilename),
// the file's vertices read (ReadMeshVertices; ReadColladaVertices for .dae), scaled per axis, hulled. Throws
// InputError("<where>: collision mesh filename '<uri>': ...") for: the resolution errors above, a missing
// file, another extension than .stl .obj .ply .off .dae, an unreadable or empty mesh, scaled
// vertices beyond +-100 m, fewer than 4 non-coplanar vertices; and ("<where>: collision mesh scale ...")
// for a scale that is not positive and finite.
// The vertices of a COLLADA file's meshes in the file's frame, read with Assimp: every node's transform and
// the <unit meter="..."> scale applied, the <up_axis> not (the vertices as written, which is what a ROS
// description's Z_UP meshes mean: coordinates in the link frame). InputError("<file>: ...") for a missing,
// unreadable or malformed file and one without vertices. Assimp holds vertices as floats (1e-7 relative).
Eigen::Matrix3Xd ReadColladaVertices(const std::filesystem::path& file);

LinkShape LoadMeshShape(const std::string& uri, const Vec3& scale, const Isometry3& X_LS,
                        const std::filesystem::path& base_dir,
                        const std::vector<std::filesystem::path>& search, const std::string& where);

}  // namespace wts
