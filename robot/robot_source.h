#pragma once
// Which robot a run uses: a URDF file, or one of the robots shipped with wts (RobotModel::Shipped).
#include <string>

#include "geometry/scene.h"
#include "robot/robot_model.h"

namespace wts {

struct RobotSource {
  std::string urdf;              // empty = the shipped robot `robot`
  std::string robot = "sawyer";  // shipped robot name
};

// The robot of `source`, placed at RobotBasePose(). Throws InputError naming the file (malformed URDF) or the
// unknown shipped name. `options` as for RobotModel::Shipped / FromUrdfFile (e.g. a model's key points).
inline RobotModel LoadRobot(const RobotSource& source, const RobotOptions& options = {}) {
  RobotModel model = source.urdf.empty() ? RobotModel::Shipped(source.robot, options)
                                         : RobotModel::FromUrdfFile(source.urdf, options);
  model.X_WB = RobotBasePose();
  return model;
}

}  // namespace wts
