#include "methods/naive.h"

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace wts {
namespace {

// The sub-stream of MethodInput::key for the viewing start Naive draws.
constexpr uint64_t kPurposeNaiveStart = 0x5E1Eu;

}  // namespace

StartChoice SelectNaive(const MethodInput& in) {
  StartChoice choice;
  const std::vector<Eigen::Vector3f> target = in.observation.cloud.Points(Role::Target);
  if (target.empty()) {
    choice.reason = "target_not_visible";
    return choice;
  }
  const auto views = SampleViewingStarts(in, target, 1, kPurposeNaiveStart);
  if (views.empty()) {
    choice.reason = "no_start_found";
    return choice;
  }
  choice.ok = true;
  choice.q = views.front();
  return choice;
}

}  // namespace wts
