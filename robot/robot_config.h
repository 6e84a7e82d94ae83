#pragma once
// A robot description file: what a URDF does not say about a robot and wts needs (the tool frame, the
// cameras' frames, the gripper's finger and hand links, the key point links, the home configuration, link
// pairs never checked for self-collision), in YAML (or JSON, which YAML reads), beside the URDF. The shipped
// Sawyer and Panda are described by robot/models/<name>.yaml in the same way. Format "wts-robot-1":
//
//   format: wts-robot-1
//   urdf: sawyer.urdf                  optional: the URDF, relative to this file (--urdf overrides it)
//   tool_frame: tool_center_point      the grasp point between the fingertips (a URDF link; this default)
//   wrist_camera_frame: wrist_camera_optical    optional: the wrist camera's optical frame (a link)
//   head_camera_frame: head_camera_optical      optional: the head camera's optical frame, when the robot
//                                      carries it (default: the standard fixed mount, wts::HeadCamera)
//   wrist_camera_fov_deg: [87, 58]     optional: full horizontal, vertical fields of view (default: D435)
//   wrist_camera_depth_range: [0.17, 3.0]       optional: metres the camera returns depth in (default: D435)
//   head_camera_fov_deg, head_camera_depth_range: the same for the head camera
//   finger_links: [left_finger, right_finger]   optional: the links SetFingerOpening moves
// (a camera or the fingers not listed: the robot has none; a command that needs them says so)
//   gripper:                           optional: the gripper in the tool frame, for the scripted skills
//     max_opening: 0.085               and the Bullet judges (RobotOptions::gripper; each key optional,
//     pad_size: [0.022, 0.00635, 0.0375]   default the Robotiq 2F-85's): the stroke, one pad's x, y, z,
//     finger_half: [0.025, 0.02]       half the pad and finger extent along x and z, half the body's
//     palm_half: [0.0375, 0.0424]      extent along x and y, and the body's front face to the tool
//     palm_offset: 0.045               centre point
//   gripper_links: []                  optional: the gripper's links (default: from the tool frame)
//   keypoint_links: []                 optional: the key point links (default: the actuated links' children)
//   home: [0, -1.7, 0, 2.1, 0, 1.8, 3.3161]     optional: radians (default: the limits' midpoints)
//   allowed_collisions: [[right_arm_base_link, right_l1]]   optional: pairs never checked
//   srdf: sawyer.srdf                  optional: a MoveIt SRDF whose <disable_collisions> pairs are added
//   package_paths: [..]                optional: directories for package:// meshes, relative to this file
//
// Every field is checked: an unknown key, a wrong type, a non-finite number is one InputError naming the file
// and the key. Names of links are checked against the URDF when the robot is built (RobotModel).
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "robot/robot_model.h"

namespace wts {

inline constexpr const char* kRobotConfigFormat = "wts-robot-1";

struct RobotConfig {
  std::string source;          // the file (or "<name>.yaml" for a shipped one), for messages
  std::filesystem::path urdf;  // "" = not given; else resolved against the file's folder
  RobotOptions options;        // tool and camera frames, fingers, gripper, key points, home, allowed pairs,
                               // package paths (resolved)
};

// Parses `text` (YAML or JSON) of `source`; relative paths (urdf, srdf, package_paths) are resolved against
// `dir`. Throws InputError("<source>: <key>: ...").
RobotConfig ParseRobotConfig(const std::string& text, const std::string& source,
                             const std::filesystem::path& dir);
// ParseRobotConfig of a file (relative paths against its folder). IoError when it cannot be read.
RobotConfig ReadRobotConfig(const std::filesystem::path& file);

// The shipped robot's description (robot/models/<name>.yaml, compiled in). InputError for an unknown name.
RobotConfig ShippedRobotConfig(const std::string& name);

// The options of a run on a described robot: the description's, with what the caller set on top (the
// caller's options are usually a model's key point set): gripper_keypoints always, keypoint_links and home
// when given, a frame, finger or gripper list when it differs from RobotOptions' default; the allowed pairs
// of both; the caller's package paths before the description's.
RobotOptions ApplyRobotConfig(const RobotConfig& config, const RobotOptions& caller);

// The <disable_collisions link1="..." link2="..."/> pairs of a MoveIt SRDF. Throws InputError naming the
// file and the element for malformed XML or a pair without both links.
std::vector<std::pair<std::string, std::string>> ReadSrdfDisabledCollisions(
    const std::filesystem::path& file);

}  // namespace wts
