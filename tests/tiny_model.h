#pragma once
// The tiny graph model the tests train, score and checkpoint: the small preset with every size cut down, so a
// forward pass takes microseconds. Shared by the sim and the command-line tests.
#include "learning/model.h"
#include "robot/robot_model.h"

namespace wts::test_support {

inline learning::ModelConfig TinyGraphConfig(const RobotModel& robot) {
  learning::ModelConfig c;
  c.architecture = "graph";
  c.preset = "small";
  c.dof = robot.nq();
  c.num_keypoints = static_cast<int>(robot.keypoints().size());
  c.overrides = {{"a", 4},    {"b", 5},  {"C", 6},  {"G", 5},     {"max1", 10},
                 {"max2", 4}, {"K1", 4}, {"K2", 3}, {"r1", 0.12}, {"r2", 0.3}};
  return c;
}

}  // namespace wts::test_support
