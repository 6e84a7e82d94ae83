// Robot description files (robot/robot_config.h): every field read, relative paths resolved against the
// file's folder, MoveIt SRDF disabled pairs added, and bad files one InputError line naming the file and key.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "core/error.h"
#include "core/file_io.h"
#include "robot/kinematics.h"
#include "robot/robot_config.h"
#include "robot/robot_source.h"
#include "robot/viewing.h"
#include "tests/expect_input_error.h"
#include "tests/test_folder.h"

namespace wts {
namespace {

namespace fs = std::filesystem;
using wts_test::ExpectInputErrorNaming;

class RobotConfigFile : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = wts_test::FreshTestFolder("wts_robot_config"); }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(RobotConfigFile, ReadsEveryFieldAndResolvesPathsAgainstItsFolder) {
  WriteFileAtomic(dir_ / "arm.srdf", R"(<?xml version="1.0"?>
<robot name="arm">
  <group name="arm"><chain base_link="base" tip_link="hand"/></group>
  <disable_collisions link1="base" link2="link2" reason="Never"/>
  <disable_collisions link1="link5" link2="hand" reason="Adjacent"/>
</robot>)");
  WriteFileAtomic(dir_ / "arm.yaml", R"(format: wts-robot-1
urdf: urdf/arm.urdf
tool_frame: tcp
wrist_camera_frame: null
head_camera_frame: head_optical
wrist_camera_fov_deg: [70, 42.5]
wrist_camera_depth_range: [0.1, 2]
head_camera_fov_deg: [90, 60]
gripper:
  max_opening: 0.08
  pad_size: [0.021, 0.009, 0.027]
  palm_offset: 0
finger_links: [finger_a, finger_b]
gripper_links: [hand, finger_a, finger_b]
keypoint_links: [link1, link2, hand]
home: [0, -1.5, 0.25]
allowed_collisions:
  - [link1, link3]
srdf: arm.srdf
package_paths: [meshes, /opt/robots]
)");
  const RobotConfig c = ReadRobotConfig(dir_ / "arm.yaml");
  EXPECT_EQ(c.urdf, dir_ / "urdf/arm.urdf");
  const RobotOptions& o = c.options;
  EXPECT_EQ(o.tool_frame, "tcp");
  EXPECT_EQ(o.wrist_camera_frame, "") << "null: no wrist camera";
  EXPECT_EQ(o.head_camera_frame, "head_optical");
  EXPECT_EQ(o.wrist_camera_model, (CameraModel{70, 42.5, 0.1, 2.0}));
  EXPECT_EQ(o.head_camera_model, (CameraModel{90, 60, 0.17, 3.0})) << "the range not given: the D435's";
  EXPECT_EQ(o.gripper.max_opening, 0.08);
  ASSERT_TRUE(o.gripper.pad_size.has_value());
  EXPECT_EQ(*o.gripper.pad_size, Vec3(0.021, 0.009, 0.027));
  EXPECT_EQ(o.gripper.palm_offset, 0.0);
  EXPECT_FALSE(o.gripper.palm_half.has_value()) << "not given: the skill's default";
  EXPECT_EQ(o.finger_links, (std::vector<std::string>{"finger_a", "finger_b"}));
  EXPECT_EQ(o.gripper_links.size(), 3u);
  EXPECT_EQ(o.keypoint_links, (std::vector<std::string>{"link1", "link2", "hand"}));
  ASSERT_EQ(o.home.size(), 3);
  EXPECT_EQ(o.home[1], -1.5);
  using Pair = std::pair<std::string, std::string>;
  EXPECT_EQ(o.allowed_pairs, (std::vector<Pair>{{"link1", "link3"}, {"base", "link2"}, {"link5", "hand"}}));
  ASSERT_EQ(o.package_paths.size(), 2u);
  EXPECT_EQ(o.package_paths[0], dir_ / "meshes");
  EXPECT_EQ(o.package_paths[1], fs::path("/opt/robots"));
}

TEST_F(RobotConfigFile, AbsentKeysAreTheDefaultToolFrameAndNoCamerasOrFingers) {
  const RobotConfig c = ParseRobotConfig("format: wts-robot-1\n", "min.yaml", dir_);
  const RobotOptions defaults;
  EXPECT_TRUE(c.urdf.empty());
  EXPECT_EQ(c.options.tool_frame, defaults.tool_frame);
  EXPECT_EQ(c.options.wrist_camera_frame, "") << "not listed: no wrist camera";
  EXPECT_EQ(c.options.head_camera_frame, "");
  EXPECT_TRUE(c.options.finger_links.empty());
  EXPECT_EQ(c.options.home.size(), 0);
}

TEST_F(RobotConfigFile, BadFilesAreOneLineNamingTheFileAndKey) {
  const std::string f = "format: wts-robot-1\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"tool_frame: tcp\n", "format"},
      {"format: wts-robot-2\n", "format"},
      {f + "tool_fram: tcp\n", "tool_fram"},
      {f + "tool_frame: [a, b]\n", "tool_frame"},
      {f + "tool_frame: ''\n", "tool_frame"},
      {f + "finger_links: left\n", "finger_links"},
      {f + "home: [0, .nan, 1]\n", "home[1]"},
      {f + "home: [0, x]\n", "home[1]"},
      {f + "home: []\n", "home"},
      {f + "allowed_collisions: [[a, b, c]]\n", "allowed_collisions[0]"},
      {f + "allowed_collisions: [[a, 3]]\n", "allowed_collisions[0][1]"},
      {f + "package_paths: here\n", "package_paths"},
      {f + "wrist_camera_fov_deg: [87]\n", "wrist_camera_fov_deg"},
      {f + "wrist_camera_fov_deg: [87, .nan]\n", "wrist_camera_fov_deg[1]"},
      {f + "wrist_camera_fov_deg: [187, 58]\n", "wrist_camera_fov_deg: fields of view"},
      {f + "head_camera_depth_range: [1, 0.5]\n", "head_camera_depth_range: depth range"},
      {f + "head_camera_depth_range: [-0.1, 0.5]\n", "head_camera_depth_range"},
      {f + "gripper: 0.08\n", "gripper: expected a mapping"},
      {f + "gripper: {max_opening: -1}\n", "gripper.max_opening"},
      {f + "gripper: {pad_size: [0.02, 0.01]}\n", "gripper.pad_size: expected 3"},
      {f + "gripper: {palm_half: [0.04, .inf]}\n", "gripper.palm_half[1]"},
      {f + "gripper: {fingers: 2}\n", "gripper.fingers: unknown key"},
      {"- a\n- b\n", "mapping"},
      {"format: [unclosed\n", "not YAML"},
  };
  for (const auto& c : cases)
    ExpectInputErrorNaming([&] { ParseRobotConfig(c.first, "bad.yaml", dir_); }, "bad.yaml", c.second);
  WriteFileAtomic(dir_ / "bad.srdf", "<robot><disable_collisions link1=\"a\"/></robot>");
  ExpectInputErrorNaming([&] { ParseRobotConfig(f + "srdf: bad.srdf\n", "bad.yaml", dir_); }, "bad.srdf",
                         "needs link1 and link2");
  WriteFileAtomic(dir_ / "not.srdf", "<robot><unclosed></robot>");
  ExpectInputErrorNaming([&] { ParseRobotConfig(f + "srdf: not.srdf\n", "bad.yaml", dir_); }, "not.srdf",
                         "not an SRDF");
  EXPECT_THROW(ParseRobotConfig(f + "srdf: missing.srdf\n", "bad.yaml", dir_), IoError);
  EXPECT_THROW(ReadRobotConfig(dir_ / "missing.yaml"), IoError);
}

}  // namespace
}  // namespace wts

namespace wts {
namespace {

// A two-joint arm without the default frame names: no tool_center_point, no cameras, no fingers.
constexpr const char* kArmUrdf = R"(<?xml version="1.0"?>
<robot name="arm2">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="l1">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.04" length="0.3"/></geometry></collision>
  </link>
  <link name="l2">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.03" length="0.2"/></geometry></collision>
  </link>
  <link name="flange"/>
  <link name="cam"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" velocity="1" effort="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" velocity="1" effort="1"/></joint>
  <joint name="f" type="fixed"><parent link="l2"/><child link="flange"/><origin xyz="0 0 0.2"/></joint>
  <joint name="c" type="fixed"><parent link="flange"/><child link="cam"/><origin xyz="0.05 0 0"/></joint>
</robot>)";

class DescribedRobot : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = wts_test::FreshTestFolder("wts_described_robot");
    fs::create_directories(dir_ / "urdf");
    WriteFileAtomic(dir_ / "urdf/arm2.urdf", kArmUrdf);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(DescribedRobot, TheShippedRobotsAreDescribedByTheirYaml) {
  const RobotModel sawyer = RobotModel::Shipped("sawyer");
  EXPECT_EQ(sawyer.Home(), (Eigen::VectorXd(7) << 0, -1.7, 0, 2.1, 0, 1.8, 3.3161).finished());
  const int base = sawyer.LinkIndex("right_arm_base_link"), l1 = sawyer.LinkIndex("right_l1");
  const auto& allowed = sawyer.allowed_collisions();
  EXPECT_TRUE(std::find(allowed.begin(), allowed.end(),
                        std::make_pair(std::min(base, l1), std::max(base, l1))) != allowed.end());
  EXPECT_EQ(sawyer.links()[sawyer.tool_link()].name, "tool_center_point");
  EXPECT_GE(sawyer.RequiredWristCamera(), 0);
  const RobotModel panda = RobotModel::Shipped("panda");
  EXPECT_EQ(panda.Home(), (Eigen::VectorXd(7) << 0, -0.785, 0, -2.356, 0, 1.571, 0.785).finished());
  EXPECT_EQ(panda.finger_links().size(), 2u);
  EXPECT_THROW(ShippedRobotConfig("ur5"), InputError);
}

TEST_F(DescribedRobot, AUrdfWithoutADescriptionGetsDerivedFramesAndNoCameras) {
  RobotSource source;
  source.urdf = (dir_ / "urdf/arm2.urdf").string();
  const RobotModel m = LoadRobot(source);
  EXPECT_EQ(m.nq(), 2);
  EXPECT_EQ(m.links()[m.tool_link()].name, "l2") << "the child link of the last actuated joint";
  EXPECT_EQ(m.wrist_camera_link(), -1);
  EXPECT_TRUE(m.finger_links().empty());
  ExpectInputErrorNaming([&] { m.RequiredWristCamera(); }, "arm2.urdf",
                         "give --robot-config with wrist_camera_frame");
}

// One check of a gripper's values, for a description file (BadFilesAreOneLine... above) and for options
// given in code alike.
TEST_F(DescribedRobot, TheGrippersValuesAreCheckedOnceForFilesAndOptions) {
  GripperDescription g;
  std::string why;
  EXPECT_TRUE(g.IsValid(&why)) << "nothing given: the skills' defaults";
  g.palm_offset = 0.0;
  EXPECT_TRUE(g.IsValid(&why)) << "the tool point may sit at the body's face";
  g.palm_half = Eigen::Vector2d(0.04, -0.01);
  EXPECT_FALSE(g.IsValid(&why));
  EXPECT_EQ(why, "palm_half[1]: expected a finite number > 0 (m)");
  g.palm_half.reset();
  g.max_opening = 0.0;
  EXPECT_FALSE(g.IsValid(&why));
  EXPECT_EQ(why, "max_opening: expected a finite number > 0 (m)");
  RobotOptions options;
  options.tool_frame = "flange";
  options.wrist_camera_frame = "cam";
  options.finger_links.clear();
  EXPECT_NO_THROW(RobotModel::FromUrdfString(kArmUrdf, "arm2.urdf", options));
  options.gripper.pad_size = Vec3(0.02, std::nan(""), 0.03);
  ExpectInputErrorNaming([&] { RobotModel::FromUrdfString(kArmUrdf, "arm2.urdf", options); }, "arm2.urdf",
                         "RobotOptions::gripper.pad_size[1]: expected a finite number > 0 (m)");
}

TEST_F(DescribedRobot, ADescriptionNamesTheUrdfAndItsFrames) {
  WriteFileAtomic(dir_ / "arm2.yaml", R"(format: wts-robot-1
urdf: urdf/arm2.urdf
tool_frame: flange
wrist_camera_frame: cam
home: [0.5, -0.25]
)");
  RobotSource source;
  source.config = (dir_ / "arm2.yaml").string();
  const RobotModel m = LoadRobot(source);
  EXPECT_EQ(m.links()[m.tool_link()].name, "flange");
  EXPECT_EQ(m.links()[m.RequiredWristCamera()].name, "cam");
  EXPECT_EQ(m.Home(), Eigen::Vector2d(0.5, -0.25));
  // --urdf overrides the description's urdf; a frame the URDF lacks is one line naming it.
  WriteFileAtomic(dir_ / "bad.yaml", "format: wts-robot-1\ntool_frame: gripper_tip\nfinger_links: []\n");
  source.config = (dir_ / "bad.yaml").string();
  source.urdf = (dir_ / "urdf/arm2.urdf").string();
  ExpectInputErrorNaming([&] { LoadRobot(source); }, "arm2.urdf", "gripper_tip");
}

// The description's cameras are the ones the robot sees with: the wrist camera's field of view and depth
// range where the wrist camera renders and where the viewing rule projects the target; a head camera on a
// link is at that link with the robot at home, one not on a link on the standard mount.
TEST_F(DescribedRobot, TheDescribedCamerasAreTheOnesTheRobotSeesWith) {
  WriteFileAtomic(dir_ / "arm2.yaml", R"(format: wts-robot-1
urdf: urdf/arm2.urdf
tool_frame: flange
wrist_camera_frame: cam
wrist_camera_fov_deg: [60, 40]
wrist_camera_depth_range: [0.1, 1.5]
head_camera_frame: flange
head_camera_fov_deg: [70, 50]
home: [0.5, -0.25]
)");
  RobotSource source;
  source.config = (dir_ / "arm2.yaml").string();
  const RobotModel m = LoadRobot(source);
  RobotData data(m);
  ForwardKinematics(m, &data, m.Home());
  const DepthCamera wrist = RobotWristCamera(m, data, 640, 480);
  EXPECT_NEAR(wrist.K.fx, 320.0 / std::tan(30.0 * M_PI / 180.0), 1e-9);
  EXPECT_NEAR(wrist.K.fy, 240.0 / std::tan(20.0 * M_PI / 180.0), 1e-9);
  EXPECT_EQ(wrist.min_depth, 0.1);
  EXPECT_EQ(wrist.max_depth, 1.5);
  EXPECT_TRUE(wrist.X_WC.isApprox(data.X_WL[m.LinkIndex("cam")], 1e-12));
  const DepthCamera head = RobotHeadCamera(m, 320, 240);
  EXPECT_TRUE(head.X_WC.isApprox(data.X_WL[m.LinkIndex("flange")], 1e-12)) << "on its link, at home";
  EXPECT_NEAR(head.K.fx, 160.0 / std::tan(35.0 * M_PI / 180.0), 1e-9);
  EXPECT_EQ(head.min_depth, 0.17) << "the D435's, not given";

  // A target 35 degrees off the wrist camera's axis: in the D435's 87 degree image, outside this one's 60.
  const Vec3 off_axis = wrist.X_WC * Vec3(std::tan(35.0 * M_PI / 180.0) * 0.4, 0, 0.4);
  const std::vector<Eigen::Vector3f> target = {off_axis.cast<float>()};
  ViewingOptions viewing;
  EXPECT_EQ(EvaluateView(m, data, target, viewing).in_image, 0.0);
  RobotSource d435 = source;
  WriteFileAtomic(dir_ / "d435.yaml",
                  "format: wts-robot-1\nurdf: urdf/arm2.urdf\ntool_frame: flange\n"
                  "wrist_camera_frame: cam\nhome: [0.5, -0.25]\n");
  d435.config = (dir_ / "d435.yaml").string();
  const RobotModel wide = LoadRobot(d435);
  EXPECT_EQ(EvaluateView(wide, data, target, viewing).in_image, 1.0);
}

}  // namespace
}  // namespace wts
