// Recorded observations (perception/recorded.h) and .npy images (perception/npy_io.h): a simulated
// observation written and read back gives the same images, cameras and roles, and ObserveImages on it the
// same cloud and cuboids as Observe; the same scene recorded in the robot's base frame with millimetre PNG
// depth and quaternion poses (as a real robot records it) gives that cloud moved into the base frame within
// the depth quantisation; hostile folders are one InputError line naming the file and field.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"
#include "core/rng.h"
#include "geometry/camera.h"
#include "geometry/scene.h"
#include "perception/image_io.h"
#include "perception/npy_io.h"
#include "perception/observation.h"
#include "perception/raycaster.h"
#include "perception/recorded.h"
#include "tests/expect_input_error.h"
#include "tests/test_folder.h"

namespace wts {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using wts_test::ExpectInputErrorNaming;

std::string NpyBytes(const std::string& dict, const std::string& data, int major = 1) {
  std::string header = dict;
  const size_t prefix = major == 1 ? 10 : 12;
  header.append((64 - (prefix + header.size() + 1) % 64) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY", 6);
  out += static_cast<char>(major);
  out += '\0';
  const uint32_t n = static_cast<uint32_t>(header.size());
  out += static_cast<char>(n & 0xFF);
  out += static_cast<char>((n >> 8) & 0xFF);
  if (major != 1) {
    out += static_cast<char>((n >> 16) & 0xFF);
    out += static_cast<char>(n >> 24);
  }
  return out + header + data;
}

class Npy : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = wts_test::FreshTestFolder("wts_npy"); }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(Npy, RoundTripsFloatAndUint16Images) {
  const std::vector<float> depth = {0.0f, 0.25f, 1.5f, 3.0e-3f, 2.75f, 0.125f};
  WriteNpyFloat32(dir_ / "d.npy", 3, 2, depth);
  const NpyImage d = ReadNpyImage(dir_ / "d.npy");
  EXPECT_EQ(d.width, 3);
  EXPECT_EQ(d.height, 2);
  EXPECT_EQ(d.dtype, "<f4");
  EXPECT_FALSE(d.IsInteger());
  for (size_t i = 0; i < depth.size(); ++i) EXPECT_EQ(d.values[i], depth[i]);
  const std::vector<uint16_t> ids = {0, 1, 65535, 7};
  WriteNpyUint16(dir_ / "s.npy", 2, 2, ids);
  const NpyImage s = ReadNpyImage(dir_ / "s.npy");
  EXPECT_TRUE(s.IsInteger());
  for (size_t i = 0; i < ids.size(); ++i) EXPECT_EQ(s.values[i], ids[i]);
  EXPECT_EQ(ReadFile(dir_ / "d.npy").size() % 16, (64 + 24) % 16) << "header padded as np.save pads it";
}

TEST_F(Npy, ReadsWhatNumpyWritesInOtherTypesAndVersions) {
  const double values[2] = {0.5, -1.25};
  std::string data(16, '\0');
  std::memcpy(data.data(), values, 16);
  WriteFileAtomic(dir_ / "f8.npy",
                  NpyBytes("{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2), }", data, 2));
  const NpyImage f8 = ReadNpyImage(dir_ / "f8.npy");
  EXPECT_EQ(f8.values, std::vector<double>({0.5, -1.25}));
  WriteFileAtomic(dir_ / "u1.npy",
                  NpyBytes("{\"descr\": \"|u1\", \"shape\": (2, 1), \"fortran_order\": False}", "\x03\x04"));
  EXPECT_EQ(ReadNpyImage(dir_ / "u1.npy").values, std::vector<double>({3, 4}));
}

TEST_F(Npy, HostileFilesAreOneLineNamingTheProblem) {
  const std::string ok = "{'descr': '<u2', 'fortran_order': False, 'shape': (1, 2), }";
  const std::string four(4, '\0');
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"not a numpy file at all", "magic"},
      {NpyBytes("{'descr': '>u2', 'fortran_order': False, 'shape': (1, 2), }", four), "dtype '>u2'"},
      {NpyBytes("{'descr': '<u2', 'fortran_order': True, 'shape': (1, 2), }", four), "fortran_order"},
      {NpyBytes("{'descr': '<u2', 'fortran_order': False, 'shape': (1, 2, 1), }", four), "shape"},
      {NpyBytes("{'descr': '<u2', 'fortran_order': False, 'shape': (0, 2), }", ""), "shape"},
      {NpyBytes("{'descr': '<u2', 'fortran_order': False, 'shape': (99999999, 2), }", four), "shape"},
      {NpyBytes("{'descr': '<u2', 'fortran_order': False}", four), "'shape'"},
      {NpyBytes(ok, std::string(3, '\0')), "data bytes"},
      {NpyBytes(ok, std::string(6, '\0')), "data bytes"},
      {NpyBytes("{'descr': '<u2', 'fortran_order': False, 'shape': (1, 2), 'descr': '<u2'}", four),
       "repeated"},
      {NpyBytes("{'descr': '<u2' 'fortran_order': False}", four), "header"},
      {std::string("\x93NUMPY\x01\x00\xff\xff{", 11), "truncated"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const fs::path f = dir_ / ("bad" + std::to_string(i) + ".npy");
    WriteFileAtomic(f, cases[i].first);
    ExpectInputErrorNaming([&] { ReadNpyImage(f); }, f.string(), cases[i].second);
  }
}

// A small cluttered scene seen by the head camera, as `wts scene` observes it.
struct Seen {
  Scene scene;
  std::unique_ptr<Raycaster> raycaster;
  Observation obs;
};

Seen SeeScene() {
  Seen s;
  EnvSpec spec;
  spec.type = 2;
  s.scene = GenerateScene(spec, 3);
  s.raycaster = std::make_unique<Raycaster>(s.scene);
  ObserveOptions options;
  options.noise.model = NoiseModel::Kinect;
  options.threads = 1;
  s.obs = Observe(*s.raycaster, {HeadCamera(212, 120)}, options, 11);
  return s;
}

RecordedObservation Record(const Seen& s) {
  RecordedObservation rec;
  rec.frame = "world";
  rec.X_FB = RobotBasePose();
  rec.task = Task::Grasp;
  rec.robot = "sawyer";
  rec.q = Eigen::VectorXd::LinSpaced(7, -0.3, 0.3);
  for (const CameraView& v : s.obs.views) rec.views.push_back(CameraView{v.camera, v.image, {}});
  rec.segments = s.raycaster->Segments();
  return rec;
}

class Recorded : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = wts_test::FreshTestFolder("wts_recorded"); }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(Recorded, ASimulatedObservationRoundTripsAndObservesTheSame) {
  const Seen s = SeeScene();
  WriteRecordedObservation(dir_, Record(s));
  const RecordedObservation back = ReadRecordedObservation(dir_);
  EXPECT_EQ(back.frame, "world");
  EXPECT_TRUE(back.X_FB.isApprox(RobotBasePose(), 0.0));
  ASSERT_TRUE(back.task.has_value());
  EXPECT_EQ(*back.task, Task::Grasp);
  EXPECT_EQ(back.robot, "sawyer");
  EXPECT_EQ(back.q, Eigen::VectorXd::LinSpaced(7, -0.3, 0.3));
  ASSERT_EQ(back.views.size(), 1u);
  const CameraView& a = s.obs.views[0];
  const CameraView& b = back.views[0];
  EXPECT_EQ(b.camera.name, "head");
  EXPECT_EQ(b.camera.K.cx, a.camera.K.cx);
  EXPECT_EQ(b.camera.K.fy, a.camera.K.fy);
  EXPECT_TRUE(b.camera.X_WC.isApprox(a.camera.X_WC, 0.0)) << "poses round-trip exactly";
  EXPECT_EQ(b.image.depth, a.image.depth);
  EXPECT_EQ(b.image.segment, a.image.segment);
  ASSERT_EQ(back.segments.size(), s.raycaster->Segments().size());
  for (size_t i = 0; i < back.segments.size(); ++i)
    EXPECT_EQ(back.segments[i].role, s.raycaster->Segments()[i].role);

  ObserveOptions options;
  const Observation o = ObserveImages(back.views, back.segments, options);
  ASSERT_EQ(o.cloud.Size(), s.obs.cloud.Size());
  EXPECT_GT(o.cloud.Count(Role::Target), 0u);
  for (size_t i = 0; i < o.cloud.Size(); ++i) {
    ASSERT_EQ(o.cloud.points[i], s.obs.cloud.points[i]) << i;
    ASSERT_EQ(o.cloud.labels[i], s.obs.cloud.labels[i]) << i;
  }
  ASSERT_EQ(o.cuboids.size(), s.obs.cuboids.size());
  for (size_t i = 0; i < o.cuboids.size(); ++i) {
    EXPECT_TRUE(o.cuboids[i].X_WB.isApprox(s.obs.cuboids[i].X_WB, 0.0));
    EXPECT_EQ(o.cuboids[i].half_extents, s.obs.cuboids[i].half_extents);
  }
  ASSERT_TRUE(o.occupancy && s.obs.occupancy);
  EXPECT_EQ(o.occupancy->size(), s.obs.occupancy->size());
}

// The same view as a real robot records it: base frame, depth in millimetres (PNG), the pose as a quaternion.
TEST_F(Recorded, ARobotFrameRecordingWithMillimetreDepthGivesTheCloudInTheBaseFrame) {
  const Seen s = SeeScene();
  const CameraView& v = s.obs.views[0];
  const Isometry3 X_BC = RobotBasePose().inverse() * v.camera.X_WC;
  std::vector<uint16_t> mm(v.image.depth.size());
  for (size_t i = 0; i < mm.size(); ++i)
    mm[i] = static_cast<uint16_t>(std::lround(v.image.depth[i] * 1000.0));
  WritePng16(dir_ / "depth.png", v.image.width, v.image.height, mm);
  WritePng16(dir_ / "ids.png", v.image.width, v.image.height, v.image.segment);
  const Eigen::Quaterniond q(X_BC.linear());
  json segments = json::array();
  for (size_t i = 0; i < s.raycaster->Segments().size(); ++i)
    segments.push_back({{"id", i + 1}, {"role", ToString(s.raycaster->Segments()[i].role)}});
  const json root = {{"format", "wts-observation-1"},
                     {"frame", "base"},
                     {"cameras",
                      {{{"name", "head"},
                        {"depth", "depth.png"},
                        {"segments", "ids.png"},
                        {"intrinsics",
                         {{"width", v.camera.K.width},
                          {"height", v.camera.K.height},
                          {"fx", v.camera.K.fx},
                          {"fy", v.camera.K.fy},
                          {"cx", v.camera.K.cx - 0.5},
                          {"cy", v.camera.K.cy - 0.5}}},
                        {"pose",
                         {{"xyz", {X_BC.translation().x(), X_BC.translation().y(), X_BC.translation().z()}},
                          {"quaternion_xyzw", {q.x(), q.y(), q.z(), q.w()}}}}}}},
                     {"segments", segments}};
  WriteFileAtomic(dir_ / "observation.json", root.dump());
  const RecordedObservation rec = ReadRecordedObservation(dir_);
  EXPECT_TRUE(rec.X_FB.isApprox(Isometry3::Identity(), 0.0));
  ObserveOptions options;
  options.voxel = 0;
  const Observation o = ObserveImages(rec.views, rec.segments, options);
  ObserveOptions world_options = options;
  const Observation w =
      ObserveImages({CameraView{v.camera, v.image, {}}}, s.raycaster->Segments(), world_options);
  ASSERT_EQ(o.cloud.Size(), w.cloud.Size());
  const Isometry3 X_BW = RobotBasePose().inverse();
  double worst = 0;
  for (size_t i = 0; i < o.cloud.Size(); ++i) {
    const Vec3 expected = X_BW * w.cloud.points[i].cast<double>();
    worst = std::max(worst, (o.cloud.points[i].cast<double>() - expected).norm());
    ASSERT_EQ(o.cloud.labels[i], w.cloud.labels[i]);
  }
  EXPECT_LT(worst, 0.5e-3 * 1.75 + 1e-5) << "within half a millimetre of depth along each pixel's ray";
}

TEST_F(Recorded, HostileFoldersAreOneLineNamingTheFileAndField) {
  const Seen s = SeeScene();
  WriteRecordedObservation(dir_, Record(s));
  const fs::path file = dir_ / "observation.json";
  const json good = json::parse(ReadFile(file));
  const std::vector<uint16_t> ids = s.obs.views[0].image.segment;
  const int w = s.obs.views[0].image.width, h = s.obs.views[0].image.height;
  auto with = [&](const std::function<void(json&)>& edit, const std::string& field) {
    json j = good;
    edit(j);
    WriteFileAtomic(file, j.dump());
    ExpectInputErrorNaming([&] { ReadRecordedObservation(dir_); }, "observation.json", field);
  };
  with([](json& j) { j["format"] = "wts-observation-9"; }, "$.format");
  with([](json& j) { j["colour"] = 1; }, "$.colour");
  with([](json& j) { j.erase("base_pose"); }, "$.base_pose");
  with([](json& j) { j["task"] = "push"; }, "$.task");
  with([](json& j) { j["q"] = json::array({1.0, "x"}); }, "$.q[1]");
  with([](json& j) { j["segments"][0]["role"] = "floor"; }, "$.segments[0].role");
  with([](json& j) { j["segments"][1]["id"] = j["segments"][0]["id"]; }, "$.segments[1].id");
  with([](json& j) { j["cameras"][0]["intrinsics"]["fx"] = -1; }, "$.cameras[0].intrinsics");
  with([](json& j) { j["cameras"][0]["pose"]["rotation"][0] = {2, 0, 0}; }, "$.cameras[0].pose.rotation");
  with([](json& j) { j["cameras"][0]["depth"] = "../elsewhere.npy"; }, "$.cameras[0].depth");
  with([](json& j) { j["cameras"][0]["depth"] = "head_depth.tiff"; }, "$.cameras[0].depth");
  with([](json& j) { j["cameras"][0]["depth_scale"] = 0; }, "$.cameras[0].depth_scale");
  with([](json& j) { j["cameras"][0]["pose"]["quaternion_xyzw"] = {0, 0, 0, 2}; }, "$.cameras[0].pose");
  // Images that do not fit the description.
  with([&](json& j) { j["cameras"][0]["intrinsics"]["width"] = w + 1; }, "head_depth.npy");
  WriteFileAtomic(file, good.dump());
  json fewer = good;
  fewer["segments"].erase(fewer["segments"].size() - 1);  // the last id is in the image but not listed
  WriteFileAtomic(file, fewer.dump());
  ExpectInputErrorNaming([&] { ReadRecordedObservation(dir_); }, "head_segments.png", "is not listed");
  WriteFileAtomic(file, good.dump());
  std::vector<float> depth(static_cast<size_t>(w) * h, 0.5f);
  depth[5] = -1.0f;
  WriteNpyFloat32(dir_ / "head_depth.npy", w, h, depth);
  ExpectInputErrorNaming([&] { ReadRecordedObservation(dir_); }, "head_depth.npy", "pixel (5, 0)");
  depth[5] = std::numeric_limits<float>::quiet_NaN();
  WriteNpyFloat32(dir_ / "head_depth.npy", w, h, depth);
  ExpectInputErrorNaming([&] { ReadRecordedObservation(dir_); }, "head_depth.npy", "pixel (5, 0)");
  (void)ids;
  fs::remove(file);
  ExpectInputErrorNaming([&] { ReadRecordedObservation(dir_); }, dir_.string(), "no observation.json");
  WriteFileAtomic(file, "{ not json");
  ExpectInputErrorNaming([&] { ReadRecordedObservation(dir_); }, "observation.json", "not JSON");
}

}  // namespace
}  // namespace wts
