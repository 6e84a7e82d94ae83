// The data JSON of the `wts view` page (see view_data.h).
#include "experiments/view_data.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "core/error.h"
#include "robot/kinematics.h"

namespace wts::cli {

static_assert(std::endian::native == std::endian::little, "typed arrays are written in the machine's order");

std::string Base64(const void* data, size_t bytes) {
  static const char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* in = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((bytes + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes; i += 3) {
    const uint32_t v = (uint32_t{in[i]} << 16) | (uint32_t{in[i + 1]} << 8) | in[i + 2];
    for (int s = 18; s >= 0; s -= 6) out.push_back(kAlphabet[(v >> s) & 63]);
  }
  if (i < bytes) {
    const bool two = i + 1 < bytes;
    const uint32_t v = (uint32_t{in[i]} << 16) | (two ? uint32_t{in[i + 1]} << 8 : 0);
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(two ? kAlphabet[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

namespace {

template <typename T>
ViewJson TypedArray(const char* dtype, const std::vector<T>& values, const std::vector<size_t>& shape) {
  size_t n = 1;
  for (size_t s : shape) n *= s;
  if (n != values.size())
    throw InternalError(std::string("view data: ") + dtype + " array of " + std::to_string(values.size()) +
                        " values for a shape of " + std::to_string(n));
  return ViewJson{
      {"dtype", dtype}, {"shape", shape}, {"b64", Base64(values.data(), values.size() * sizeof(T))}};
}

double Round6(double x) {
  return std::round(x * 1e6) / 1e6;
}

// The 16 entries of X, row-major, appended to *out.
void AppendPose(const Isometry3& X, std::vector<float>* out) {
  const Eigen::Matrix4d M = X.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out->push_back(static_cast<float>(M(r, c)));
}

const char* ShapeName(ShapeType type) {
  switch (type) {
    case ShapeType::Sphere:
      return "sphere";
    case ShapeType::Cylinder:
      return "cylinder";
    case ShapeType::Capsule:
      return "capsule";
    case ShapeType::Box:
      return "box";
    case ShapeType::Convex:
      return "convex";
  }
  return "box";
}

ViewJson Vec3Numbers(const Vec3& v) {
  return ViewJson::array({Round6(v.x()), Round6(v.y()), Round6(v.z())});
}

ViewJson LinksJson(const RobotModel& model) {
  ViewJson links = ViewJson::array();
  for (const RobotLink& link : model.links()) {
    ViewJson shapes = ViewJson::array();
    for (const LinkShape& s : link.shapes) {
      ViewJson shape{
          {"type", ShapeName(s.type)}, {"size", Vec3Numbers(s.size)}, {"X_LS", PoseNumbers(s.X_LS)}};
      if (s.type == ShapeType::Convex && s.hull) {  // the hull's triangles, in the shape frame
        const TriMesh& hull = s.hull->hull;
        std::vector<float> vertices;
        for (int i = 0; i < hull.NumVertices(); ++i)
          for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(hull.V(k, i)));
        std::vector<uint32_t> faces;
        for (int f = 0; f < hull.NumFaces(); ++f)
          for (int k = 0; k < 3; ++k) faces.push_back(static_cast<uint32_t>(hull.F(k, f)));
        shape["vertices"] = F32Array(vertices, {static_cast<size_t>(hull.NumVertices()), 3});
        shape["faces"] = U32Array(faces, {static_cast<size_t>(hull.NumFaces()), 3});
      }
      shapes.push_back(shape);
    }
    links.push_back({{"name", link.name}, {"shapes", shapes}});
  }
  return links;
}

// Every link's world pose at q, appended (links x 16) to *out.
void AppendLinkPoses(const RobotModel& model, RobotData* data, const Eigen::VectorXd& q,
                     const std::string& what, std::vector<float>* out) {
  if (q.size() != model.nq() || !q.allFinite())
    throw InputError(what + ": expected " + std::to_string(model.nq()) + " finite joint values for " +
                     model.name() + ", got " + std::to_string(q.size()));
  ForwardKinematics(model, data, q);
  for (const Isometry3& X_WL : data->X_WL) AppendPose(X_WL, out);
}

}  // namespace

ViewJson F32Array(const std::vector<float>& values, const std::vector<size_t>& shape) {
  return TypedArray("f32", values, shape);
}
ViewJson U32Array(const std::vector<uint32_t>& values, const std::vector<size_t>& shape) {
  return TypedArray("u32", values, shape);
}
ViewJson U8Array(const std::vector<uint8_t>& values, const std::vector<size_t>& shape) {
  return TypedArray("u8", values, shape);
}

ViewJson PoseNumbers(const Isometry3& X) {
  ViewJson a = ViewJson::array();
  const Eigen::Matrix4d M = X.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(Round6(M(r, c)));
  return a;
}

ViewJson ViewMeshes(const Scene& scene) {
  ViewJson meshes = ViewJson::array();
  for (const SceneObject& o : scene.objects) {
    const TriMesh& mesh = o.model.mesh;
    std::vector<float> vertices;
    vertices.reserve(3 * static_cast<size_t>(mesh.V.cols()));
    for (int i = 0; i < mesh.V.cols(); ++i) {
      const Vec3 p_W = o.X_WO * Vec3(mesh.V.col(i));
      for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(p_W[k]));
    }
    std::vector<uint32_t> faces;
    faces.reserve(3 * static_cast<size_t>(mesh.F.cols()));
    for (int f = 0; f < mesh.F.cols(); ++f)
      for (int k = 0; k < 3; ++k) faces.push_back(static_cast<uint32_t>(mesh.F(k, f)));
    meshes.push_back({{"name", o.name},
                      {"role", ToString(o.role)},
                      {"vertices", F32Array(vertices, {static_cast<size_t>(mesh.V.cols()), 3})},
                      {"faces", U32Array(faces, {static_cast<size_t>(mesh.F.cols()), 3})}});
  }
  return meshes;
}

ViewJson ViewCloud(const SegmentedCloud& cloud) {
  std::vector<float> positions;
  positions.reserve(3 * cloud.Size());
  for (const Eigen::Vector3f& p : cloud.points) positions.insert(positions.end(), {p.x(), p.y(), p.z()});
  std::vector<uint8_t> labels;
  labels.reserve(cloud.labels.size());
  for (PointLabel l : cloud.labels) labels.push_back(static_cast<uint8_t>(l));
  ViewJson json{{"positions", F32Array(positions, {cloud.Size(), 3})}};
  if (labels.size() == cloud.Size()) json["labels"] = U8Array(labels, {labels.size()});
  return json;
}

ViewJson ViewCuboids(const std::vector<Cuboid>& cuboids) {
  ViewJson out = ViewJson::array();
  for (const Cuboid& c : cuboids)
    out.push_back({{"pose", PoseNumbers(c.X_WB)},
                   {"half_extents", Vec3Numbers(c.half_extents)},
                   {"label", ToString(c.label)},
                   {"segment", c.segment},
                   {"unseen", c.segment == 0}});
  return out;
}

ViewJson ViewVoxels(const octomap::OcTree& tree) {
  const double res = tree.getResolution();
  std::vector<float> centers;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const double size = it.getSize();
    const int n = std::max(1, static_cast<int>(std::lround(size / res)));
    const octomap::point3d c = it.getCoordinate();
    const double first = -0.5 * size + 0.5 * res;  // centre of the leaf's first cube along each axis
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k)
          centers.insert(centers.end(), {static_cast<float>(c.x() + first + i * res),
                                         static_cast<float>(c.y() + first + j * res),
                                         static_cast<float>(c.z() + first + k * res)});
  }
  return ViewJson{{"size", res}, {"centers", F32Array(centers, {centers.size() / 3, 3})}};
}

ViewJson ViewRobot(const RobotModel& model, const std::vector<ViewPose>& poses,
                   const std::vector<ViewTrack>& tracks) {
  RobotData data(model);
  const size_t links = model.links().size();
  ViewJson pose_list = ViewJson::array();
  for (const ViewPose& pose : poses) {
    std::vector<float> link_poses;
    AppendLinkPoses(model, &data, pose.q, "robot pose \"" + pose.name + "\"", &link_poses);
    pose_list.push_back({{"name", pose.name},
                         {"kind", pose.kind},
                         {"p", std::isfinite(pose.p) ? ViewJson(Round6(pose.p)) : ViewJson(nullptr)},
                         {"link_poses", F32Array(link_poses, {links, 16})}});
  }
  ViewJson track_list = ViewJson::array();
  for (const ViewTrack& track : tracks) {
    std::vector<float> link_poses;
    for (size_t f = 0; f < track.frames.size(); ++f)
      AppendLinkPoses(model, &data, track.frames[f],
                      "track \"" + track.name + "\" frame " + std::to_string(f), &link_poses);
    track_list.push_back(
        {{"name", track.name}, {"link_poses", F32Array(link_poses, {track.frames.size(), links, 16})}});
  }
  return ViewJson{
      {"name", model.name()}, {"links", LinksJson(model)}, {"poses", pose_list}, {"tracks", track_list}};
}

std::vector<Eigen::VectorXd> ResamplePath(const std::vector<Eigen::VectorXd>& path, size_t frames) {
  if (path.size() < 2 || path.size() >= frames) return path;
  std::vector<double> at(path.size(), 0.0);  // joint-space length up to each waypoint
  for (size_t i = 1; i < path.size(); ++i) at[i] = at[i - 1] + (path[i] - path[i - 1]).norm();
  if (!(at.back() > 0)) return path;
  std::vector<Eigen::VectorXd> out;
  size_t seg = 1;
  for (size_t f = 0; f < frames; ++f) {
    const double s = at.back() * static_cast<double>(f) / static_cast<double>(frames - 1);
    while (seg + 1 < path.size() && at[seg] < s) ++seg;
    const double len = at[seg] - at[seg - 1];
    const double t = len > 0 ? std::clamp((s - at[seg - 1]) / len, 0.0, 1.0) : 1.0;
    out.push_back(path[seg - 1] + t * (path[seg] - path[seg - 1]));
  }
  return out;
}

ViewJson ViewCamera(const std::string& name, const Isometry3& X_WC, const CameraIntrinsics& K,
                    const std::vector<ViewImage>& images) {
  ViewJson list = ViewJson::array();
  for (const ViewImage& image : images)
    list.push_back({{"name", image.name}, {"png_b64", Base64(image.png.data(), image.png.size())}});
  return ViewJson{
      {"name", name}, {"pose", PoseNumbers(X_WC)}, {"fx", K.fx},         {"fy", K.fy},    {"cx", K.cx},
      {"cy", K.cy},   {"width", K.width},          {"height", K.height}, {"images", list}};
}

ViewJson ViewContact(const Contact& contact) {
  if (contact.link.empty()) return ViewJson(nullptr);
  return ViewJson{{"link", contact.link}, {"object", contact.object}, {"self", contact.self}};
}

Contact ContactOfReason(const std::string& reason) {
  for (const char* stage : {"path_collision:", "skill_collision:", "self_collision:"}) {
    const std::string prefix = stage;
    if (reason.rfind(prefix, 0) != 0) continue;
    const std::string rest = reason.substr(prefix.size());
    const size_t colon = rest.find(':');
    if (colon == std::string::npos || colon == 0) return {};
    return Contact{rest.substr(0, colon), rest.substr(colon + 1), prefix == "self_collision:"};
  }
  return {};
}

}  // namespace wts::cli
