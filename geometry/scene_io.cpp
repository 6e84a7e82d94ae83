// scene.json + meshes/: a scene is saved as one JSON document (poses, roles, supports, convex parts inline)
// plus one mesh file per object (OFF, through CGAL's IO). Loading validates every field and names the file
// and the JSON path of anything wrong.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>

#include "core/bounds.h"
#include "core/error.h"
#include "core/file_io.h"
#include "geometry/json_io.h"
#include "geometry/mesh_io.h"
#include "geometry/scene.h"

namespace wts {
namespace fs = std::filesystem;

namespace {

constexpr const char* kFormat = "wts-scene-1";

Json MeshJson(const TriMesh& m) {
  Json v = Json::array(), f = Json::array();
  for (int i = 0; i < m.NumVertices(); ++i) v.push_back({m.V(0, i), m.V(1, i), m.V(2, i)});
  for (int i = 0; i < m.NumFaces(); ++i) f.push_back({m.F(0, i), m.F(1, i), m.F(2, i)});
  return Json{{"vertices", v}, {"faces", f}};
}

Json SupportJson(const Support& s) {
  return Json{{"pose", PoseJson(s.X_WS)},
              {"half_extents", {s.half_extents.x(), s.half_extents.y()}},
              {"clear_height", s.clear_height},
              {"object", s.object},
              {"part", s.part}};
}

std::string MeshFileName(const SceneObject& o) {
  return "meshes/" + o.name + ".off";
}

// ---- validated reading (geometry/json_io.h) plus the scene's own structures ----------------------
struct Reader : JsonReader {
  TriMesh Mesh(const Json& j, const std::string& path) const {
    const Json& v = At(j, "vertices", path);
    const Json& f = At(j, "faces", path);
    if (!v.is_array() || !f.is_array()) Fail(path, "expected vertex and face arrays");
    TriMesh m;
    m.V.resize(3, static_cast<Eigen::Index>(v.size()));
    m.F.resize(3, static_cast<Eigen::Index>(f.size()));
    for (size_t i = 0; i < v.size(); ++i)
      m.V.col(static_cast<Eigen::Index>(i)) =
          Coordinates(v[i], 3, path + ".vertices[" + std::to_string(i) + "]");
    for (size_t i = 0; i < f.size(); ++i) {
      const std::string p = path + ".faces[" + std::to_string(i) + "]";
      if (!f[i].is_array() || f[i].size() != 3) Fail(p, "expected 3 vertex indices");
      for (int k = 0; k < 3; ++k) {
        const int idx = Int(f[i][k], p);
        if (idx < 0 || idx >= m.NumVertices())
          Fail(p, "vertex index " + std::to_string(idx) + " out of range");
        m.F(k, static_cast<Eigen::Index>(i)) = idx;
      }
    }
    return m;
  }
  Support SupportAt(const Json& j, const std::string& path, int num_objects) const {
    Support s;
    s.X_WS = Pose(At(j, "pose", path), path + ".pose");
    s.half_extents = Sizes(At(j, "half_extents", path), 2, path + ".half_extents");
    s.clear_height = Size(At(j, "clear_height", path), path + ".clear_height");
    s.object = Int(At(j, "object", path), path + ".object", 0, num_objects - 1);
    s.part = Int(At(j, "part", path), path + ".part", -1);  // -1: the whole object
    return s;
  }
};

}  // namespace

std::string SceneJson(const Scene& scene) {
  Json objects = Json::array();
  for (const SceneObject& o : scene.objects) {
    Json parts = Json::array();
    for (const ConvexPart& p : o.model.parts) parts.push_back(MeshJson(p.hull));
    Json jo{{"name", o.name},
            {"role", ToString(o.role)},
            {"kind", o.kind},
            {"pose", PoseJson(o.X_WO)},
            {"mass", o.model.mass},
            {"mesh", MeshFileName(o)},
            {"object_kind", ToString(o.model.kind)},
            {"parts", parts}};
    if (o.model.opening) {
      const ContainerOpening& op = *o.model.opening;
      jo["opening"] = Json{{"rim_height", op.rim_height},
                           {"floor_height", op.floor_height},
                           {"half_extents", {op.half_extents.x(), op.half_extents.y()}},
                           {"round", op.round}};
    }
    objects.push_back(std::move(jo));
  }
  Json supports = Json::array();
  for (const Support& s : scene.supports) supports.push_back(SupportJson(s));
  Json doc{{"format", kFormat},
           {"env", scene.spec.type},
           {"task", ToString(scene.spec.task)},
           {"seed", scene.seed},
           {"spec",
            {{"min_obstacles", scene.spec.min_obstacles},
             {"max_obstacles", scene.spec.max_obstacles},
             {"near_radius", scene.spec.near_radius}}},
           {"robot_base", PoseJson(RobotBasePose())},
           {"target", scene.target},
           {"target_support", SupportJson(scene.target_support)},
           {"supports", supports},
           {"objects", objects}};
  return doc.dump() + "\n";  // compact: convex parts are long; `jq . scene.json` pretty-prints
}

void SaveScene(const Scene& scene, const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir / "meshes", ec);
  if (ec) throw IoError(dir.string() + ": cannot create folder: " + ec.message());
  for (const SceneObject& o : scene.objects) WriteMesh(o.model.mesh, dir / MeshFileName(o));
  WriteFileAtomic(dir / "scene.json", SceneJson(scene));  // last: its presence means the scene is complete
}

Scene LoadScene(const fs::path& dir) {
  const fs::path file = dir / "scene.json";
  Reader r{{file.string()}};
  Json doc;
  try {
    doc = Json::parse(ReadFile(file));
  } catch (const Json::exception& e) {
    throw InputError(file.string() + ": not valid JSON: " + e.what());
  }
  if (!doc.is_object() || doc.value("format", "") != kFormat)
    r.Fail("format", std::string("expected \"") + kFormat + "\"");
  Scene scene;
  scene.spec.type = r.Int(r.At(doc, "env", ""), "env");
  scene.spec.task = ParseTask(r.String(r.At(doc, "task", ""), "task"));
  const Json& seed = r.At(doc, "seed", "");
  scene.seed = CheckedInteger<uint64_t>(seed, 0, std::numeric_limits<uint64_t>::max(), r.file + ": seed");
  const Json& spec = r.At(doc, "spec", "");
  scene.spec.min_obstacles = r.Int(r.At(spec, "min_obstacles", "spec"), "spec.min_obstacles");
  scene.spec.max_obstacles = r.Int(r.At(spec, "max_obstacles", "spec"), "spec.max_obstacles");
  scene.spec.near_radius = r.Number(r.At(spec, "near_radius", "spec"), "spec.near_radius");
  std::string why;
  if (!scene.spec.IsValid(&why)) r.Fail("env", why);

  const Json& objects = r.At(doc, "objects", "");
  if (!objects.is_array() || objects.size() < 2) r.Fail("objects", "expected at least a table and a target");
  for (size_t i = 0; i < objects.size(); ++i) {
    const std::string path = "objects[" + std::to_string(i) + "]";
    const Json& jo = objects[i];
    SceneObject o;
    o.name = r.String(r.At(jo, "name", path), path + ".name");
    o.role = r.RoleAt(r.At(jo, "role", path), path + ".role");
    o.kind = r.String(r.At(jo, "kind", path), path + ".kind");
    o.X_WO = r.Pose(r.At(jo, "pose", path), path + ".pose");
    o.model.mass = r.Number(r.At(jo, "mass", path), path + ".mass");
    try {
      o.model.kind = ParseObjectKind(r.String(r.At(jo, "object_kind", path), path + ".object_kind"));
    } catch (const InputError& e) {
      r.Fail(path + ".object_kind", e.what());
    }
    const std::string mesh = r.String(r.At(jo, "mesh", path), path + ".mesh");
    if (fs::path(mesh).is_absolute() || mesh.find("..") != std::string::npos)
      r.Fail(path + ".mesh", "must be a relative path inside the scene folder");
    o.model.mesh = ReadMesh(dir / mesh);  // throws naming the mesh file
    const Json& parts = r.At(jo, "parts", path);
    if (!parts.is_array() || parts.empty())
      r.Fail(path + ".parts", "expected a non-empty array of convex parts");
    for (size_t k = 0; k < parts.size(); ++k) {
      const std::string pp = path + ".parts[" + std::to_string(k) + "]";
      TriMesh hull = r.Mesh(parts[k], pp);
      if (hull.NumFaces() < 4) r.Fail(pp, "a convex part needs at least 4 faces");
      o.model.parts.push_back(ConvexPart::FromHull(std::move(hull)));
    }
    if (jo.contains("opening")) {
      const Json& op = jo["opening"];
      ContainerOpening c;
      c.rim_height = r.Coordinate(r.At(op, "rim_height", path + ".opening"), path + ".opening.rim_height");
      c.floor_height =
          r.Coordinate(r.At(op, "floor_height", path + ".opening"), path + ".opening.floor_height");
      c.half_extents =
          r.Sizes(r.At(op, "half_extents", path + ".opening"), 2, path + ".opening.half_extents");
      const Json& round = r.At(op, "round", path + ".opening");
      if (!round.is_boolean()) r.Fail(path + ".opening.round", "expected true or false");
      c.round = round.get<bool>();
      o.model.opening = c;
    }
    scene.objects.push_back(std::move(o));
  }
  const int n = static_cast<int>(scene.objects.size());
  scene.target = r.Int(r.At(doc, "target", ""), "target", 0, n - 1);
  if (scene.objects[scene.target].role != Role::Target)
    r.Fail("target", "must index an object whose role is target");
  scene.target_support = r.SupportAt(r.At(doc, "target_support", ""), "target_support", n);
  const Json& supports = r.At(doc, "supports", "");
  if (!supports.is_array()) r.Fail("supports", "expected an array");
  for (size_t i = 0; i < supports.size(); ++i)
    scene.supports.push_back(r.SupportAt(supports[i], "supports[" + std::to_string(i) + "]", n));
  return scene;
}

}  // namespace wts
