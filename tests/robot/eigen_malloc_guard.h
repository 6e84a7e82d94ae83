#pragma once
// Force-included (-include) into every translation unit of wts_malloc_tests, before any Eigen header:
// turns on Eigen's runtime malloc guard and makes eigen_assert throw, so that an allocation inside
// Eigen::internal::set_is_malloc_allowed(false) FAILS a test instead of aborting the program.
#include <stdexcept>

#ifndef EIGEN_RUNTIME_NO_MALLOC
#define EIGEN_RUNTIME_NO_MALLOC
#endif

namespace wts_test {
struct EigenAssertion : std::logic_error {
  using std::logic_error::logic_error;
};
}  // namespace wts_test

#define eigen_assert(x)                                                               \
  do {                                                                                \
    if (!static_cast<bool>(x)) throw ::wts_test::EigenAssertion("eigen_assert: " #x); \
  } while (false)
