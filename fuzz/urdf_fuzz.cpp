// RobotModel::FromUrdfString on the input: the strict pre-pass, urdfdom and the model's own checks.
#include <string>

#include "fuzz/fuzz_support.h"
#include "robot/robot_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string xml(wts::fuzz::AsText(data, size));
  wts::fuzz::Refusable([&] { wts::RobotModel::FromUrdfString(xml, "fuzz.urdf"); });
  return 0;
}
