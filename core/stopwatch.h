#pragma once
// Milliseconds elapsed since a steady-clock time point: the stage timings of results and summaries.
#include <chrono>

namespace wts {

inline double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace wts
