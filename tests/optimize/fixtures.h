#pragma once
// Shared by the optimize tests: the shipped Sawyer at the scene's base pose, and axis-aligned cuboids.
#include "geometry/scene.h"
#include "perception/cuboid.h"
#include "perception/point_cloud.h"
#include "robot/robot_model.h"
#include "robot/robot_source.h"

namespace wts::optimize_test {

inline RobotModel Sawyer() {
  return LoadRobot(RobotSource{});  // the shipped Sawyer at RobotBasePose()
}

inline Cuboid Box(const Vec3& centre, const Vec3& half, PointLabel label = Role::Obstacle) {
  Cuboid c;
  c.X_WB = MakePose(centre);
  c.half_extents = half;
  c.label = label;
  return c;
}

}  // namespace wts::optimize_test
