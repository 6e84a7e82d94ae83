// Expert demonstrations (sim/demos.h): the privileged expert succeeds on the open table and its recording is
// consistent (configurations, poses, labels); a demonstration is a pure function of (options, seed, index);
// the file round-trips, resumes after a crash and refuses what it must.
#include <gtest/gtest.h>

// The HDF5 C API, to corrupt a file the way a foreign writer would (libhdf5 is linked in through wts::sim).
#if __has_include(<hdf5/serial/hdf5.h>)
#include <hdf5/serial/hdf5.h>
#else
#include <hdf5.h>
#endif

#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"
#include "robot/kinematics.h"
#include "robot/robot_source.h"
#include "sim/demos.h"
#include "tests/expect_input_error.h"
#include "tests/test_folder.h"

namespace wts {
namespace {
namespace fs = std::filesystem;

RobotModel Sawyer() {
  return LoadRobot(RobotSource{});  // the shipped Sawyer at RobotBasePose()
}

DemoHeader HeaderFor(const RobotModel& model, const DemoOptions& options, const std::string& skill, int n) {
  DemoHeader h;
  h.skill = skill;
  h.robot = model.name();
  h.nq = model.nq();
  h.joint_names = model.joint_names();
  h.settings_json = DemoSettingsJson(options, 1, n);
  return h;
}

class DemosFile : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = wts_test::FreshTestFolder("wts_demos"); }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST(Demonstrations, TheExpertSucceedsAndItsRecordingIsConsistent) {
  const RobotModel model = Sawyer();
  for (const Task task : {Task::Grasp, Task::Place}) {
    const DemoOptions options = DefaultDemoOptions(1, task);
    int succeeded = 0;
    for (int i = 0; i < 3; ++i) {
      const Demonstration d = CollectDemonstration(model, options, 1, i);
      SCOPED_TRACE(std::string(ToString(task)) + " demonstration " + std::to_string(i) + ": " + d.outcome);
      if (!d.ok()) continue;
      ++succeeded;
      ASSERT_GE(d.steps.size(), 5u);
      std::string why;
      EXPECT_TRUE(IsValidDemo(d, model.nq(), i, &why)) << why;
      // Each step's configuration gives its tool pose (the recording is of one motion).
      RobotData data(model);
      for (const DemoStep& s : d.steps) {
        ForwardKinematics(model, &data, s.q);
        EXPECT_LT((ToolPose(model, data).matrix() - s.X_WT.matrix()).norm(), 1e-9);
      }
      // The labels compose back to the motion; the last is the identity (the gripper action).
      Isometry3 X = d.steps.front().X_WT;
      for (int t = 0; t + 1 < static_cast<int>(d.steps.size()); ++t) X = X * RelativeAction(d, t);
      EXPECT_LT((X.matrix() - d.steps.back().X_WT.matrix()).norm(), 1e-9);
      EXPECT_TRUE(RelativeAction(d, static_cast<int>(d.steps.size()) - 1).isApprox(Isometry3::Identity()));
      // The camera saw the target at the start (the start views it), in the tool frame: within a metre.
      ASSERT_FALSE(d.steps.front().points_T.empty());
      for (const auto& p : d.steps.front().points_T) EXPECT_LT(p.norm(), 1.0f);
      EXPECT_LE(d.steps.front().points_T.size(), static_cast<size_t>(options.max_points));
    }
    EXPECT_GE(succeeded, 2) << ToString(task);
  }
}

TEST(Demonstrations, ADemonstrationDependsOnlyOnItsSeedAndIndex) {
  const RobotModel model = Sawyer();
  const DemoOptions options = DefaultDemoOptions(1, Task::Grasp);
  const DemoHeader header = HeaderFor(model, options, "grasp", 2);
  const Demonstration a = CollectDemonstration(model, options, 1, 1);
  const Demonstration b = CollectDemonstration(model, options, 1, 1);
  const Demonstration c = CollectDemonstration(model, options, 1, 0);
  EXPECT_EQ(DemoFingerprint(header, {a}), DemoFingerprint(header, {b}));
  EXPECT_NE(DemoFingerprint(header, {a}), DemoFingerprint(header, {c}));
  EXPECT_NE(DemoSceneSeed(1, 1, Task::Grasp, 0, 0), DemoSceneSeed(1, 1, Task::Grasp, 0, 1));
  EXPECT_NE(DemoSceneSeed(1, 1, Task::Grasp, 0, 0) >> 63, 1u)
      << "demonstration scenes are not evaluation scenes";
}

TEST(Demonstrations, BadOptionsAndStepsAreRefused) {
  const RobotModel model = Sawyer();
  DemoOptions options = DefaultDemoOptions(1, Task::Grasp);
  options.max_attempts = 0;
  EXPECT_THROW(CollectDemonstration(model, options, 1, 0), InputError);
  options = DefaultDemoOptions(1, Task::Grasp);
  EXPECT_THROW(CollectDemonstration(model, options, 1, -1), InputError);
  Demonstration d;
  d.outcome = "success";
  EXPECT_THROW(RelativeAction(d, 0), InputError);
  std::string why;
  EXPECT_FALSE(IsValidDemo(d, model.nq(), 3, &why));  // a success without steps
  EXPECT_NE(why.find("/demos/000003"), std::string::npos) << why;
}

// A small hand-made demonstration (no simulation): 3 steps.
Demonstration Handmade(int nq, double shift) {
  Demonstration d;
  d.scene_seed = 42;
  d.target_kind = "mug";
  d.attempts = 2;
  d.outcome = "success";
  for (int t = 0; t < 3; ++t) {
    DemoStep s;
    s.q = Eigen::VectorXd::Constant(nq, 0.1 * t + shift);
    s.X_WT.translation() = Vec3(0.5, 0.01 * t, 0.3);
    for (int k = 0; k < t + 1; ++k) s.points_T.emplace_back(0.01f * k, 0.02f, 0.2f);
    d.steps.push_back(s);
  }
  return d;
}

TEST_F(DemosFile, RoundTripsResumesAndRefusesMisuse) {
  const RobotModel model = Sawyer();
  const DemoOptions options = DefaultDemoOptions(1, Task::Grasp);
  const DemoHeader header = HeaderFor(model, options, "grasp", 3);
  const fs::path out = dir_ / "d.h5";
  Demonstration failed;
  failed.outcome = "skill_collision:right_l5:table";
  failed.attempts = 10;
  const std::vector<Demonstration> demos = {Handmade(model.nq(), 0.0), failed, Handmade(model.nq(), 0.5)};
  {
    DemoWriter w = DemoWriter::Open(out, header);
    w.Write(0, demos[0]);
    w.WriteIncompleteForTesting(1, demos[1]);  // a crash in the middle of demonstration 1
    EXPECT_THROW(w.Write(0, demos[0]), InputError) << "never written twice";
  }
  {
    DemoHeader other = header;
    other.settings_json = "{\"seed\":2}";
    wts_test::ExpectInputErrorNaming([&] { DemoWriter::Open(out, other); }, "d.h5.partial", "settings_json");
  }
  {
    DemoWriter w = DemoWriter::Open(out, header);  // resumes: 0 complete, 1 dropped
    EXPECT_TRUE(w.Has(0));
    EXPECT_FALSE(w.Has(1));
    EXPECT_EQ(w.NumDropped(), 1);
    w.Write(2, demos[2]);
    wts_test::ExpectInputErrorNaming([&] { w.Finish(); }, "d.h5.partial", "/demos/000001");
    w.Write(1, demos[1]);
    w.Finish();
  }
  EXPECT_FALSE(fs::exists(out.string() + ".partial"));
  const DemoReader r(out);
  ASSERT_EQ(r.NumDemos(), 3);
  EXPECT_EQ(r.header(), header);
  std::vector<Demonstration> back;
  for (int i = 0; i < 3; ++i) back.push_back(r.Read(i));
  EXPECT_EQ(DemoFingerprint(header, back), DemoFingerprint(header, demos));
  EXPECT_EQ(DemoFileFingerprint(out), DemoFingerprint(header, demos));
  EXPECT_FALSE(back[1].ok());
  EXPECT_TRUE(back[1].steps.empty());
  EXPECT_EQ(back[2].steps[2].points_T.size(), 3u);
  wts_test::ExpectInputErrorNaming([&] { r.Read(3); }, "d.h5", "/demos/000003");
  wts_test::ExpectInputErrorNaming([&] { DemoWriter::Open(out, header); }, "d.h5", "already finished");
}

TEST_F(DemosFile, CorruptFilesAreOneLineErrors) {
  const RobotModel model = Sawyer();
  const DemoHeader header = HeaderFor(model, DefaultDemoOptions(1, Task::Grasp), "grasp", 1);
  const fs::path out = dir_ / "c.h5";
  {
    DemoWriter w = DemoWriter::Open(out, header);
    w.Write(0, Handmade(model.nq(), 0.0));
    w.Finish();
  }
  // Offsets that point past the points, rewritten in place with HDF5.
  {
    const hid_t f = H5Fopen(out.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hid_t d = H5Dopen2(f, "/demos/000000/cloud_offsets", H5P_DEFAULT);
    ASSERT_GE(d, 0);
    const int64_t bad[4] = {0, 5, 2, 6};
    ASSERT_GE(H5Dwrite(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, bad), 0);
    H5Dclose(d);
    H5Fclose(f);
  }
  const DemoReader r(out);
  wts_test::ExpectInputErrorNaming([&] { r.Read(0); }, "c.h5", "/demos/000000/cloud_offsets");
  // Not a demonstration file at all.
  const fs::path text = dir_ / "t.h5";
  {
    std::FILE* f = std::fopen(text.c_str(), "wb");
    std::fputs("not hdf5", f);
    std::fclose(f);
  }
  EXPECT_THROW(DemoReader{text}, InputError);
}

}  // namespace
}  // namespace wts
