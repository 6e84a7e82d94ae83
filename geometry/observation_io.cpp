#include "geometry/observation_io.h"

#include <cmath>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "geometry/error.h"
#include "geometry/file_io.h"

namespace wts {
using Json = nlohmann::ordered_json;

std::string CuboidsJson(const std::vector<Cuboid>& cuboids) {
  Json list = Json::array();
  for (const Cuboid& c : cuboids) {
    const Mat3& R = c.X_WB.linear();
    const Vec3& t = c.X_WB.translation();
    Json rows = Json::array();
    for (int i = 0; i < 3; ++i) rows.push_back({R(i, 0), R(i, 1), R(i, 2)});
    list.push_back({{"label", ToString(c.label)},
                    {"segment", c.segment},
                    {"pose", {{"xyz", {t.x(), t.y(), t.z()}}, {"rotation", rows}}},
                    {"half_extents", {c.half_extents.x(), c.half_extents.y(), c.half_extents.z()}}});
  }
  return Json{{"frame", "world"}, {"cuboids", list}}.dump(1) + "\n";
}

namespace {

Eigen::VectorXd Numbers(const std::string& file, const Json& j, int n, const std::string& path) {
  if (!j.is_array() || static_cast<int>(j.size()) != n)
    throw InputError(file + ": " + path + ": expected " + std::to_string(n) + " numbers");
  Eigen::VectorXd out(n);
  for (int i = 0; i < n; ++i) {
    if (!j[i].is_number() || !std::isfinite(j[i].get<double>()))
      throw InputError(file + ": " + path + "[" + std::to_string(i) + "]: expected a finite number");
    out[i] = j[i].get<double>();
  }
  return out;
}

}  // namespace

std::vector<Cuboid> ReadCuboids(const std::filesystem::path& path) {
  const std::string file = path.string();
  Json doc;
  try {
    doc = Json::parse(ReadFile(path));
  } catch (const Json::exception& e) {
    throw InputError(file + ": not valid JSON: " + e.what());
  }
  if (!doc.is_object() || !doc.contains("cuboids") || !doc["cuboids"].is_array())
    throw InputError(file + ": cuboids: expected an array");
  std::vector<Cuboid> out;
  for (size_t i = 0; i < doc["cuboids"].size(); ++i) {
    const std::string p = "cuboids[" + std::to_string(i) + "]";
    const Json& c = doc["cuboids"][i];
    if (!c.is_object() || !c.contains("pose") || !c.contains("half_extents") || !c.contains("label"))
      throw InputError(file + ": " + p + ": expected label, pose and half_extents");
    Cuboid cub;
    const std::string label = c["label"].is_string() ? c["label"].get<std::string>() : "";
    bool known = false;
    for (Role r : {Role::Table, Role::Target, Role::Obstacle, Role::Structure})
      if (label == ToString(r)) cub.label = r, known = true;
    if (!known) throw InputError(file + ": " + p + ".label: unknown label '" + label + "'");
    cub.segment = c.value("segment", 0);
    const Json& pose = c["pose"];
    if (!pose.is_object() || !pose.contains("xyz") || !pose.contains("rotation") || !pose["rotation"].is_array() ||
        pose["rotation"].size() != 3)
      throw InputError(file + ": " + p + ".pose: expected xyz and 3 rotation rows");
    Mat3 R;
    for (int r = 0; r < 3; ++r) R.row(r) = Numbers(file, pose["rotation"][r], 3, p + ".pose.rotation").transpose();
    if ((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-6)
      throw InputError(file + ": " + p + ".pose.rotation: not a rotation matrix");
    cub.X_WB = MakePose(Numbers(file, pose["xyz"], 3, p + ".pose.xyz"), R);
    cub.half_extents = Numbers(file, c["half_extents"], 3, p + ".half_extents");
    if ((cub.half_extents.array() < 0).any()) throw InputError(file + ": " + p + ".half_extents: negative");
    out.push_back(cub);
  }
  return out;
}

std::unique_ptr<octomap::OcTree> ReadOccupancy(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot read");
  auto tree = std::make_unique<octomap::OcTree>(0.01);
  // OctoMap's readBinary reports progress on std::cerr ("Reading binary octree type OcTree"); our commands
  // keep stderr for errors only, so mute it for the call.
  std::streambuf* saved = std::cerr.rdbuf(nullptr);
  const bool ok = tree->readBinary(in);
  std::cerr.rdbuf(saved);
  if (!ok) throw InputError(path.string() + ": not an OctoMap binary (.bt) file");
  return tree;
}

}  // namespace wts
