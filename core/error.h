#pragma once
// The error vocabulary of every wts library. Errors at API boundaries are one clear line naming the file,
// field or value; the CLI maps InputError to exit code 2, IoError to 3 and anything else to 1. Expected
// failures (a planner timeout, a skill that collides) are values, never exceptions.
#include <stdexcept>
#include <string>

namespace wts {

// Bad input from outside the program: a file, a field, a command-line value. The message is one line and
// names what was wrong, e.g. "mesh.obj: line 12: face index 9 out of range (8 vertices)".
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A file that could not be read or written (permissions, disk full, missing folder).
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Not the user's input and not a file: a broken invariant inside wts (a bug) or a library that failed at run
// time (Embree could not create its device, Ipopt could not initialise). The message says which and where.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

}  // namespace wts
