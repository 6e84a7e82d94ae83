#pragma once
// --urdf FILE [--package-path DIR ...] [--robot-config FILE] | --robot sawyer|panda, shared by every command
// that needs the robot (robot, plan, views, collect, eval, train, score, metrics, demo): the shipped Sawyer
// by default, placed at RobotBasePose().
#include <CLI/CLI.hpp>

#include "robot/robot_source.h"

namespace wts::cli {

using RobotArgs = RobotSource;

inline void AddRobotOptions(CLI::App* cmd, RobotArgs* a) {
  cmd->add_option("--urdf", a->urdf, "robot URDF file (default: the shipped robot)");
  cmd->add_option("--robot", a->robot, "shipped robot when no --urdf: sawyer|panda")->capture_default_str();
  cmd->add_option("--package-path", a->package_paths,
                  "directory holding (or named as) the packages of the URDF's package:// meshes; repeat for "
                  "more, searched before ROS_PACKAGE_PATH")
      ->take_all()
      ->expected(1)
      ->allow_extra_args(false);
  cmd->add_option("--robot-config", a->config,
                  "robot description file (YAML: tool and camera frames, fingers, home, allowed pairs, SRDF; "
                  "docs/cli.md \"Robot\"), for --urdf or the URDF it names");
}

}  // namespace wts::cli
