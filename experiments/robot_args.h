#pragma once
// --urdf FILE | --robot sawyer|panda, shared by every command that needs the robot (robot, plan, views,
// collect, eval, train, score, metrics, demo): the shipped Sawyer by default, placed at RobotBasePose().
#include <CLI/CLI.hpp>

#include "robot/robot_source.h"

namespace wts::cli {

using RobotArgs = RobotSource;

inline void AddRobotOptions(CLI::App* cmd, RobotArgs* a) {
  cmd->add_option("--urdf", a->urdf, "robot URDF file (default: the shipped robot)");
  cmd->add_option("--robot", a->robot, "shipped robot when no --urdf: sawyer|panda")->capture_default_str();
}

}  // namespace wts::cli
