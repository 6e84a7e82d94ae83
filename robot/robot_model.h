#pragma once
// A robot loaded from URDF with urdfdom. Model/Data split: RobotModel is built once and constant; RobotData
// is the per-thread workspace; algorithms are free functions (kinematics.h, ik.h).
// Nothing here is Sawyer-specific: joints, limits, key points, camera and tool frames all come from the URDF
// and RobotOptions.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "geometry/camera.h"
#include "geometry/mesh.h"
#include "geometry/transform.h"

namespace wts {

struct RobotData;

enum class JointType { Fixed, Revolute, Continuous, Prismatic };

// Collision shape of a link, placed in the link frame L at X_LS (its shape frame S). Cylinders and capsules
// are along the shape's local z. Convex: the convex hull of a URDF <mesh> (robot/mesh_shapes.h), in S with
// the URDF scale applied; it need not be centred on S's origin.
enum class ShapeType { Sphere, Cylinder, Capsule, Box, Convex };
struct LinkShape {
  ShapeType type = ShapeType::Sphere;
  // sphere: (r, 0, 0); cylinder, capsule: (r, length, 0); box: (x, y, z) full sizes; convex: the full sizes
  // of the hull's bounding box in S
  Vec3 size = Vec3::Zero();
  Isometry3 X_LS = Isometry3::Identity();
  // Convex only: the hull (closed, outward faces, vertices in S) and its face planes; shared by the copies of
  // the shape (it never changes). Null for the primitives.
  std::shared_ptr<const ConvexPart> hull;
};

struct RobotLink {
  std::string name;
  int parent_joint = -1;      // index into joints(); -1 for the root
  double mass = 0.0;          // kg
  Vec3 com_L = Vec3::Zero();  // centre of mass in L
  std::vector<LinkShape> shapes;
  bool moves = false;  // its pose depends on q
};

struct RobotJoint {
  std::string name;
  JointType type = JointType::Fixed;
  int parent_link = -1, child_link = -1;
  Isometry3 X_PJ = Isometry3::Identity();     // joint frame in the parent link frame (URDF <origin>)
  Vec3 axis_J = Vec3::UnitZ();                // unit axis in the joint frame
  double lower = 0, upper = 0, velocity = 0;  // rad (m), rad/s (m/s)
  int q_index = -1;                           // position in q; -1 for fixed joints
};

struct KeyPoint {
  std::string name;  // the link's name
  int link = -1;
  Vec3 p_L = Vec3::Zero();  // position in the link frame (the link's centre of mass by default)
};

// The gripper's dimensions as the scripted skills (sim/skill.h ScriptedSkillOptions) and the Bullet judges
// (sim/physics.h GripperGeometry) use them, in the tool frame T (z the approach, y the closing axis). A
// field not given keeps those options' defaults (the Robotiq 2F-85's).
struct GripperDescription {
  std::optional<double> max_opening;           // m: the stroke, the largest gap between the pads
  std::optional<Vec3> pad_size;                // m: one pad's extent along T x, y (thickness), z (height)
  std::optional<Eigen::Vector2d> finger_half;  // m: half the pad and finger extent along T x and along T z
  std::optional<Eigen::Vector2d> palm_half;    // m: half the gripper body's extent along T x and T y
  std::optional<double> palm_offset;           // m: from the body's front face to the tool centre point
  // Every given field finite and > 0 (palm_offset >= 0); else false, with `why` naming the field, e.g.
  // "palm_half[1]: expected a finite number > 0 (m)".
  bool IsValid(std::string* why) const;
};

struct RobotOptions {
  // Links whose centres of mass are the key points, in order. Empty = the default rule: the child link of
  // every actuated joint (q order) that has mass > 0, then the heaviest gripper link (see gripper_links) if
  // it has mass > 0. 8 for both shipped robots: right_l0..right_l6 + gripper_base (Sawyer), panda_link1..7 +
  // panda_hand (Panda). Massless links (fingers, frames) and lighter gripper attachments (the camera housing)
  // are not key points by default.
  std::vector<std::string> keypoint_links;
  // Also three key points that fix the gripper's pose, after the ones above: the tool frame's origin and,
  // with two finger links, each open fingertip (the tool point moved half the maximal opening along the
  // finger's outward direction), named "<tool frame>", "<finger link>_tip". The links' centres of mass leave
  // the roll about the approach axis out and the axis itself nearly so (docs/network.md "Robot key points").
  bool gripper_keypoints = false;
  std::string tool_frame = "tool_center_point";  // the grasp point between the fingertips
  std::string wrist_camera_frame = "wrist_camera_optical";
  // The head camera's optical frame when the robot carries it (a link; the camera is where the link is with
  // the robot at home); empty = the standard fixed mount over the base (wts::HeadCamera), which the shipped
  // robots use (their URDFs' head_camera_optical links reproduce it to 1e-6 m, for display).
  std::string head_camera_frame;
  // The cameras' fields of view and depth ranges (default: the D435's, geometry/camera.h).
  CameraModel wrist_camera_model, head_camera_model;
  GripperDescription gripper;
  std::vector<std::string> finger_links = {"left_finger", "right_finger"};  // moved by SetFingerOpening
  std::vector<std::string> gripper_links;  // links that make up the gripper (for "eef only" key points);
                                           // empty = the highest link reached from the tool frame's link
                                           // through fixed joints only (right_hand, panda_link8), and all
                                           // its descendants
  // Home configuration (nq values within the limits); empty = the limit midpoints. Shipped() fills it unless
  // given: Panda's named "ready" pose; for Sawyer a raised, retracted pose (tool 34 cm above the table),
  // deliberately not its "neutral" pose, which holds the hand among the obstacles on the table.
  Eigen::VectorXd home;
  // Extra link pairs never checked for self-collision (as an SRDF's disable_collisions): pairs whose
  // collision envelopes overlap in postures the real links cannot reach. Unknown names throw InputError.
  // Shipped("sawyer") adds {right_arm_base_link, right_l1}: l1's estimated 14 cm envelope dips into the base
  // cylinder at common shoulder angles, while the real shoulder sits on l0, above the base.
  std::vector<std::pair<std::string, std::string>> allowed_pairs;
  // Where <mesh filename="..."> collision meshes are found (robot/mesh_shapes.h). package://PKG/REST: in the
  // first of these directories, then of the ROS_PACKAGE_PATH environment variable's (colon separated), that
  // has a subdirectory PKG or is itself named PKG. file://PATH and plain paths: relative ones against
  // base_dir; empty base_dir = the URDF file's folder (FromUrdfFile) or the working directory
  // (FromUrdfString).
  std::vector<std::filesystem::path> package_paths;
  std::filesystem::path base_dir;
};

class RobotModel {
 public:
  // Throw InputError naming the file (or source) and element: malformed XML, unknown frame, no actuated
  // joints, a link with two parent joints or a cycle, a key point link that does not exist, bad limits, and
  // any number urdfdom would skip or accept but that is not finite and within bounds (collision sizes, mesh
  // scales, masses, inertias, origins, axes, limits), a collision that is not a sphere, cylinder, box or
  // mesh, and a collision mesh that cannot be found, read or hulled (robot/mesh_shapes.h). Each <mesh>
  // becomes one convex hull (ShapeType::Convex).
  static RobotModel FromUrdfFile(const std::filesystem::path& file, const RobotOptions& options = {});
  static RobotModel FromUrdfString(const std::string& xml, const std::string& source,
                                   const RobotOptions& options = {});
  // The URDF shipped in the repository (robot/models/<name>.urdf, compiled into the library):
  // "sawyer" (Sawyer + Robotiq 2F-85 + D435 head and wrist mounts) or "panda" (Franka Panda + hand + D435).
  static RobotModel Shipped(const std::string& name = "sawyer", const RobotOptions& options = {});
  static std::string ShippedUrdf(const std::string& name);

  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }
  int nq() const { return static_cast<int>(actuated_.size()); }
  const std::vector<RobotLink>& links() const { return links_; }
  const std::vector<RobotJoint>& joints() const { return joints_; }  // topological order (parents first)
  const std::vector<int>& actuated() const { return actuated_; }     // joint indices in q order
  const std::vector<KeyPoint>& keypoints() const { return keypoints_; }
  std::vector<KeyPoint> GripperKeypoints() const;  // the key points on gripper links (Table 3 "eef only")
  int LinkIndex(const std::string& name) const;    // throws InputError("<source>: no link named ...")
  int FindLink(const std::string& name) const;     // -1 if absent
  int ParentLink(int link) const;                  // -1 for the root
  int root_link() const { return root_; }
  int tool_link() const { return tool_; }
  const std::vector<int>& gripper_links() const { return gripper_links_; }  // see RobotOptions::gripper_links
  const std::vector<int>& finger_links() const { return finger_links_; }    // RobotOptions::finger_links
  int wrist_camera_link() const { return wrist_camera_; }  // -1: the robot has no wrist camera
  // wrist_camera_link(), or InputError "<source>: the robot has no wrist camera (RobotOptions::
  // wrist_camera_frame): give --robot-config with wrist_camera_frame" for a robot without one.
  int RequiredWristCamera() const;
  int head_camera_link() const { return head_camera_; }  // -1: the standard fixed mount
  const CameraModel& wrist_camera_model() const { return wrist_camera_model_; }
  const CameraModel& head_camera_model() const { return head_camera_model_; }
  const GripperDescription& gripper() const { return gripper_; }

  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  const Eigen::VectorXd& velocity_limits() const { return velocity_; }
  const std::vector<std::string>& joint_names() const { return joint_names_; }
  Eigen::VectorXd Home() const;  // RobotOptions::home, else the limit midpoints

  // Pose of the root link in the world (W); FK results are in W. Default identity.
  Isometry3 X_WB = Isometry3::Identity();

  // Actuated joints (indices into joints(), root first) whose motion moves `link`: the columns of its
  // Jacobian.
  const std::vector<int>& support_joints(int link) const { return support_[link]; }

  // Link pairs (i < j, both with collision shapes) never checked for self-collision: parent-child pairs,
  // pairs with no moving joint between them (rigidly connected), and pairs whose shapes touch (within 1 mm)
  // or overlap at q = home with the fingers open. Sorted.
  const std::vector<std::pair<int, int>>& allowed_collisions() const { return allowed_; }

  // Finger opening (gap between the pads, m): moves the collision shapes of the finger links along their
  // local y (each toward the other finger). Default: fully open (the URDF's pose). Throws InputError outside
  // [0, max_finger_opening()]. The finger links' shapes are only valid while no other thread reads them.
  double finger_opening() const { return finger_opening_; }
  void SetFingerOpening(double gap);
  double max_finger_opening() const { return max_opening_; }

  // A rigidly attached object (e.g. the held object of the place task): `shape` is added to `link`'s
  // collision shapes, and the pairs (link, t) for t in `touching` (the links it rests against: the gripper)
  // become allowed collisions. Throws InputError for a link out of range or a finger link (SetFingerOpening
  // owns their shapes), a shape size that is not positive and finite, or a convex shape without a hull of
  // finite vertices. Not thread-safe, like SetFingerOpening.
  void AttachShape(int link, const LinkShape& shape, const std::vector<int>& touching);

  // Throws InputError("expected 7 joint values, got 6") or naming a non-finite value.
  void CheckConfiguration(const Eigen::VectorXd& q) const;
  bool WithinLimits(const Eigen::VectorXd& q, double tolerance = 0.0) const;

 private:
  // Steps of FromUrdfString, in its order.
  void IndexJoints();
  void SetUpFingers(const std::vector<std::string>& finger_links, const RobotData& data);
  void AddGripperKeypoints(const RobotData& data);
  void FindAllowedCollisions(const std::vector<std::pair<std::string, std::string>>& extra,
                             const RobotData& data);

  std::string name_, source_;
  std::vector<RobotLink> links_;
  std::vector<RobotJoint> joints_;
  std::vector<int> actuated_;
  std::vector<KeyPoint> keypoints_;
  std::vector<std::string> joint_names_;
  std::vector<std::pair<int, int>> allowed_;
  std::vector<int> finger_links_;
  std::vector<int> gripper_links_;
  Eigen::VectorXd lower_, upper_, velocity_, home_;
  int root_ = -1, tool_ = -1, wrist_camera_ = -1, head_camera_ = -1;
  CameraModel wrist_camera_model_, head_camera_model_;
  GripperDescription gripper_;
  double finger_opening_ = 0.0, max_opening_ = 0.0;
  std::vector<std::vector<LinkShape>> finger_shapes_open_;  // finger shapes at the URDF pose
  std::vector<Vec3> finger_outward_L_;                      // per finger: unit direction away from the other
  std::vector<std::vector<int>> support_;                   // per link: actuated joints moving it
};

}  // namespace wts
