// `wts eval` results of the input's bytes, through every reader: the resume of a .partial (ParsePartial, with
// the file's own first line as the run's settings, so that the checksums and the result checks are reached),
// one episode's line for wts view (EpisodeLineOf), and wts merge of the file as a finished shard.
#include <cstdio>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "experiments/commands.h"
#include "experiments/results_file.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  using namespace wts;
  const std::string text(fuzz::AsText(data, size));
  const std::string settings = text.substr(0, text.find('\n'));
  for (const char* shard : {"", "1/2"}) {
    const cli::PartialExpectation expect{"naive", "grasp", 2, 4,
                                         *shard ? cli::ParseShard(shard) : cli::Shard{}};
    size_t intact = 0;
    fuzz::Refusable([&] { cli::ParsePartial(text, "fuzz.jsonl.partial", settings, expect, &intact); });
  }
  for (int episode : {0, 3}) fuzz::Refusable([&] { cli::EpisodeLineOf(text, "fuzz.jsonl", episode); });

  const fs::path in = fuzz::Scratch() / "shard.jsonl", out = fuzz::Scratch() / "merged.jsonl";
  std::error_code ec;
  fs::remove(out, ec);
  fuzz::WriteBytes(in, text);
  CLI::App app;
  const cli::Runner merge = cli::AddMergeCommand(app);
  const std::string in_arg = in.string(), out_arg = "--out=" + out.string();
  const char* argv[] = {"wts", "merge", out_arg.c_str(), in_arg.c_str()};
  app.parse(4, const_cast<char**>(argv));
  fuzz::Refusable(merge);
  return 0;
}
