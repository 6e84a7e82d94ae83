#include "perception/observation_io.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>

#include "core/error.h"
#include "core/file_io.h"
#include "core/rng.h"
#include "geometry/json_io.h"
#include "perception/image_io.h"
#include "perception/occupancy.h"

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
    // Segment ids are the 16-bit ids of the segmentation image (0: none).
    cub.segment = c.contains("segment") ? r.Int(c["segment"], p + ".segment", 0, 65535) : 0;
    cub.X_WB = r.Pose(r.At(c, "pose", p), p + ".pose");
    cub.half_extents = r.Sizes(r.At(c, "half_extents", p), 3, p + ".half_extents");
    out.push_back(cub);
  }
  return out;
}

std::unique_ptr<octomap::OcTree> ReadOccupancy(const std::filesystem::path& path) {
  return ReadOccupancyBt(path);  // the header, the node data and the file's length checked (occupancy.h)
}

std::vector<uint8_t> ColourSegments(const DepthImage& image, const std::vector<SegmentInfo>& segments) {
  std::vector<uint8_t> rgb(image.segment.size() * 3, 0);  // (H * W * 3)
  for (size_t i = 0; i < image.segment.size(); ++i) {
    const uint16_t s = image.segment[i];
    if (s == 0 || s > segments.size()) continue;
    uint8_t c[3] = {0, 0, 0};
    switch (segments[s - 1].role) {
      case Role::Table:
        c[0] = c[1] = c[2] = 150;
        break;
      case Role::Target:
        c[0] = 40;
        c[1] = 200;
        c[2] = 60;
        break;
      case Role::Structure:
        c[0] = 150;
        c[1] = 100;
        c[2] = 50 + 20 * (segments[s - 1].part % 5);
        break;
      case Role::Obstacle: {
        const uint64_t h = Mix64(static_cast<uint64_t>(s));
        c[0] = 30 + h % 60;
        c[1] = 60 + (h >> 8) % 100;
        c[2] = 160 + (h >> 16) % 90;
        break;
      }
    }
    for (int k = 0; k < 3; ++k) rgb[3 * i + k] = c[k];
  }
  return rgb;
}

std::vector<uint16_t> DepthMillimetres(const DepthImage& image) {
  std::vector<uint16_t> depth_mm(image.depth.size());  // (H * W) millimetres, 0 = no return
  for (size_t i = 0; i < depth_mm.size(); ++i)
    depth_mm[i] =
        static_cast<uint16_t>(std::lround(std::min(65.535f, std::max(0.0f, image.depth[i])) * 1000.0f));
  return depth_mm;
}

void WriteHeadImages(const std::filesystem::path& dir, const DepthImage& image,
                     const std::vector<SegmentInfo>& segments) {
  WritePng16(dir / "head_depth.png", image.width, image.height, DepthMillimetres(image));
  WritePng16(dir / "head_segments.png", image.width, image.height, image.segment);
  WritePngRgb(dir / "head_segments_color.png", image.width, image.height, ColourSegments(image, segments));
}

}  // namespace wts
