// RobotModel: loading the shipped URDFs, errors at the boundary, key points, frames, fingers and the
// allowed self-collision pairs.
#include "robot/robot_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "core/error.h"
#include "geometry/camera.h"
#include "geometry/scene.h"
#include "robot/kinematics.h"

namespace wts {
namespace {

// A two-link URDF whose single joint is `joint_xml` (type, limits) for small boundary tests.
std::string TinyUrdf(const std::string& joint_attributes, const std::string& joint_body) {
  return "<robot name='tiny'><link name='a'/><link name='b'><inertial><mass value='1'/>"
         "<inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='1'/></inertial></link>"
         "<joint name='j' " +
         joint_attributes + "><parent link='a'/><child link='b'/>" + joint_body + "</joint></robot>";
}
const char* kRevoluteBody = "<axis xyz='0 0 1'/><limit lower='-1' upper='1' velocity='1' effort='1'/>";

RobotOptions BareOptions() {  // no tool, cameras or fingers: for the tiny URDFs
  RobotOptions options;
  options.tool_frame.clear();
  options.wrist_camera_frame.clear();
  options.head_camera_frame.clear();
  options.finger_links.clear();
  return options;
}

// Expects an InputError whose one-line message contains every string in `parts`.
template <typename F>
void ExpectInputError(F&& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    for (const std::string& part : parts)
      EXPECT_NE(what.find(part), std::string::npos) << what << " lacks " << part;
  }
}

std::vector<std::string> KeypointNames(const RobotModel& model) {
  std::vector<std::string> names;
  for (const KeyPoint& k : model.keypoints()) names.push_back(k.name);
  return names;
}

TEST(RobotModelTest, LoadsSawyer) {
  const RobotModel model = RobotModel::Shipped("sawyer");
  EXPECT_EQ(model.name(), "sawyer");
  ASSERT_EQ(model.nq(), 7);
  EXPECT_EQ(model.joint_names(), (std::vector<std::string>{"right_j0", "right_j1", "right_j2", "right_j3",
                                                           "right_j4", "right_j5", "right_j6"}));
  EXPECT_EQ(KeypointNames(model),
            (std::vector<std::string>{"right_l0", "right_l1", "right_l2", "right_l3", "right_l4", "right_l5",
                                      "right_l6", "gripper_base"}));
  EXPECT_EQ(model.links()[model.root_link()].name, "right_arm_base_link");
  EXPECT_EQ(model.links()[model.tool_link()].name, "tool_center_point");
  EXPECT_EQ(model.links()[model.wrist_camera_link()].name, "wrist_camera_optical");
  EXPECT_EQ(model.head_camera_link(), -1) << "the standard fixed mount";
  EXPECT_GE(model.FindLink("head_camera_optical"), 0) << "shown by the URDF";
  EXPECT_DOUBLE_EQ(model.lower()[1], -3.8095);
  EXPECT_DOUBLE_EQ(model.upper()[6], 4.7124);
  EXPECT_DOUBLE_EQ(model.velocity_limits()[4], 3.485);
  EXPECT_TRUE(model.Home().isApprox((Eigen::VectorXd(7) << 0, -1.7, 0, 2.1, 0, 1.8, 3.3161).finished()));
  // The head moves with right_j0 (it sits on right_l0) but is not a key point.
  EXPECT_TRUE(model.links()[model.LinkIndex("head")].moves);
  EXPECT_FALSE(model.links()[model.LinkIndex("pedestal")].moves);
  const std::vector<KeyPoint> eef = model.GripperKeypoints();
  ASSERT_EQ(eef.size(), 1u);
  EXPECT_EQ(eef[0].name, "gripper_base");
  EXPECT_TRUE(eef[0].p_L.isApprox(Vec3(0, 0, 0.05)));
}

TEST(RobotModelTest, LoadsPanda) {
  const RobotModel model = RobotModel::Shipped("panda");
  ASSERT_EQ(model.nq(), 7);
  EXPECT_EQ(model.joint_names().front(), "panda_joint1");
  EXPECT_EQ(KeypointNames(model),
            (std::vector<std::string>{"panda_link1", "panda_link2", "panda_link3", "panda_link4",
                                      "panda_link5", "panda_link6", "panda_link7", "panda_hand"}));
  EXPECT_DOUBLE_EQ(model.lower()[3], -3.0718);
  EXPECT_DOUBLE_EQ(model.upper()[5], 3.7525);
  EXPECT_DOUBLE_EQ(model.velocity_limits()[6], 2.61);
  EXPECT_TRUE(model.WithinLimits(model.Home()));
  EXPECT_NEAR(model.max_finger_opening(), 0.08, 1e-12);
}

TEST(RobotModelTest, ShippedNamesAndUnknown) {
  EXPECT_NE(RobotModel::ShippedUrdf("sawyer").find("<robot name=\"sawyer\">"), std::string::npos);
  ExpectInputError([] { RobotModel::Shipped("ur5"); }, {"'ur5'", "sawyer", "panda"});
}

TEST(RobotModelTest, MalformedUrdf) {
  ExpectInputError([] { RobotModel::FromUrdfString("<robot name='x'><link name='a'>", "bad.urdf"); },
                   {"bad.urdf", "malformed URDF"});
  ExpectInputError([] { RobotModel::FromUrdfString("not xml at all", "junk.urdf"); },
                   {"junk.urdf", "malformed URDF"});
  // A truncated UTF-8 sequence at the end made TinyXML read past the text (found by fuzz_urdf); a NUL byte
  // would hide the rest of the file from it.
  const std::string sawyer = RobotModel::ShippedUrdf("sawyer");
  ExpectInputError([&] { RobotModel::FromUrdfString(sawyer + "\xde\xde", "cut.urdf"); },
                   {"cut.urdf", "byte " + std::to_string(sawyer.size()), "not UTF-8"});
  ExpectInputError(
      [&] { RobotModel::FromUrdfString(std::string("<robot name='x'>\0</robot>", 26), "nul.urdf"); },
      {"nul.urdf", "byte 16", "NUL"});
}

TEST(RobotModelTest, JointWithMissingLink) {
  const std::string xml =
      "<robot name='t'><link name='a'/><joint name='elbow' type='revolute'><parent link='a'/>"
      "<child link='ghost'/><axis xyz='0 0 1'/>"
      "<limit lower='-1' upper='1' velocity='1' effort='1'/></joint></robot>";
  ExpectInputError([&] { RobotModel::FromUrdfString(xml, "ghost.urdf", BareOptions()); },
                   {"ghost.urdf", "ghost"});
}

TEST(RobotModelTest, NoActuatedJoints) {
  ExpectInputError(
      [] { RobotModel::FromUrdfString(TinyUrdf("type='fixed'", ""), "fixed.urdf", BareOptions()); },
      {"fixed.urdf", "no actuated joints"});
}

TEST(RobotModelTest, BadLimits) {
  const std::string body = "<axis xyz='0 0 1'/><limit lower='1' upper='-1' velocity='1' effort='1'/>";
  ExpectInputError(
      [&] { RobotModel::FromUrdfString(TinyUrdf("type='revolute'", body), "lim.urdf", BareOptions()); },
      {"lim.urdf", "'j'", "limits"});
}

// The default key point rule without a gripper: the child of each actuated joint that has mass.
TEST(RobotModelTest, DefaultKeypointsWithoutGripper) {
  const RobotModel model =
      RobotModel::FromUrdfString(TinyUrdf("type='revolute'", kRevoluteBody), "r.urdf", BareOptions());
  ASSERT_EQ(model.nq(), 1);
  EXPECT_EQ(KeypointNames(model), std::vector<std::string>{"b"});
  EXPECT_EQ(model.tool_link(), -1);
  EXPECT_DOUBLE_EQ(model.max_finger_opening(), 0.0);
  EXPECT_TRUE(model.GripperKeypoints().empty());
}

TEST(RobotModelTest, ContinuousJointGetsTwoTurns) {
  const std::string body = "<axis xyz='0 0 1'/><limit velocity='2' effort='1'/>";
  const RobotModel model =
      RobotModel::FromUrdfString(TinyUrdf("type='continuous'", body), "c.urdf", BareOptions());
  ASSERT_EQ(model.nq(), 1);
  EXPECT_DOUBLE_EQ(model.lower()[0], -2 * M_PI);
  EXPECT_DOUBLE_EQ(model.upper()[0], 2 * M_PI);
  EXPECT_DOUBLE_EQ(model.Home()[0], 0.0);
}

// The gripper-pose key points: appended after the 8 links' ones, the tool point and the two open fingertips,
// which sit symmetrically about the tool point, max_opening apart, and follow the gripper's roll.
TEST(RobotModelTest, GripperKeypointsFixTheGrippersPose) {
  for (const char* name : {"sawyer", "panda"}) {
    RobotOptions options;
    options.gripper_keypoints = true;
    const RobotModel plain = RobotModel::Shipped(name), model = RobotModel::Shipped(name, options);
    ASSERT_EQ(model.keypoints().size(), plain.keypoints().size() + 3) << name;
    for (size_t k = 0; k < plain.keypoints().size(); ++k)
      EXPECT_EQ(model.keypoints()[k].name, plain.keypoints()[k].name);
    const std::vector<KeyPoint>& kp = model.keypoints();
    const size_t t = plain.keypoints().size();
    EXPECT_EQ(kp[t].name, "tool_center_point");
    EXPECT_EQ(kp[t + 1].name, model.links()[model.finger_links()[0]].name + "_tip");
    EXPECT_EQ(kp[t + 2].name, model.links()[model.finger_links()[1]].name + "_tip");
    EXPECT_EQ(model.GripperKeypoints().size(), plain.GripperKeypoints().size() + 3) << name;
    RobotData data(model);
    Eigen::VectorXd q = model.Home();
    for (const double roll : {0.0, 0.7}) {
      q[model.nq() - 1] = model.Home()[model.nq() - 1] + roll;
      ForwardKinematics(model, &data, q);
      const Vec3 tool = data.X_WL[model.tool_link()].translation();
      const Vec3 a = data.keypoints_W.col(static_cast<Eigen::Index>(t + 1)),
                 b = data.keypoints_W.col(static_cast<Eigen::Index>(t + 2));
      EXPECT_LT((Vec3(data.keypoints_W.col(static_cast<Eigen::Index>(t))) - tool).norm(), 1e-12) << name;
      EXPECT_LT((0.5 * (a + b) - tool).norm(), 1e-9) << name;
      EXPECT_NEAR((a - b).norm(), model.max_finger_opening(), 1e-9) << name;
      // The fingertips lie across the approach axis (the tool frame's z).
      EXPECT_NEAR((a - b).dot(data.X_WL[model.tool_link()].linear().col(2)), 0.0, 1e-9) << name;
    }
    // Turning the last joint turns the line between the fingertips.
    q = model.Home();
    ForwardKinematics(model, &data, q);
    const Vec3 d0 = data.keypoints_W.col(static_cast<Eigen::Index>(t + 1)) -
                    data.keypoints_W.col(static_cast<Eigen::Index>(t + 2));
    q[model.nq() - 1] += 0.7;
    ForwardKinematics(model, &data, q);
    const Vec3 d1 = data.keypoints_W.col(static_cast<Eigen::Index>(t + 1)) -
                    data.keypoints_W.col(static_cast<Eigen::Index>(t + 2));
    EXPECT_NEAR(std::acos(std::clamp(d0.normalized().dot(d1.normalized()), -1.0, 1.0)), 0.7, 1e-6) << name;
  }
}

TEST(RobotModelTest, UnknownFramesAndKeypointLinks) {
  RobotOptions options;
  options.tool_frame = "no_such_tool";
  ExpectInputError([&] { RobotModel::Shipped("sawyer", options); },
                   {"sawyer.urdf", "'no_such_tool'", "tool_frame"});
  options = {};
  options.keypoint_links = {"right_l0", "right_l9"};
  ExpectInputError([&] { RobotModel::Shipped("sawyer", options); }, {"'right_l9'", "keypoint_links"});
  options = {};
  options.keypoint_links = {"right_l6", "right_hand"};
  EXPECT_EQ(RobotModel::Shipped("sawyer", options).keypoints().size(), 2u);
  const RobotModel model = RobotModel::Shipped("sawyer");
  ExpectInputError([&] { model.LinkIndex("nope"); }, {"sawyer.urdf", "'nope'"});
  EXPECT_EQ(model.FindLink("nope"), -1);
}

TEST(RobotModelTest, BadConfiguration) {
  const RobotModel model = RobotModel::Shipped("sawyer");
  try {
    model.CheckConfiguration(Eigen::VectorXd::Zero(6));
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "expected 7 joint values, got 6");
  }
  Eigen::VectorXd q = model.Home();
  q[3] = std::nan("");
  ExpectInputError([&] { model.CheckConfiguration(q); }, {"right_j3", "not finite"});
  EXPECT_NO_THROW(model.CheckConfiguration(model.Home()));
  EXPECT_FALSE(model.WithinLimits(Eigen::VectorXd::Zero(6)));
  q = model.Home();
  q[0] = 3.1;
  EXPECT_FALSE(model.WithinLimits(q));
  EXPECT_TRUE(model.WithinLimits(q, 0.1));
  RobotOptions options;
  options.home = Eigen::VectorXd::Zero(3);
  ExpectInputError([&] { RobotModel::Shipped("sawyer", options); }, {"home", "expected 7"});
}

// Inner faces of the two finger links' shapes along the gripper y axis, from FK at home.
double PadGap(const RobotModel& model) {
  RobotData data(model);
  ForwardKinematics(model, &data, model.Home());
  const int left = model.LinkIndex("left_finger"), right = model.LinkIndex("right_finger");
  const Isometry3 X_LR = data.X_WL[left].inverse() * data.X_WL[right];
  double inner_left = 1e9, inner_right = -1e9;  // in the left finger frame, whose +y points outward
  for (const LinkShape& s : model.links()[left].shapes) {
    if (s.type == ShapeType::Box)
      inner_left = std::min(inner_left, s.X_LS.translation().y() - 0.5 * s.size.y());
  }
  for (const LinkShape& s : model.links()[right].shapes) {
    if (s.type == ShapeType::Box)
      inner_right = std::max(inner_right, (X_LR * s.X_LS.translation()).y() + 0.5 * s.size.y());
  }
  return inner_left - inner_right;
}

TEST(RobotModelTest, FingerOpening) {
  for (const char* name : {"sawyer", "panda"}) {
    RobotModel model = RobotModel::Shipped(name);
    const double open = std::string(name) == "sawyer" ? 0.086 : 0.08;
    EXPECT_NEAR(model.max_finger_opening(), open, 1e-9) << name;
    EXPECT_NEAR(model.finger_opening(), open, 1e-12) << name;
    EXPECT_NEAR(PadGap(model), open, 1e-9) << name;
    model.SetFingerOpening(0.03);
    EXPECT_NEAR(model.finger_opening(), 0.03, 1e-12);
    EXPECT_NEAR(PadGap(model), 0.03, 1e-9) << name;
    model.SetFingerOpening(0.0);
    EXPECT_NEAR(PadGap(model), 0.0, 1e-9) << name;
    ExpectInputError([&] { model.SetFingerOpening(open + 0.01); }, {"finger opening"});
    ExpectInputError([&] { model.SetFingerOpening(-0.001); }, {"finger opening"});
  }
}

bool Allowed(const RobotModel& model, const std::string& a, const std::string& b) {
  const int i = model.LinkIndex(a), j = model.LinkIndex(b);
  const std::pair<int, int> pair(std::min(i, j), std::max(i, j));
  const auto& allowed = model.allowed_collisions();
  return std::find(allowed.begin(), allowed.end(), pair) != allowed.end();
}

TEST(RobotModelTest, AllowedCollisionPairs) {
  const RobotModel model = RobotModel::Shipped("sawyer");
  const auto& allowed = model.allowed_collisions();
  EXPECT_TRUE(std::is_sorted(allowed.begin(), allowed.end()));
  for (const auto& [i, j] : allowed) {
    EXPECT_LT(i, j);
    EXPECT_FALSE(model.links()[i].shapes.empty());
    EXPECT_FALSE(model.links()[j].shapes.empty());
  }
  EXPECT_TRUE(Allowed(model, "right_l0", "right_l1"));             // parent-child
  EXPECT_TRUE(Allowed(model, "right_l0", "head"));                 // parent-child through the fixed head_pan
  EXPECT_TRUE(Allowed(model, "right_arm_base_link", "pedestal"));  // rigid
  EXPECT_TRUE(Allowed(model, "right_l6", "gripper_base"));         // rigid (through right_hand)
  EXPECT_TRUE(Allowed(model, "left_finger", "right_finger"));      // rigid
  EXPECT_TRUE(Allowed(model, "gripper_base", "wrist_camera"));     // rigid
  EXPECT_FALSE(Allowed(model, "pedestal", "right_l4"));
  EXPECT_FALSE(Allowed(model, "right_l0", "gripper_base"));
  EXPECT_FALSE(Allowed(model, "head", "right_l5"));
}

// The URDF's head camera link reproduces wts::HeadCamera() when the base sits at RobotBasePose(), and the
// shipped robots observe from exactly that mount.
TEST(RobotModelTest, HeadCameraMountMatchesHeadCamera) {
  for (const char* name : {"sawyer", "panda"}) {
    RobotModel model = RobotModel::Shipped(name);
    model.X_WB = RobotBasePose();
    RobotData data(model);
    ForwardKinematics(model, &data, model.Home());
    const Isometry3 X_WC = data.X_WL[model.LinkIndex("head_camera_optical")];
    const Isometry3 expected = HeadCamera().X_WC;
    EXPECT_LT((X_WC.matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-6) << name << "\n"
                                                                               << X_WC.matrix();
    const DepthCamera head = RobotHeadCamera(model, 424, 240);
    EXPECT_EQ(head.X_WC.matrix(), HeadCamera(424, 240).X_WC.matrix()) << name;
    EXPECT_EQ(head.K.fx, HeadCamera(424, 240).K.fx) << name;
  }
}

// The wrist camera looks along the approach direction, tilted toward the gripper axis, crossing it ~0.3 m
// out.
TEST(RobotModelTest, WristCameraCrossesGripperAxis) {
  for (const char* name : {"sawyer", "panda"}) {
    const RobotModel model = RobotModel::Shipped(name);
    RobotData data(model);
    ForwardKinematics(model, &data, model.Home());
    const Isometry3 X_TC = data.X_WL[model.tool_link()].inverse() * data.X_WL[model.wrist_camera_link()];
    const Vec3 z = X_TC.linear().col(2), o = X_TC.translation();
    EXPECT_GT(z.z(), std::cos(20 * M_PI / 180)) << name;
    const double t = -o.x() / z.x();  // where the optical axis crosses the tool's x = 0 plane
    EXPECT_NEAR(o.y() + t * z.y(), 0.0, 1e-9) << name;
    const Isometry3 X_FT =
        data.X_WL[model.FindLink(std::string(name) == "sawyer" ? "right_hand" : "panda_link8")].inverse() *
        data.X_WL[model.tool_link()];
    EXPECT_NEAR(X_FT.translation().z() + o.z() + t * z.z(), 0.30, 1e-6) << name;
  }
}

// ---- strict reading: the shipped Sawyer URDF with one attribute spoiled --------------------------------

// The shipped Sawyer URDF with the first `from` after `anchor` replaced by `to`.
std::string SawyerWith(const std::string& anchor, const std::string& from, const std::string& to) {
  std::string xml = RobotModel::ShippedUrdf("sawyer");
  const size_t a = xml.find(anchor);
  const size_t at = a == std::string::npos ? a : xml.find(from, a);
  if (at == std::string::npos) {
    ADD_FAILURE() << "no " << from << " after " << anchor;
    return xml;
  }
  return xml.replace(at, from.size(), to);
}

void ExpectSawyerRefused(const std::string& xml, std::initializer_list<std::string> parts) {
  ExpectInputError([&] { RobotModel::FromUrdfString(xml, "spoiled.urdf"); }, parts);
}

TEST(RobotModelTest, RefusesBadCollisionSizes) {
  const std::string l4 = "<link name=\"right_l4\">", sphere = "<sphere radius=\"0.06\"/>";
  for (const std::string radius : {"nan", "abc", "0.06 junk", "1e999", "inf", "-0.06", "0", "1e3", ""}) {
    ExpectSawyerRefused(SawyerWith(l4, sphere, "<sphere radius=\"" + radius + "\"/>"),
                        {"spoiled.urdf", "link 'right_l4'", "collision sphere radius '" + radius + "'",
                         "positive finite number"});
  }
  ExpectSawyerRefused(SawyerWith(l4, sphere, "<sphere/>"),
                      {"link 'right_l4'", "collision sphere has no radius"});
  const std::string hand = "<link name=\"right_hand\">", cylinder = "length=\"0.03\"";
  ExpectSawyerRefused(SawyerWith(hand, cylinder, "length=\"nan\""),
                      {"link 'right_hand'", "collision cylinder length 'nan'"});
  ExpectSawyerRefused(SawyerWith(hand, "radius=\"0.035\"", "radius=\"0x1p3\""),
                      {"link 'right_hand'", "collision cylinder radius '0x1p3'"});
  const std::string gripper = "<link name=\"gripper_base\">", box = "size=\"0.075 0.0848 0.093\"";
  ExpectSawyerRefused(SawyerWith(gripper, box, "size=\"0.075 0.0848\""),
                      {"link 'gripper_base'", "collision box size '0.075 0.0848'", "3 numbers"});
  ExpectSawyerRefused(SawyerWith(gripper, box, "size=\"0.075 nan 0.093\""),
                      {"link 'gripper_base'", "collision box size"});
  ExpectSawyerRefused(SawyerWith(l4, sphere, "<capsule radius=\"0.06\" length=\"0.1\"/>"),
                      {"link 'right_l4'", "<capsule> is not supported"});
  ExpectSawyerRefused(SawyerWith(l4, "xyz=\"0 0.01 0.26\"", "xyz=\"0 nan 0.26\""),
                      {"link 'right_l4'", "collision origin xyz '0 nan 0.26'"});
}

TEST(RobotModelTest, RefusesBadInertials) {
  const std::string l4 = "<link name=\"right_l4\">";
  for (const std::string mass : {"nan", "abc", "-1", "inf"}) {
    ExpectSawyerRefused(SawyerWith(l4, "<mass value=\"1.1136\"/>", "<mass value=\"" + mass + "\"/>"),
                        {"spoiled.urdf", "link 'right_l4'", "inertial mass value '" + mass + "'"});
  }
  ExpectSawyerRefused(SawyerWith(l4, "ixx=\"0.013557\"", "ixx=\"nan\""),
                      {"link 'right_l4'", "inertia ixx 'nan'"});
  ExpectSawyerRefused(SawyerWith(l4, "ixx=\"0.013557\" ", ""), {"link 'right_l4'", "inertia has no ixx"});
  ExpectSawyerRefused(SawyerWith(l4, "xyz=\"-0.0018844 0.0069001 0.1341\"", "xyz=\"1e300 0 0\""),
                      {"link 'right_l4'", "inertial origin xyz '1e300 0 0'"});
}

TEST(RobotModelTest, RefusesBadJointNumbers) {
  const std::string j4 = "<joint name=\"right_j4\"";
  for (const std::string axis : {"1e308 0 0", "1e-9 0 0", "0 0 0", "nan 0 1", "0 0 1 0"}) {
    ExpectSawyerRefused(SawyerWith(j4, "<axis xyz=\"0 0 1\"/>", "<axis xyz=\"" + axis + "\"/>"),
                        {"spoiled.urdf", "joint 'right_j4'", "axis xyz '" + axis + "'"});
  }
  ExpectSawyerRefused(SawyerWith(j4, "rpy=\"1.5707963267948966 0 0\"", "rpy=\"inf 0 0\""),
                      {"joint 'right_j4'", "joint origin rpy 'inf 0 0'"});
  ExpectSawyerRefused(SawyerWith(j4, "lower=\"-2.9761\"", "lower=\"-inf\""),
                      {"joint 'right_j4'", "limit lower"});
  ExpectSawyerRefused(SawyerWith(j4, "velocity=\"3.485\"", "velocity=\"-1\""),
                      {"joint 'right_j4'", "limit velocity '-1'"});
  ExpectSawyerRefused(SawyerWith(j4, "lower=\"-2.9761\"", "lower=\"3\""), {"joint 'right_j4'", "limits"});
}

TEST(RobotModelTest, RefusesALinkWithTwoParentsAndCycles) {
  const std::string extra =
      "<joint name=\"extra\" type=\"fixed\"><parent link=\"right_l0\"/><child link=\"right_l4\"/></joint>";
  ExpectSawyerRefused(SawyerWith("</robot>", "</robot>", extra + "</robot>"),
                      {"spoiled.urdf", "link 'right_l4'", "'right_j4'", "'extra'"});
  // A cycle apart from the tree: urdfdom would keep the tree and drop the cycle's links.
  const std::string cycle =
      "<link name=\"p\"/><link name=\"q\"/>"
      "<joint name=\"pq\" type=\"fixed\"><parent link=\"p\"/><child link=\"q\"/></joint>"
      "<joint name=\"qp\" type=\"fixed\"><parent link=\"q\"/><child link=\"p\"/></joint>";
  ExpectSawyerRefused(SawyerWith("</robot>", "</robot>", cycle + "</robot>"),
                      {"spoiled.urdf", "cycle", "own ancestor"});
}

TEST(RobotModelTest, FileWithBadRadiusNamesTheFile) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("wts_robot_model_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "robot.urdf";
  std::ofstream(file) << SawyerWith("<link name=\"right_l4\">", "radius=\"0.06\"", "radius=\"abc\"");
  ExpectInputError([&] { RobotModel::FromUrdfFile(file); },
                   {file.string(), "link 'right_l4'", "collision sphere radius 'abc'"});
  std::filesystem::remove_all(dir);
}

TEST(RobotModel, AttachShapeAddsTheShapeAndAllowsItsContacts) {
  RobotModel model = RobotModel::Shipped("sawyer");
  const int tool = model.tool_link();
  const size_t before = model.links()[tool].shapes.size();
  LinkShape box;
  box.type = ShapeType::Box;
  box.size = Vec3(0.05, 0.05, 0.08);
  const int finger = model.finger_links().front();
  model.AttachShape(tool, box, {finger, tool});
  EXPECT_EQ(model.links()[tool].shapes.size(), before + 1);
  const auto& allowed = model.allowed_collisions();
  EXPECT_TRUE(std::is_sorted(allowed.begin(), allowed.end()));
  EXPECT_TRUE(std::binary_search(allowed.begin(), allowed.end(),
                                 std::make_pair(std::min(tool, finger), std::max(tool, finger))));
  EXPECT_EQ(std::count(allowed.begin(), allowed.end(), std::make_pair(tool, tool)), 0);
  const size_t n_allowed = allowed.size();
  model.AttachShape(tool, box, {finger});  // the pair is not added twice
  EXPECT_EQ(model.allowed_collisions().size(), n_allowed);

  EXPECT_THROW(model.AttachShape(-1, box, {}), InputError);
  EXPECT_THROW(model.AttachShape(static_cast<int>(model.links().size()), box, {}), InputError);
  EXPECT_THROW(model.AttachShape(finger, box, {}), InputError);  // SetFingerOpening owns the finger shapes
  EXPECT_THROW(model.AttachShape(tool, box, {9999}), InputError);
  LinkShape flat = box;
  flat.size.z() = 0.0;
  EXPECT_THROW(model.AttachShape(tool, flat, {}), InputError);
  flat.size.z() = std::nan("");
  EXPECT_THROW(model.AttachShape(tool, flat, {}), InputError);
  LinkShape sphere;  // a sphere uses only size.x
  sphere.size = Vec3(0.02, 0, 0);
  EXPECT_NO_THROW(model.AttachShape(tool, sphere, {}));
}

}  // namespace
}  // namespace wts
