#pragma once
// JSON values the commands write for people and scripts: joint vectors and numbers with null for what is not
// finite (JSON has no NaN), and the probability of a logit.
#include <cmath>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace wts::cli {

inline nlohmann::ordered_json VectorOrNulls(const Eigen::VectorXd& v) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (int i = 0; i < v.size(); ++i)
    a.push_back(std::isfinite(v[i]) ? nlohmann::ordered_json(v[i]) : nlohmann::ordered_json(nullptr));
  return a;
}
inline nlohmann::ordered_json NumberOrNull(double x) {
  return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(nullptr);
}
inline double Sigmoid(double x) {
  return 1.0 / (1.0 + std::exp(-x));
}

}  // namespace wts::cli
