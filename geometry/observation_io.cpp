#include "geometry/observation_io.h"

#include <cmath>
#include <fstream>
#include <iostream>

#include "geometry/error.h"
#include "geometry/file_io.h"
#include "geometry/json_io.h"

namespace wts {

std::string CuboidsJson(const std::vector<Cuboid>& cuboids) {
  Json list = Json::array();
  for (const Cuboid& c : cuboids)
    list.push_back({{"label", ToString(c.label)},
                    {"segment", c.segment},
                    {"pose", PoseJson(c.X_WB)},
                    {"half_extents", {c.half_extents.x(), c.half_extents.y(), c.half_extents.z()}}});
  return Json{{"frame", "world"}, {"cuboids", list}}.dump(1) + "\n";
}

std::vector<Cuboid> ReadCuboids(const std::filesystem::path& path) {
  const JsonReader r{path.string()};
  Json doc;
  try {
    doc = Json::parse(ReadFile(path));
  } catch (const Json::exception& e) {
    throw InputError(r.file + ": not valid JSON: " + e.what());
  }
  const Json& list = r.At(doc, "cuboids", "");
  if (!list.is_array()) r.Fail("cuboids", "expected an array");
  std::vector<Cuboid> out;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = "cuboids[" + std::to_string(i) + "]";
    const Json& c = list[i];
    Cuboid cub;
    cub.label = r.RoleAt(r.At(c, "label", p), p + ".label");
    cub.segment = c.contains("segment") ? r.Int(c["segment"], p + ".segment") : 0;
    cub.X_WB = r.Pose(r.At(c, "pose", p), p + ".pose");
    cub.half_extents = r.Numbers(r.At(c, "half_extents", p), 3, p + ".half_extents");
    if ((cub.half_extents.array() < 0).any()) r.Fail(p + ".half_extents", "negative");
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
