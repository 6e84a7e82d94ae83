// URDF collision meshes: filename resolution and convex hulls (see mesh_shapes.h).
#include "robot/mesh_shapes.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <system_error>

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "core/bounds.h"
#include "core/error.h"
#include "geometry/mesh_io.h"

namespace wts {
namespace fs = std::filesystem;

namespace {

constexpr const char* kPackageScheme = "package://";
constexpr const char* kFileScheme = "file://";
constexpr double kMaxScale = 1e3;  // a URDF mesh scale: mm -> m is 0.001; anything beyond 1000 is a typo

bool StartsWith(const std::string& s, const char* prefix) {
  return s.rfind(prefix, 0) == 0;
}

bool IsDirectory(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

// The last component of a directory path, also when it ends in a separator ("a/pkg/").
std::string DirectoryName(const fs::path& dir) {
  const fs::path normal = dir.lexically_normal();
  return normal.has_filename() ? normal.filename().string() : normal.parent_path().filename().string();
}

std::string ShowScale(const Vec3& scale) {
  std::ostringstream out;
  out << scale.x() << " " << scale.y() << " " << scale.z();
  return out.str();
}

}  // namespace

std::vector<fs::path> PackageSearchPath(const std::vector<fs::path>& package_paths) {
  std::vector<fs::path> search = package_paths;
  if (const char* env = std::getenv("ROS_PACKAGE_PATH")) {
    std::stringstream entries{std::string(env)};
    for (std::string entry; std::getline(entries, entry, ':');)
      if (!entry.empty()) search.emplace_back(entry);
  }
  return search;
}

fs::path ResolveMeshFilename(const std::string& uri, const fs::path& base_dir,
                             const std::vector<fs::path>& search, const std::string& where) {
  const std::string at = where + ": collision mesh filename '" + uri + "'";
  if (uri.empty()) throw InputError(where + ": collision mesh filename is empty");
  if (StartsWith(uri, kPackageScheme)) {
    const std::string rest = uri.substr(std::string(kPackageScheme).size());
    const size_t slash = rest.find('/');
    const std::string package = rest.substr(0, slash);
    const std::string path = slash == std::string::npos ? std::string() : rest.substr(slash + 1);
    if (package.empty() || path.empty()) throw InputError(at + ": expected package://PACKAGE/PATH");
    for (const fs::path& dir : search) {
      if (IsDirectory(dir / package)) return dir / package / path;
      if (DirectoryName(dir) == package && IsDirectory(dir)) return dir / path;
    }
    if (search.empty())
      throw InputError(at + ": no package directories to find package '" + package +
                       "' in (give them with --package-path DIR or ROS_PACKAGE_PATH)");
    std::string searched;
    for (const fs::path& dir : search) searched += (searched.empty() ? "" : ", ") + dir.string();
    throw InputError(at + ": package '" + package + "' is in none of the package directories searched (" +
                     searched + ")");
  }
  std::string path = uri;
  if (StartsWith(uri, kFileScheme)) {
    path = uri.substr(std::string(kFileScheme).size());
    if (path.empty()) throw InputError(at + ": expected file://PATH");
  } else if (const size_t scheme = uri.find("://"); scheme != std::string::npos) {
    throw InputError(at + ": unsupported scheme '" + uri.substr(0, scheme + 3) +
                     "' (expected package://, file:// or a path)");
  }
  const fs::path file(path);
  return file.is_absolute() ? file : base_dir / file;
}

LinkShape MakeConvexShape(const Eigen::Matrix3Xd& points_S, const Isometry3& X_LS, const std::string& where) {
  if (!points_S.allFinite()) throw InputError(where + ": a vertex is not finite");
  TriMesh hull;
  try {
    hull = ConvexHull(points_S);
  } catch (const InputError&) {
    throw InputError(where + ": no convex hull: its " + std::to_string(points_S.cols()) +
                     " vertices are fewer than 4 or all coplanar");
  }
  LinkShape shape;
  shape.type = ShapeType::Convex;
  shape.size = hull.Bounds().sizes();
  shape.X_LS = X_LS;
  shape.hull = std::make_shared<const ConvexPart>(ConvexPart::FromHull(std::move(hull)));
  return shape;
}

Eigen::Matrix3Xd ReadColladaVertices(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(file.string() + ": file does not exist");
  Assimp::Importer importer;
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* scene = importer.ReadFile(file.string(), 0);
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE))
    throw InputError(file.string() + ": cannot read it as COLLADA (Assimp: " + importer.GetErrorString() +
                     ")");
  std::vector<Vec3> points;
  // Depth first over the node tree with each node's transform to the root (an explicit stack: a hostile file
  // may nest deeply).
  std::vector<std::pair<const aiNode*, aiMatrix4x4>> stack = {
      {scene->mRootNode, scene->mRootNode->mTransformation}};
  while (!stack.empty()) {
    const auto [node, X] = stack.back();
    stack.pop_back();
    for (unsigned i = 0; i < node->mNumMeshes; ++i) {
      if (node->mMeshes[i] >= scene->mNumMeshes) continue;
      const aiMesh* mesh = scene->mMeshes[node->mMeshes[i]];
      for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
        const aiVector3D p = X * mesh->mVertices[v];
        points.emplace_back(p.x, p.y, p.z);
      }
    }
    for (unsigned c = 0; c < node->mNumChildren; ++c)
      stack.emplace_back(node->mChildren[c], X * node->mChildren[c]->mTransformation);
  }
  if (points.empty()) throw InputError(file.string() + ": no mesh vertices in the COLLADA file");
  Eigen::Matrix3Xd V(3, static_cast<Eigen::Index>(points.size()));
  for (size_t i = 0; i < points.size(); ++i) V.col(static_cast<Eigen::Index>(i)) = points[i];
  for (Eigen::Index i = 0; i < V.cols(); ++i) {
    if (!V.col(i).allFinite())
      throw InputError(file.string() + ": vertex " + std::to_string(i) + " is not finite");
  }
  return V;
}

LinkShape LoadMeshShape(const std::string& uri, const Vec3& scale, const Isometry3& X_LS,
                        const fs::path& base_dir, const std::vector<fs::path>& search,
                        const std::string& where) {
  for (int k = 0; k < 3; ++k) {
    if (!(std::isfinite(scale[k]) && scale[k] > 0 && scale[k] <= kMaxScale))
      throw InputError(where + ": collision mesh scale '" + ShowScale(scale) +
                       "' is not 3 positive finite numbers (at most 1000)");
  }
  const fs::path file = ResolveMeshFilename(uri, base_dir, search, where);
  const std::string at = where + ": collision mesh filename '" + uri + "'";
  std::string extension = file.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  Eigen::Matrix3Xd V;
  try {
    V = extension == ".dae" ? ReadColladaVertices(file) : ReadMeshVertices(file);
  } catch (const InputError& e) {
    throw InputError(at + ": " + e.what());
  }
  V = scale.asDiagonal() * V;
  for (Eigen::Index i = 0; i < V.cols(); ++i) {
    if (!(V.col(i).cwiseAbs().maxCoeff() <= kMaxCoordinate))
      throw InputError(at + ": vertex " + std::to_string(i) + " (scaled by '" + ShowScale(scale) +
                       "') is beyond +-100 m");
  }
  return MakeConvexShape(V, X_LS, at);
}

}  // namespace wts
