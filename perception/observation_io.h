#pragma once
// Files of an observation, as `wts scene` (and `wts demo`) write them: the head camera's images, cuboids.json
// (the known obstacles) and occupancy.bt (OctoMap binary). Readers validate and name the file and field of
// anything wrong.
#include <filesystem>
#include <memory>
#include <vector>

#include <octomap/OcTree.h>

#include "perception/cuboid.h"
#include "perception/depth_image.h"
#include "perception/raycaster.h"

namespace wts {

// {"frame": "world", "cuboids": [{"label", "segment", "pose": {"xyz", "rotation"}, "half_extents"}]}
std::string CuboidsJson(const std::vector<Cuboid>& cuboids);
std::vector<Cuboid> ReadCuboids(const std::filesystem::path& file);
std::unique_ptr<octomap::OcTree> ReadOccupancy(const std::filesystem::path& file);

// Colours by role for people: table grey, target green, structure brown (by board), obstacles in varying
// blues; (H * W * 3) RGB.
std::vector<uint8_t> ColourSegments(const DepthImage& image, const std::vector<SegmentInfo>& segments);
// The depth in millimetres as head_depth.png stores it: (H * W), rounded, clamped to 0..65535, 0 = no return.
std::vector<uint16_t> DepthMillimetres(const DepthImage& image);
// dir/head_depth.png (16-bit millimetres, 0 = no return), dir/head_segments.png (16-bit segment ids) and
// dir/head_segments_color.png (ColourSegments), each written atomically.
void WriteHeadImages(const std::filesystem::path& dir, const DepthImage& image,
                     const std::vector<SegmentInfo>& segments);

}  // namespace wts
