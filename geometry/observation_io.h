#pragma once
// Files of an observation, as `wts scene` writes them: cuboids.json (the known obstacles) and occupancy.bt
// (OctoMap binary). Readers validate and name the file and field of anything wrong.
#include <filesystem>
#include <memory>
#include <vector>

#include <octomap/OcTree.h>

#include "geometry/point_cloud.h"

namespace wts {

// {"frame": "world", "cuboids": [{"label", "segment", "pose": {"xyz", "rotation"}, "half_extents"}]}
std::string CuboidsJson(const std::vector<Cuboid>& cuboids);
std::vector<Cuboid> ReadCuboids(const std::filesystem::path& file);
std::unique_ptr<octomap::OcTree> ReadOccupancy(const std::filesystem::path& file);

}  // namespace wts
