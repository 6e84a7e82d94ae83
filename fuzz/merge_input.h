#pragma once
// What the dataset and results targets share: `wts merge --out=OUT IN` through the subcommand's own parsing
// and runner (experiments/merge_command.cpp), with OUT (and its .partial) removed first so that every input
// is merged afresh. The one-line refusals are swallowed (Refusable).
#include <filesystem>
#include <string>
#include <system_error>

#include <CLI/CLI.hpp>

#include "experiments/commands.h"
#include "fuzz/fuzz_support.h"

namespace wts::fuzz {

inline void MergeAsShard(const std::filesystem::path& in, const std::filesystem::path& out) {
  std::error_code ec;
  std::filesystem::remove(out, ec);
  std::filesystem::remove(out.string() + ".partial", ec);
  CLI::App app;
  const cli::Runner merge = cli::AddMergeCommand(app);
  const std::string in_arg = in.string(), out_arg = "--out=" + out.string();
  const char* argv[] = {"wts", "merge", out_arg.c_str(), in_arg.c_str()};
  app.parse(4, const_cast<char**>(argv));
  Refusable(merge);
}

}  // namespace wts::fuzz
