#include "perception/occupancy.h"

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"

namespace wts {
namespace {

// A 0.6 m x 0.6 m wall at x = 1 m, 5 mm spacing, seen from the origin; points with y < 0 get `left`.
SensorView WallView(Role left) {
  SensorView view;
  for (int i = 0; i <= 120; ++i) {
    for (int j = 0; j <= 120; ++j) {
      const float y = -0.3f + 0.005f * i;
      view.cloud.points.emplace_back(1.0f, y, -0.3f + 0.005f * j);
      view.cloud.labels.push_back(y < 0 ? left : Role::Obstacle);
      view.cloud.segments.push_back(y < 0 ? 1 : 2);
    }
  }
  return view;
}

enum class Cell { Unknown, Free, Occupied };

Cell At(const octomap::OcTree& tree, double x, double y, double z) {
  const octomap::OcTreeNode* node = tree.search(x, y, z);
  if (node == nullptr) return Cell::Unknown;
  return tree.isNodeOccupied(node) ? Cell::Occupied : Cell::Free;
}

TEST(Occupancy, WallIsOccupiedFreeInFrontUnknownBehind) {
  const auto tree = BuildOccupancy({WallView(Role::Obstacle)});
  EXPECT_DOUBLE_EQ(tree->getResolution(), 0.01);
  EXPECT_EQ(At(*tree, 1.0, 0.0, 0.0), Cell::Occupied);
  EXPECT_EQ(At(*tree, 1.0, 0.2, -0.2), Cell::Occupied);
  EXPECT_EQ(At(*tree, 0.5, 0.0, 0.0), Cell::Free);
  EXPECT_EQ(At(*tree, 0.8, 0.1, 0.1), Cell::Free);
  EXPECT_EQ(At(*tree, 1.5, 0.0, 0.0), Cell::Unknown);  // behind the wall
  EXPECT_EQ(At(*tree, 0.5, 0.5, 0.0), Cell::Unknown);  // outside the viewing cone
}

TEST(Occupancy, ExcludedTargetPointsAreNotInserted) {
  OccupancyOptions options;
  options.include_target = false;
  const auto without = BuildOccupancy({WallView(Role::Target)}, options);
  EXPECT_NE(At(*without, 1.0, -0.2, 0.0), Cell::Occupied);
  EXPECT_EQ(At(*without, 1.0, 0.2, 0.0), Cell::Occupied);
  options.include_target = true;
  const auto with = BuildOccupancy({WallView(Role::Target)}, options);
  EXPECT_EQ(At(*with, 1.0, -0.2, 0.0), Cell::Occupied);
}

TEST(Occupancy, MaxRangeClipsToFreeSpace) {
  OccupancyOptions options;
  options.max_range = 0.5;
  options.downsample = 0.0;  // the raw points
  const auto tree = BuildOccupancy({WallView(Role::Obstacle)}, options);
  EXPECT_EQ(At(*tree, 1.0, 0.0, 0.0), Cell::Unknown);
  EXPECT_EQ(At(*tree, 0.3, 0.0, 0.0), Cell::Free);
}

TEST(Occupancy, EmptyInputAndBadOptions) {
  const auto empty = BuildOccupancy({});
  EXPECT_EQ(empty->getNumLeafNodes(), 0u);
  EXPECT_EQ(BuildOccupancy({SensorView{}})->getNumLeafNodes(), 0u);
  OccupancyOptions options;
  options.resolution = 0.0;
  EXPECT_THROW(BuildOccupancy({}, options), InputError);
  options.resolution = -0.01;
  EXPECT_THROW(BuildOccupancy({}, options), InputError);
}

TEST(Occupancy, WriteRoundTripAndIoError) {
  const auto tree = BuildOccupancy({WallView(Role::Obstacle)});
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("wts_occupancy_test_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "map.bt";
  WriteOccupancy(*tree, file.string());
  octomap::OcTree read(0.1);
  ASSERT_TRUE(read.readBinary(file.string()));
  EXPECT_DOUBLE_EQ(read.getResolution(), tree->getResolution());
  EXPECT_EQ(read.getNumLeafNodes(), tree->getNumLeafNodes());
  EXPECT_GT(read.getNumLeafNodes(), 100u);
  EXPECT_EQ(At(read, 1.0, 0.0, 0.0), Cell::Occupied);
  EXPECT_EQ(At(read, 0.5, 0.0, 0.0), Cell::Free);
  EXPECT_EQ(At(read, 1.5, 0.0, 0.0), Cell::Unknown);
  size_t files = 0;  // no temporary left behind
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1u);
  const std::string bad = (dir / "missing_folder" / "map.bt").string();
  try {
    WriteOccupancy(*tree, bad);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("map.bt"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

std::string SlurpBytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// ReadOccupancyBt: the file WriteOccupancy wrote reads back; corrupted copies of it (cut short, another id,
// size 0 or another size, an absurd resolution, bytes after the data) are one InputError naming the file.
TEST(Occupancy, ReadRefusesCorruptedFiles) {
  const auto tree = BuildOccupancy({WallView(Role::Obstacle)});
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("wts_occupancy_read_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path good = dir / "occupancy.bt", bad = dir / "bad.bt";
  WriteOccupancy(*tree, good.string());
  const auto read = ReadOccupancyBt(good);
  EXPECT_EQ(read->size(), tree->size());
  EXPECT_EQ(At(*read, 1.0, 0.0, 0.0), Cell::Occupied);
  const auto empty = BuildOccupancy({});
  WriteOccupancy(*empty, bad.string());
  EXPECT_EQ(ReadOccupancyBt(bad)->size(), 0u) << "an empty map is a valid file";

  const std::string bytes = SlurpBytes(good);
  const std::string size_line = "size " + std::to_string(tree->size()) + "\n";
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string b = bytes;
    const size_t at = b.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return at == std::string::npos ? b : b.replace(at, from.size(), to);
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {bytes.substr(0, bytes.size() / 2), "cut short"},
      {bytes.substr(0, 40), "without its data line"},
      {replaced("id OcTree\n", "id ColorOcTree\n"), "id ColorOcTree"},
      {replaced("# Octomap", "# Something"), "first line"},
      {replaced(size_line, "size 0\n"), "trailing bytes"},
      {replaced(size_line, "size 7\n"), "size 7"},
      {replaced(size_line, "size -3\n"), "size -3"},
      {replaced("res 0.01\n", "res 1e9\n"), "res 1e9"},
      {replaced("res 0.01\n", "res nan\n"), "res nan"},
      {replaced("res 0.01\n", ""), "without res"},
      {bytes + "x", "1 trailing bytes"},
      {bytes.substr(0, bytes.find("data\n") + 4),
       "data line without its newline"},  // found by fuzz_occupancy
  };
  for (const auto& [content, needle] : cases) {
    std::ofstream(bad, std::ios::binary | std::ios::trunc) << content;
    try {
      ReadOccupancyBt(bad);
      ADD_FAILURE() << "expected InputError: " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(ReadOccupancyBt(dir / "missing.bt"), InputError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace wts
