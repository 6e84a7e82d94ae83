#pragma once
// OctoMap occupancy from segmented clouds with their sensor origins (free space carved along the rays),
// for the motion planner. Insert down-sampled clouds: a full 640x480 head cloud at 1 cm costs 0.26-0.66 s
// on this machine.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <octomap/OcTree.h>

#include "perception/point_cloud.h"

namespace wts {

struct OccupancyOptions {
  double resolution = 0.01;    // m
  double max_range = 3.0;      // m from the sensor; longer rays are clipped (free space only)
  double downsample = 0.01;    // voxel size applied to each view before insertion (0 = none)
  bool include_target = true;  // the target is an obstacle for transit; the skill handles the approach
  bool include_table = false;  // the table is a known cuboid; its ~10^4 surface voxels would only slow FCL
                               // and its rays dominate the insertion time (free space carving)
};

struct SensorView {
  SegmentedCloud cloud;
  Vec3 origin_W = Vec3::Zero();  // camera centre in the world frame
};

std::unique_ptr<octomap::OcTree> BuildOccupancy(const std::vector<SensorView>& views,
                                                const OccupancyOptions& options = {});

// Writes the tree in OctoMap's binary format (.bt) atomically. Throws IoError naming the file.
void WriteOccupancy(const octomap::OcTree& tree, const std::string& file);

// Reads a .bt file, checked whole before OctoMap parses it: the header (id OcTree, res in [1e-4, 10] m, a
// size), node data of exactly `size` nodes within the octree's 16 levels, nothing after it. Throws InputError
// naming the file and what is wrong.
std::unique_ptr<octomap::OcTree> ReadOccupancyBt(const std::filesystem::path& file);

}  // namespace wts
