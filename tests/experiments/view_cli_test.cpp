// wts view end to end: the page of a `wts scene` folder carries the data JSON with one mesh per scene object,
// the cloud of cloud.ply, the cuboids of cuboids.json, the occupancy voxels and the robot at home; the page
// of a `wts demo` folder adds q* and the runs' starts and results, the path animation and the wrist camera,
// and stays under 3 MB; `--results` of a one-episode naive evaluation re-simulates it and passes, and with
// another
// --seed refuses (one line naming the field, exit 2); bad input is one line, exit 2. The tests that write a
// page are skipped when the build has no three.js (scripts/setup.sh not run).
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "geometry/scene.h"
#include "perception/cloud_io.h"
#include "perception/observation_io.h"
#include "tests/test_folder.h"
#include "tests/vendor_urdf.h"
#include "wts_cli.h"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using wts_test::ExpectOneLineError;
using wts_test::Output;
using wts_test::Slurp;
using wts_test::Wts;

constexpr const char* kNoThree = "three.js is not installed";

class ViewCli : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = wts_test::FreshTestFolder("wts_view_cli"); }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// The data JSON inside the page's <script id="wts-data"> element.
json PageData(const fs::path& html) {
  const std::string text = Slurp(html);
  const size_t id = text.find("id=\"wts-data\"");
  if (id == std::string::npos) return json();
  const size_t begin = text.find('>', id) + 1, end = text.find("</script>", begin);
  return json::parse(text.substr(begin, end - begin));
}

// Bytes a base64 text decodes to.
size_t DecodedBytes(const std::string& b64) {
  const size_t pad = std::count(b64.end() - std::min<size_t>(2, b64.size()), b64.end(), '=');
  return b64.size() / 4 * 3 - pad;
}

// A typed array is consistent: its b64 holds product(shape) values of its dtype.
void ExpectArray(const json& a, const std::string& dtype, size_t width) {
  ASSERT_TRUE(a.is_object()) << a.dump().substr(0, 200);
  EXPECT_EQ(a["dtype"], dtype);
  size_t n = 1;
  for (const auto& s : a["shape"]) n *= s.get<size_t>();
  EXPECT_EQ(DecodedBytes(a["b64"].get<std::string>()), n * width);
}

// The page of `view_args` (exit 0), or false when the build has no three.js.
bool WritePage(const std::string& view_args, Output* o) {
  *o = Wts("view " + view_args);
  if (o->code == 2 && o->err.find(kNoThree) != std::string::npos) {
    // A developer's build without npm may skip; CI (CI set) installs three.js, so a skip there hides a broken
    // set-up.
    if (std::getenv("CI") != nullptr) ADD_FAILURE() << "CI without three.js: " << o->err;
    return false;
  }
  EXPECT_EQ(o->code, 0) << o->err;
  return true;
}

TEST_F(ViewCli, SceneFolderPageCarriesTheSceneCloudCuboidsAndRobot) {
  const fs::path scene = dir_ / "scene";
  ASSERT_EQ(Wts("scene --env 2 --seed 4 --out " + scene.string()).code, 0);
  Output o;
  if (!WritePage(scene.string(), &o)) GTEST_SKIP() << o.err;
  const fs::path html = scene / "view.html";
  ASSERT_TRUE(fs::is_regular_file(html));
  const std::string text = Slurp(html);
  for (const char* slot : {"/*WTS_THREE*/", "/*WTS_ORBIT*/", "/*WTS_APP*/", "\"WTS_DATA\""})
    EXPECT_EQ(text.find(slot), std::string::npos) << slot;
  EXPECT_NE(text.find("OrbitControls"), std::string::npos);

  const json data = PageData(html);
  ASSERT_TRUE(data.is_object());
  EXPECT_EQ(data["version"], 1);
  EXPECT_EQ(data["meshes"].size(), wts::LoadScene(scene).objects.size());
  for (const auto& mesh : data["meshes"]) {
    ExpectArray(mesh["vertices"], "f32", 4);
    ExpectArray(mesh["faces"], "u32", 4);
  }
  const size_t points = wts::ReadCloudPly(scene / "cloud.ply").Size();
  EXPECT_GT(points, 1000u);
  EXPECT_EQ(data["cloud"]["positions"]["shape"][0], points);
  ExpectArray(data["cloud"]["positions"], "f32", 4);
  ExpectArray(data["cloud"]["labels"], "u8", 1);
  EXPECT_EQ(data["cuboids"].size(), wts::ReadCuboids(scene / "cuboids.json").size());
  ASSERT_TRUE(data.contains("voxels"));
  EXPECT_GT(data["voxels"]["centers"]["shape"][0].get<size_t>(), 0u);
  const json& robot = data["robot"];
  EXPECT_EQ(robot["name"], "sawyer");
  ASSERT_GE(robot["poses"].size(), 1u);
  EXPECT_EQ(robot["poses"][0]["kind"], "home");
  EXPECT_EQ(robot["poses"][0]["link_poses"]["shape"][0], robot["links"].size());
  ExpectArray(robot["poses"][0]["link_poses"], "f32", 4);
  ASSERT_EQ(data["cameras"].size(), 1u);
  EXPECT_EQ(data["cameras"][0]["name"], "head");
  EXPECT_EQ(data["cameras"][0]["width"], 640);
  EXPECT_EQ(data["cameras"][0]["images"].size(), 2u);
  EXPECT_TRUE(data["contact"].is_null());
  EXPECT_EQ(wts_test::Lines(o.out).size(), 1u);
}

// With a vendor-style URDF (every collision a package:// mesh, tests/vendor_urdf.h) each shape is a convex
// hull that carries its triangles.
TEST_F(ViewCli, VendorUrdfPageCarriesTheHullTriangles) {
  const fs::path scene = dir_ / "scene";
  ASSERT_EQ(Wts("scene --env 1 --seed 4 --out " + scene.string() + " --width 320 --height 240").code, 0);
  const wts_test::VendorRobot vendor = wts_test::WriteVendorRobot("panda", dir_ / "src");
  Output o;
  if (!WritePage(
          scene.string() + " --urdf " + vendor.urdf.string() + " --package-path " + vendor.root.string(), &o))
    GTEST_SKIP() << o.err;
  const json data = PageData(scene / "view.html");
  size_t hulls = 0;
  for (const auto& link : data["robot"]["links"]) {
    for (const auto& shape : link["shapes"]) {
      EXPECT_EQ(shape["type"], "convex");
      ExpectArray(shape["vertices"], "f32", 4);
      ExpectArray(shape["faces"], "u32", 4);
      EXPECT_GE(shape["faces"]["shape"][0].get<size_t>(), 4u);
      ++hulls;
    }
  }
  EXPECT_EQ(hulls, vendor.meshes.size());
}

TEST_F(ViewCli, DemoFolderPageCarriesTheStartsPathAndWristCamera) {
  wts_test::WriteTinyModel(dir_ / "tiny.wtsm", "grasp");
  const fs::path demo = dir_ / "demo";
  ASSERT_EQ(Wts("demo --model " + (dir_ / "tiny.wtsm").string() + " --env 1 --seed 3 --no-validate --out " +
                demo.string())
                .code,
            0);
  Output o;
  if (!WritePage(demo.string() + " --out " + (dir_ / "demo.html").string(), &o)) GTEST_SKIP() << o.err;
  const fs::path html = dir_ / "demo.html";
  EXPECT_LT(fs::file_size(html), 3'000'000u);
  const json data = PageData(html);
  ASSERT_TRUE(data.is_object());
  const json start = json::parse(Slurp(demo / "start.json"));
  const json result = json::parse(Slurp(demo / "result.json"));
  EXPECT_EQ(data["panel"]["method"], "ours");
  EXPECT_EQ(data["panel"]["reason"], result["reason"]);
  size_t poses = 1 + (start["q"].is_array() ? 1 : 0);
  for (const auto& run : start["runs"]) poses += 1 + (run.contains("q") ? 1 : 0);
  EXPECT_EQ(data["robot"]["poses"].size(), poses);
  const json path = json::parse(Slurp(demo / "path.json"));
  if (!path["waypoints"].empty()) {
    ASSERT_EQ(data["robot"]["tracks"].size(), 1u);
    EXPECT_EQ(data["robot"]["tracks"][0]["name"], "path");
    EXPECT_GE(data["robot"]["tracks"][0]["link_poses"]["shape"][0].get<size_t>(), path["waypoints"].size());
    ExpectArray(data["robot"]["tracks"][0]["link_poses"], "f32", 4);
  }
  EXPECT_EQ(data["cameras"].size(), start["q"].is_array() ? 2u : 1u);
  // The occupancy map the method planned in (the demo's occupancy.bt).
  ASSERT_TRUE(data.contains("voxels"));
  EXPECT_GT(data["voxels"]["centers"]["shape"][0].get<size_t>(), 0u);
}

TEST_F(ViewCli, ResultsEpisodeIsReSimulatedAndAnotherSeedIsRefused) {
  const fs::path results = dir_ / "r.jsonl";
  const Output eval =
      Wts("eval --method naive --env 1 --episodes 1 --seed 5 --no-validate --threads 1 --out " +
          results.string());
  ASSERT_EQ(eval.code, 0) << eval.err;
  const json line = json::parse(wts_test::Lines(Slurp(results)).front());
  Output o;
  const fs::path html = dir_ / "episode.html";
  if (!WritePage(
          "--results " + results.string() + " --episode 0 --seed 5 --no-validate --out " + html.string(), &o))
    GTEST_SKIP() << o.err;
  const json data = PageData(html);
  ASSERT_TRUE(data.is_object());
  EXPECT_EQ(data["panel"]["method"], "naive");
  EXPECT_EQ(data["panel"]["reason"], line["reason"]);
  EXPECT_GE(data["meshes"].size(), 2u);
  EXPECT_GE(data["robot"]["poses"].size(), line["q_start"].empty() ? 1u : 2u);
  if (line["skill_steps"].get<int>() > 0) {
    const json& tracks = data["robot"]["tracks"];
    ASSERT_EQ(tracks.size(), 2u);
    EXPECT_EQ(tracks[1]["name"], "skill");
    EXPECT_GE(tracks[1]["link_poses"]["shape"][0].get<int>(), line["skill_steps"].get<int>());
  }
  ASSERT_GE(data["cameras"].size(), 1u);
  EXPECT_EQ(data["cameras"][0]["name"], "head");

  ExpectOneLineError("view --results " + results.string() + " --episode 0 --seed 6 --no-validate --out " +
                         (dir_ / "x.html").string(),
                     "scene_seed");
  EXPECT_FALSE(fs::exists(dir_ / "x.html"));
  ExpectOneLineError("view --results " + results.string() + " --episode 3 --seed 5 --no-validate",
                     "--episode 3");
}

TEST_F(ViewCli, BadInputIsOneLine) {
  ExpectOneLineError("view " + (dir_ / "missing").string(), "no such folder");
  ExpectOneLineError("view " + dir_.string(), "scene.json");
  ExpectOneLineError("view", "--results");
  ExpectOneLineError("view " + dir_.string() + " --episode 0", "--episode");
  ExpectOneLineError("view --results " + (dir_ / "none.jsonl").string() + " --episode 0", "no such file");
  wts_test::WriteText(dir_ / "empty.jsonl", "");
  ExpectOneLineError("view --results " + (dir_ / "empty.jsonl").string() + " --episode 0", "no such episode");
  ExpectOneLineError("view --results " + (dir_ / "empty.jsonl").string(), "--episode");
}

}  // namespace
