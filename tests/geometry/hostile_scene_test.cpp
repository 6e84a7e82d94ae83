// Hostile scene files: finite but huge coordinates, integers beyond int, meshes with far vertices are refused
// at load with one InputError line naming the file and the field (core/bounds.h).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "core/bounds.h"
#include "core/error.h"
#include "core/file_io.h"
#include "geometry/mesh_io.h"
#include "geometry/scene.h"
#include "tests/expect_input_error.h"
#include "tests/test_folder.h"

namespace wts {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class HostileScene : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = wts_test::FreshTestFolder("wts_hostile_scene");
    SaveScene(GenerateScene(EnvSpec{.type = 1}, 1), dir_);
    good_ = ReadFile(dir_ / "scene.json");
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Writes scene.json edited by `edit`, then expects LoadScene to throw one line naming file and field.
  void ExpectRefused(const std::function<void(json&)>& edit, const std::string& field) {
    json doc = json::parse(good_);
    edit(doc);
    WriteFileAtomic(dir_ / "scene.json", doc.dump());
    ExpectLoadError("scene.json", field);
  }
  void ExpectLoadError(const std::string& file, const std::string& field) {
    wts_test::ExpectInputErrorNaming([&] { LoadScene(dir_); }, file, field);
  }

  fs::path dir_;
  std::string good_;
};

TEST_F(HostileScene, TheUneditedSceneLoads) {
  EXPECT_EQ(SceneJson(LoadScene(dir_)), good_);
}

TEST_F(HostileScene, HugePoseTranslationIsRefused) {
  ExpectRefused([](json& d) { d["objects"][0]["pose"]["xyz"][0] = 1e300; }, "objects[0].pose.xyz[0]");
  ExpectRefused([](json& d) { d["objects"][1]["pose"]["xyz"][2] = -1e155; }, "objects[1].pose.xyz[2]");
  ExpectRefused([](json& d) { d["target_support"]["pose"]["xyz"][1] = 101.0; }, "target_support.pose.xyz[1]");
}

TEST_F(HostileScene, HugeRotationEntriesAreRefused) {
  ExpectRefused([](json& d) { d["objects"][0]["pose"]["rotation"][0][0] = 1e200; },
                "objects[0].pose.rotation");
}

TEST_F(HostileScene, HugePartVertexIsRefused) {
  ExpectRefused([](json& d) { d["objects"][1]["parts"][0]["vertices"][0][1] = 1e20; },
                "objects[1].parts[0].vertices[0][1]");
}

TEST_F(HostileScene, HugeSupportAndOpeningSizesAreRefused) {
  ExpectRefused([](json& d) { d["target_support"]["half_extents"][0] = 1e200; },
                "target_support.half_extents[0]");
  ExpectRefused([](json& d) { d["supports"][0]["clear_height"] = 1e300; }, "supports[0].clear_height");
}

TEST_F(HostileScene, IntegersBeyondIntAreRefusedBeforeNarrowing) {
  // 4294967297 = 2^32 + 1 would narrow to 1, the scene's real target index.
  ExpectRefused([](json& d) { d["target"] = 4294967297ull; }, "target");
  ExpectRefused([](json& d) { d["env"] = 4294967297ull; }, "env");
  ExpectRefused([](json& d) { d["spec"]["max_obstacles"] = -4294967296ll; }, "spec.max_obstacles");
  ExpectRefused([](json& d) { d["target_support"]["object"] = 4294967296ull; }, "target_support.object");
  ExpectRefused([](json& d) { d["supports"][0]["part"] = -2; }, "supports[0].part");
  ExpectRefused([](json& d) { d["objects"][1]["parts"][0]["faces"][0][0] = 4294967296ull; },
                "objects[1].parts[0].faces[0]");
  ExpectRefused([](json& d) { d["seed"] = -1; }, "seed");
  ExpectRefused([](json& d) { d["target"] = 1.5; }, "target");
}

TEST_F(HostileScene, MeshFileWithAFarVertexIsRefused) {
  WriteFileAtomic(dir_ / "meshes/target.off",
                  "OFF\n4 4 0\n0 0 0\n1e20 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  ExpectLoadError("meshes/target.off", "vertex 1 x");
}

TEST(HostileMesh, ObjAndOffReadersRefuseFarVertices) {
  const fs::path dir = fs::temp_directory_path() / ("wts_hostile_mesh_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string faces_obj = "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  WriteFileAtomic(dir / "far.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 -1e20\n" + faces_obj);
  WriteFileAtomic(dir / "near.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 100\n" + faces_obj);
  try {
    ReadMesh(dir / "far.obj");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("far.obj: vertex 3 z"), std::string::npos) << msg;
    EXPECT_NE(msg.find("-1e+20"), std::string::npos) << msg;
  }
  EXPECT_EQ(ReadMesh(dir / "near.obj").NumVertices(), 4);  // exactly at the bound is accepted
  fs::remove_all(dir);
}

TEST(Bounds, CheckedIntegerComparesAtFullWidth) {
  EXPECT_EQ(CheckedInteger<int>(json(5), 0, 5, "n"), 5);
  EXPECT_EQ(CheckedInteger<int>(json(-3), -3, 5, "n"), -3);
  EXPECT_EQ(CheckedInteger<uint64_t>(json(UINT64_MAX), 0, UINT64_MAX, "n"), UINT64_MAX);
  EXPECT_THROW(CheckedInteger<int>(json(4294967297ull), 0, 5, "n"), InputError);
  EXPECT_THROW(CheckedInteger<int>(json(-1), 0, 5, "n"), InputError);
  EXPECT_THROW(CheckedInteger<uint64_t>(json(-1), 0, UINT64_MAX, "n"), InputError);
  EXPECT_THROW(CheckedInteger<int>(json(2.0), 0, 5, "n"), InputError);
  EXPECT_THROW(CheckedInteger<int>(json("2"), 0, 5, "n"), InputError);
  try {
    CheckedInteger<int>(json(4294967297ull), 0, 5, "f.json: target");
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "f.json: target: 4294967297 is not in [0, 5]");
  }
  EXPECT_EQ(CheckedCoordinate(-100.0, "x"), -100.0);
  EXPECT_THROW(CheckedCoordinate(100.5, "x"), InputError);
  EXPECT_THROW(CheckedCoordinate(std::nan(""), "x"), InputError);
  EXPECT_THROW(CheckedSize(-0.1, "h"), InputError);
}

}  // namespace
}  // namespace wts
