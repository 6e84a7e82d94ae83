#pragma once
// CLI11 validators the commands share. Real-valued flags: CLI::Range is inclusive at both ends and lets "nan"
// through (every comparison with NaN is false), so a flag such as --lr in (0, 1) needs RealIn. Integers use
// CLI::Range. Comma-separated file lists: FileList.
#include <cmath>
#include <cstdio>
#include <string>

#include <vector>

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

// A comma-separated file list, split by us rather than by CLI11's delimiter, which drops empty items: so
// "--data a.h5," or "--data ," is refused, naming the flag, before CLI11's other checks (a missing --model).
inline std::vector<std::string> SplitFileList(const std::string& text) {
  std::vector<std::string> items;
  size_t start = 0;
  for (size_t comma; (comma = text.find(',', start)) != std::string::npos; start = comma + 1)
    items.push_back(text.substr(start, comma - start));
  items.push_back(text.substr(start));
  return items;
}
inline CLI::Validator FileList() {
  return CLI::Validator(
      [](std::string& text) {
        for (const std::string& item : SplitFileList(text))
          if (item.empty()) return std::string("empty file name");
        return std::string();
      },
      "FILE[,FILE...]", "FileList");
}
inline std::vector<std::string> SplitFileLists(const std::vector<std::string>& args) {
  std::vector<std::string> files;
  for (const std::string& arg : args)
    for (std::string& item : SplitFileList(arg)) files.push_back(std::move(item));
  return files;
}

}  // namespace wts::cli
