// Hostile observation files: cuboids.json with huge or out-of-range fields and cloud.ply with non-finite or
// far points are refused with one InputError line naming the file and the field (core/bounds.h).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"
#include "perception/cloud_io.h"
#include "perception/observation_io.h"
#include "tests/expect_input_error.h"
#include "tests/test_folder.h"

namespace wts {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class HostileObservation : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = wts_test::FreshTestFolder("wts_hostile_observation"); }
  void TearDown() override { fs::remove_all(dir_); }

  static std::vector<Cuboid> Valid() {
    Cuboid box;
    box.X_WB = MakePose(Vec3(0.1, -0.2, 0.05));
    box.half_extents = Vec3(0.05, 0.04, 0.05);
    box.segment = 3;
    return {box};
  }
  template <class Read>
  static void ExpectRefused(Read read, const std::string& file, const std::string& field) {
    wts_test::ExpectInputErrorNaming(read, file, field);
  }
  void ExpectCuboidsRefused(const std::function<void(json&)>& edit, const std::string& field) {
    json doc = json::parse(CuboidsJson(Valid()));
    edit(doc);
    const fs::path file = dir_ / "cuboids.json";
    WriteFileAtomic(file, doc.dump());
    ExpectRefused([&] { ReadCuboids(file); }, "cuboids.json", field);
  }

  fs::path dir_;
};

TEST_F(HostileObservation, ValidCuboidsRoundTrip) {
  WriteFileAtomic(dir_ / "cuboids.json", CuboidsJson(Valid()));
  const std::vector<Cuboid> back = ReadCuboids(dir_ / "cuboids.json");
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].segment, 3);
  EXPECT_EQ(back[0].half_extents, Valid()[0].half_extents);
}

TEST_F(HostileObservation, HugeCuboidFieldsAreRefused) {
  ExpectCuboidsRefused([](json& d) { d["cuboids"][0]["half_extents"][1] = 1e200; },
                       "cuboids[0].half_extents[1]");
  ExpectCuboidsRefused([](json& d) { d["cuboids"][0]["half_extents"][0] = -0.01; },
                       "cuboids[0].half_extents[0]");
  ExpectCuboidsRefused([](json& d) { d["cuboids"][0]["pose"]["xyz"][0] = 1e200; }, "cuboids[0].pose.xyz[0]");
  ExpectCuboidsRefused([](json& d) { d["cuboids"][0]["pose"]["rotation"][1][1] = 1e300; },
                       "cuboids[0].pose.rotation");
}

TEST_F(HostileObservation, CuboidSegmentIsRangeCheckedBeforeNarrowing) {
  ExpectCuboidsRefused([](json& d) { d["cuboids"][0]["segment"] = 4294967299ull; }, "cuboids[0].segment");
  ExpectCuboidsRefused([](json& d) { d["cuboids"][0]["segment"] = 65536; }, "cuboids[0].segment");
  ExpectCuboidsRefused([](json& d) { d["cuboids"][0]["segment"] = -1; }, "cuboids[0].segment");
}

SegmentedCloud TwoPoints(const Eigen::Vector3f& second) {
  SegmentedCloud cloud;
  cloud.points = {Eigen::Vector3f(0.1f, 0.2f, 0.3f), second};
  cloud.labels = {Role::Target, Role::Table};
  cloud.segments = {1, 2};
  return cloud;
}

TEST_F(HostileObservation, CloudWithNonFiniteOrFarPointIsRefused) {
  const fs::path file = dir_ / "cloud.ply";
  WriteCloudPly(TwoPoints(Eigen::Vector3f(0.0f, -1.0f, 2.0f)), file);
  EXPECT_EQ(ReadCloudPly(file).Size(), 2u);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  WriteCloudPly(TwoPoints(Eigen::Vector3f(0.0f, nan, 0.0f)), file);
  ExpectRefused([&] { ReadCloudPly(file); }, "cloud.ply", "vertex 1 y");
  WriteCloudPly(TwoPoints(Eigen::Vector3f(0.0f, 0.0f, inf)), file);  // 1e300 written as a float
  ExpectRefused([&] { ReadCloudPly(file); }, "cloud.ply", "vertex 1 z");
  WriteCloudPly(TwoPoints(Eigen::Vector3f(-1e30f, 0.0f, 0.0f)), file);
  ExpectRefused([&] { ReadCloudPly(file); }, "cloud.ply", "vertex 1 x");
}

TEST_F(HostileObservation, CloudWithAHugeVertexCountIsRefused) {
  const fs::path file = dir_ / "cloud.ply";
  WriteCloudPly(TwoPoints(Eigen::Vector3f(0.0f, 0.0f, 0.0f)), file);
  std::string bytes = ReadFile(file);
  const std::string line = "element vertex 2\n";
  for (const std::string count : {"1229782938247303442", "abc", "-1"}) {
    std::string edited = bytes;
    edited.replace(edited.find(line), line.size(), "element vertex " + count + "\n");
    WriteFileAtomic(file, edited);
    ExpectRefused([&] { ReadCloudPly(file); }, "cloud.ply", "vertex");
  }
}

}  // namespace
}  // namespace wts
