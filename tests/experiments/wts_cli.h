#pragma once
// Running the built `wts` program (WTS_EXE) from the CLI tests: exit code, stdout and stderr.
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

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
  const int status = std::system((std::string(WTS_EXE) + " " + args + " >" + out.string() + " 2>" + err.string()).c_str());
  Output o{WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(out), Slurp(err)};
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return o;
}

}  // namespace wts_test
