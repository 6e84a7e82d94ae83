#pragma once
// Segmented clouds as PLY files: binary little-endian, per vertex float x y z (world frame, m),
// uchar label (0 table, 1 target, 2 obstacle, 3 structure: the Role codes) and ushort segment id.
#include <filesystem>

#include "perception/point_cloud.h"

namespace wts {

void WriteCloudPly(const SegmentedCloud& cloud, const std::filesystem::path& file);  // atomic; IoError
SegmentedCloud ReadCloudPly(const std::filesystem::path& file);  // InputError naming the file

}  // namespace wts
