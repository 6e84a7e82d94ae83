#pragma once
// Joint values on the command line: "q0,q1,..." (radians, the robot's joint order) or "home".
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/error.h"
#include "robot/robot_model.h"

namespace wts::cli {

// Throws InputError "<option>: '<item>' is not a number" or naming a wrong count or a non-finite value.
inline Eigen::VectorXd ParseQ(const RobotModel& model, const std::string& text, const std::string& option) {
  if (text == "home") return model.Home();
  std::vector<double> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      values.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw InputError(option + ": '" + item + "' is not a number");
    }
  }
  Eigen::VectorXd q = Eigen::Map<Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
  try {
    model.CheckConfiguration(q);
  } catch (const InputError& e) {
    throw InputError(option + ": " + e.what());
  }
  return q;
}

}  // namespace wts::cli
