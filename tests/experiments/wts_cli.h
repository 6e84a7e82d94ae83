#pragma once
// Running the built `wts` program (WTS_EXE) from the CLI tests: exit code, stdout and stderr.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "learning/model.h"
#include "robot/robot_model.h"
#include "tests/tiny_model.h"

namespace wts_test {

struct Output {
  int code;
  std::string out, err;
};

inline std::string Slurp(const std::filesystem::path& p) {
  FILE* f = std::fopen(p.c_str(), "rb");
  std::string s;
  if (!f) return s;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
  std::fclose(f);
  return s;
}

// `wts <args>`, output captured through per-call temporary files (unique per process and call).
inline Output Wts(const std::string& args) {
  static std::atomic<int> counter{0};
  const std::string tag = std::to_string(::getpid()) + "_" + std::to_string(counter++);
  const auto dir = std::filesystem::temp_directory_path();
  const auto out = dir / ("wts_cli_out_" + tag), err = dir / ("wts_cli_err_" + tag);
  const int status =
      std::system((std::string(WTS_EXE) + " " + args + " >" + out.string() + " 2>" + err.string()).c_str());
  Output o{WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(out), Slurp(err)};
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return o;
}

inline void WriteText(const std::filesystem::path& p, const std::string& text) {
  FILE* f = std::fopen(p.c_str(), "wb");
  ASSERT_NE(f, nullptr) << p;
  std::fwrite(text.data(), 1, text.size(), f);
  std::fclose(f);
}

// The non-empty lines of a text.
inline std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line))
    if (!line.empty()) lines.push_back(line);
  return lines;
}

// The last stdout line as JSON (the commands' summary); null when there is none.
inline nlohmann::json LastLine(const Output& o) {
  const std::vector<std::string> lines = Lines(o.out);
  return lines.empty() ? nlohmann::json() : nlohmann::json::parse(lines.back());
}

inline std::string Hex(uint64_t x) {
  char buf[19];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(x));
  return buf;
}

// A result line as `wts eval` appends it to its .partial (experiments/eval_command.cpp): the line, a tab and
// the 16-hex-digit FNV-1a hash of the settings line, a newline byte and the line.
inline std::string Sealed(const std::string& settings, const std::string& line) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : settings + "\n" + line) h = (h ^ c) * 1099511628211ull;
  return line + "\t" + Hex(h);
}

// A freshly initialised graph model (small preset, tiny overrides) for the shipped sawyer, checkpointed with
// the header fields `wts train` writes (skill, robot, preset).
inline void WriteTinyModel(const std::filesystem::path& path, const std::string& skill) {
  const wts::RobotModel robot = wts::RobotModel::Shipped("sawyer");
  const auto model = wts::learning::MakeModel<float>(wts::test_support::TinyGraphConfig(robot), 3);
  wts::learning::SaveCheckpoint(path.string(), *model,
                                {{"skill", skill}, {"robot", "sawyer"}, {"preset", "small"}});
}

// `wts <args>` fails with exit code `code` and exactly one line on stderr that contains `needle`.
inline void ExpectOneLineError(const std::string& args, const std::string& needle, int code = 2) {
  const Output o = Wts(args);
  EXPECT_EQ(o.code, code) << args << " -> " << o.err;
  EXPECT_NE(o.err.find(needle), std::string::npos) << args << " -> " << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
}

}  // namespace wts_test
