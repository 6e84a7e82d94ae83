#pragma once
// The one plausibility rule per physical quantity read from outside the program (scene.json, cuboids.json,
// mesh files, clouds, flags). A scene is a few metres across; finite but huge values (1e20, 1e300) are not
// a scene and make FCL's tree build and libccd's intersection tests crash or hang, so readers refuse them
// here with one line naming the file and field. JSON integers are range-checked before any narrowing.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>

#include "core/error.h"

namespace wts {

inline constexpr double kMaxCoordinate = 100.0;  // m: any position (pose translation, vertex, point)
inline constexpr double kMaxSize = 100.0;        // m: a half extent, a height, a mesh extent
inline constexpr double kMaxMargin = 1.0;        // m: a safety margin around the robot

namespace bounds_detail {
inline std::string Show(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}
// lo <= v <= hi, compared exactly whatever the signedness of each side.
template <class V, class T>
bool InRange(V v, T lo, T hi) {
  return !std::cmp_less(v, lo) && !std::cmp_greater(v, hi);
}
}  // namespace bounds_detail

// v itself when finite and |v| <= kMaxCoordinate; else InputError("<what>: <v> is not finite or beyond
// +-100 m").
inline double CheckedCoordinate(double v, const std::string& what) {
  if (!(std::abs(v) <= kMaxCoordinate))
    throw InputError(what + ": " + bounds_detail::Show(v) + " is not finite or beyond +-" +
                     bounds_detail::Show(kMaxCoordinate) + " m");
  return v;
}

// v itself when finite and 0 <= v <= kMaxSize; else InputError("<what>: <v> is not in [0, 100] m").
inline double CheckedSize(double v, const std::string& what) {
  if (!(v >= 0.0 && v <= kMaxSize))
    throw InputError(what + ": " + bounds_detail::Show(v) + " is not in [0, " +
                     bounds_detail::Show(kMaxSize) + "] m");
  return v;
}

// A JSON integer (any nlohmann::basic_json) in [lo, hi], compared at full 64-bit width before it is narrowed
// to T, so that 4294967297 is refused rather than read as 1. Non-integers (3.5, "3", 1e3) are refused too.
// Error: "<what>: expected an integer" or "<what>: 4294967297 is not in [0, 5]".
template <class T, class JsonT>
T CheckedInteger(const JsonT& j, T lo, T hi, const std::string& what) {
  static_assert(std::numeric_limits<T>::is_integer, "CheckedInteger reads integer types");
  if (!j.is_number_integer()) throw InputError(what + ": expected an integer");
  const bool inside = j.is_number_unsigned() ? bounds_detail::InRange(j.template get<uint64_t>(), lo, hi)
                                             : bounds_detail::InRange(j.template get<int64_t>(), lo, hi);
  if (!inside)
    throw InputError(what + ": " + j.dump() + " is not in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  return j.template get<T>();
}

}  // namespace wts
