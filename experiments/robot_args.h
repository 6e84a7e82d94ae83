#pragma once
// --urdf FILE | --robot sawyer|panda, shared by every command that needs the robot (robot, plan, views,
// collect, eval): the shipped Sawyer by default, placed at RobotBasePose().
#include <string>

#include <CLI/CLI.hpp>

#include "geometry/robot_model.h"
#include "geometry/scene.h"

namespace wts::cli {

struct RobotArgs {
  std::string urdf;              // empty = shipped
  std::string robot = "sawyer";  // shipped robot name
};

inline void AddRobotOptions(CLI::App* cmd, RobotArgs* a) {
  cmd->add_option("--urdf", a->urdf, "robot URDF file (default: the shipped robot)");
  cmd->add_option("--robot", a->robot, "shipped robot when no --urdf: sawyer|panda")->capture_default_str();
}

// Throws InputError naming the file (malformed URDF) or the unknown shipped name. `options` as for
// RobotModel::Shipped / FromUrdfFile (e.g. a model's key points: learning_data.h KeypointSetOptions).
inline RobotModel LoadRobot(const RobotArgs& a, const RobotOptions& options = {}) {
  RobotModel model = a.urdf.empty() ? RobotModel::Shipped(a.robot, options) : RobotModel::FromUrdfFile(a.urdf, options);
  model.X_WB = RobotBasePose();
  return model;
}

}  // namespace wts::cli
