// `wts eval` results of the input's bytes, through every reader: the resume of a .partial (ParsePartial, with
// the file's own first line as the run's settings, so that the checksums and the result checks are reached),
// one episode's line for wts view (EpisodeLineOf), and wts merge of the file as a finished shard.
#include <cstdio>
#include <filesystem>
#include <string>

#include "experiments/results_file.h"
#include "fuzz/fuzz_support.h"
#include "fuzz/merge_input.h"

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

  const fs::path in = fuzz::Scratch() / "shard.jsonl";
  fuzz::WriteBytes(in, text);
  fuzz::MergeAsShard(in, fuzz::Scratch() / "merged.jsonl");
  return 0;
}
