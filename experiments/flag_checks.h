#pragma once
// A CLI11 validator for real-valued flags: CLI::Range is inclusive at both ends and lets "nan" through (every
// comparison with NaN is false), so a flag such as --lr in (0, 1) needs this one. Integers use CLI::Range.
#include <cmath>
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

namespace wts::cli {

// The value must be a number x, not NaN, with lo <= x <= hi; `bounds` "[]", "[)", "(]" or "()" says which
// ends are excluded (hi may be infinity, then "[)" means finite). Error (CLI11 prefixes the flag):
// "--lr: Value 2 not in (0, 1)", with `note` appended when given.
inline CLI::Validator RealIn(double lo, double hi, const char* bounds, const std::string& note = "") {
  auto show = [](double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", x);
    return std::string(buf);
  };
  const std::string interval = std::string(1, bounds[0]) + show(lo) + ", " + show(hi) + bounds[1];
  const bool open_lo = bounds[0] == '(', open_hi = bounds[1] == ')';
  return CLI::Validator(
      [=](std::string& input) {
        double x = 0;
        const bool number = CLI::detail::lexical_cast(input, x);
        const bool inside =
            number && !std::isnan(x) && (open_lo ? x > lo : x >= lo) && (open_hi ? x < hi : x <= hi);
        return inside ? std::string()
                      : "Value " + input + " not in " + interval + (note.empty() ? "" : " " + note);
      },
      "in " + interval);
}

}  // namespace wts::cli
