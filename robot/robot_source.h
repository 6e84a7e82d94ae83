#pragma once
// Which robot a run uses: a URDF file (with or without a description file, robot/robot_config.h), or one of
// the robots shipped with wts (RobotModel::Shipped, described by robot/models/<name>.yaml).
#include <filesystem>
#include <string>
#include <vector>

#include "geometry/scene.h"
#include "robot/robot_model.h"

namespace wts {

struct RobotSource {
  std::string urdf;                        // empty = the description's urdf, else the shipped robot `robot`
  std::string robot = "sawyer";            // shipped robot name
  std::vector<std::string> package_paths;  // package:// directories, before ROS_PACKAGE_PATH's
  std::string config;                      // a robot description file (--robot-config); "" = none
};

// The robot of `source`, placed at RobotBasePose(). `options` as for RobotModel::Shipped / FromUrdfFile
// (e.g. a model's key points); the source's package paths come first.
//   - With a description file: its options (ApplyRobotConfig, the caller's on top) on --urdf, else on the
//     file's `urdf`, else on the shipped robot's URDF.
//   - A URDF without one: the URDF's own frames where it has links of the default names, else derived from
//     it: the tool frame is the child link of the last actuated joint, and there are no cameras and no
//     fingers (commands that need them say so in one line).
//   - Neither: the shipped robot.
// Throws InputError naming the file (malformed URDF or description, a collision mesh that cannot be found or
// read) or the unknown shipped name.
RobotModel LoadRobot(const RobotSource& source, const RobotOptions& options = {});

}  // namespace wts
