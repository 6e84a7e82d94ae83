// wts robot | plan | views end to end on a scene written by `wts scene`; a vendor-style URDF with mesh
// collisions through --package-path and ROS_PACKAGE_PATH.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "tests/vendor_urdf.h"
#include "wts_cli.h"

namespace {
namespace fs = std::filesystem;
using wts_test::ExpectOneLineError;
using wts_test::Output;
using wts_test::Wts;

class RobotCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("wts_robot_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    ASSERT_EQ(Wts("scene --env 4 --seed 2 --out " + dir_.string() + " --width 320 --height 240").code, 0);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path dir_;
};
fs::path RobotCli::dir_;

TEST_F(RobotCli, RobotPrintsFramesAndCollision) {
  const Output o = Wts("robot --q home --scene " + dir_.string());
  ASSERT_EQ(o.code, 0) << o.err;
  const auto j = nlohmann::json::parse(o.out);
  EXPECT_EQ(j["keypoints"].size(), 8u);
  EXPECT_TRUE(j.contains("wrist_camera"));
  EXPECT_FALSE(j["collides"].get<bool>());
  const Output panda = Wts("robot --robot panda --q home");
  ASSERT_EQ(panda.code, 0) << panda.err;
}

TEST_F(RobotCli, WrongQIsOneClearLine) {
  const Output o = Wts("robot --q 0,0,0,0,0,0");
  EXPECT_NE(o.code, 0);
  EXPECT_NE(o.err.find("expected 7 joint values, got 6"), std::string::npos) << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  const fs::path bad = fs::temp_directory_path() / ("wts_bad_" + std::to_string(::getpid()) + ".urdf");
  FILE* f = std::fopen(bad.c_str(), "w");
  std::fputs("<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/>", f);
  std::fclose(f);
  const Output u = Wts("robot --urdf " + bad.string());
  EXPECT_NE(u.code, 0);
  EXPECT_NE(u.err.find(bad.string()), std::string::npos) << u.err;
  EXPECT_EQ(std::count(u.err.begin(), u.err.end(), '\n'), 1) << u.err;
  fs::remove(bad);
}

TEST_F(RobotCli, ViewsThenPlanToOne) {
  const Output v = Wts("views --scene " + dir_.string() + " --count 2 --seed 1 --world perceived");
  ASSERT_EQ(v.code, 0) << v.err;
  const auto views = nlohmann::json::parse(v.out);
  ASSERT_GE(views["found"].get<int>(), 1);
  std::string goal;
  for (const auto& x : views["configurations"][0]["q"])
    goal += (goal.empty() ? "" : ",") + std::to_string(x.get<double>());
  const Output p = Wts("plan --scene " + dir_.string() + " --from home --to " + goal + " --timeout 2");
  ASSERT_EQ(p.code, 0) << p.err;
  EXPECT_EQ(p.err, "") << "stderr is for errors only";
  const auto plan = nlohmann::json::parse(p.out);
  ASSERT_EQ(plan["status"], "solved") << p.out;
  EXPECT_TRUE(plan.contains("plan_ms"));
  EXPECT_GE(plan["path"].size(), 2u);
}

// A margin of 1e308 m crashed FCL and a count of 1e9 exhausted memory: both are flag errors (exit 2).
TEST_F(RobotCli, HugeMarginAndCountAreFlagErrors) {
  const std::string scene = " --scene " + dir_.string();
  ExpectOneLineError("plan" + scene + " --to home --margin 1e308", "--margin");
  ExpectOneLineError("plan" + scene + " --to home --margin -0.1", "--margin");
  ExpectOneLineError("views" + scene + " --count 1000000000", "--count");
  ExpectOneLineError("views" + scene + " --count -1", "--count");
}

// Largest difference between the numbers of two JSON documents of the same shape.
double MaxDifference(const nlohmann::json& a, const nlohmann::json& b) {
  if (a.is_number() && b.is_number()) return std::abs(a.get<double>() - b.get<double>());
  if (a.type() != b.type() || a.size() != b.size()) return INFINITY;
  double worst = 0;
  if (a.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it)
      worst = b.contains(it.key()) ? std::max(worst, MaxDifference(*it, b[it.key()])) : INFINITY;
  } else if (a.is_array()) {
    for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, MaxDifference(a[i], b[i]));
  }
  return worst;
}

// The shipped Sawyer with every collision a package:// mesh (tests/vendor_urdf.h): found through
// --package-path (repeatable) or ROS_PACKAGE_PATH, with the shipped robot's frames and key points; without
// either, one line naming the package.
TEST_F(RobotCli, VendorUrdfWithMeshCollisionsThroughPackagePaths) {
  ::unsetenv("ROS_PACKAGE_PATH");
  const fs::path root = fs::temp_directory_path() / ("wts_robot_cli_vendor_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const wts_test::VendorRobot vendor = wts_test::WriteVendorRobot("sawyer", root / "src");
  const std::string urdf = "robot --urdf " + vendor.urdf.string();
  const std::string packages =
      " --package-path " + (root / "none").string() + " --package-path " + vendor.root.string();
  const Output home = Wts(urdf + packages + " --q home");
  ASSERT_EQ(home.code, 0) << home.err;
  EXPECT_EQ(nlohmann::json::parse(home.out)["keypoints"].size(), 8u);
  const std::string q = " --q=0,-1.7,0,2.1,0,1.8,3.3161";
  const Output ours = Wts(urdf + packages + q), shipped = Wts("robot" + q);
  ASSERT_EQ(ours.code, 0) << ours.err;
  ASSERT_EQ(shipped.code, 0) << shipped.err;
  const auto a = nlohmann::json::parse(ours.out), b = nlohmann::json::parse(shipped.out);
  EXPECT_LT(MaxDifference(a["frames"], b["frames"]), 1e-9);
  EXPECT_LT(MaxDifference(a["keypoints"], b["keypoints"]), 1e-9);
  ::setenv("ROS_PACKAGE_PATH", ("/nonexistent:" + vendor.root.string()).c_str(), 1);
  const Output env = Wts(urdf + q);
  ::unsetenv("ROS_PACKAGE_PATH");
  ASSERT_EQ(env.code, 0) << env.err;
  EXPECT_LT(MaxDifference(nlohmann::json::parse(env.out)["frames"], a["frames"]), 1e-9);
  ExpectOneLineError(urdf + q, "package 'sawyer_description'");
  ExpectOneLineError(urdf + " --package-path " + (root / "none").string() + q, (root / "none").string());
  fs::remove_all(root);
}

}  // namespace
