#pragma once
// Errors at API boundaries (STYLE.md item 3): one clear line naming the file, field or value.
// Expected failures (a planner timeout, a skill that collides) are values, never exceptions.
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

}  // namespace wts
