// A rollout dataset (HDF5) of the input's bytes: DatasetReader's header checks and up to 4 scenes read and
// validated, as wts train reads them, and wts merge of the file as a finished collect shard.
#include <algorithm>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "experiments/commands.h"
#include "fuzz/fuzz_support.h"
#include "sim/dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  using namespace wts;
  const fs::path file = fuzz::Scratch() / "rollouts.h5", out = fuzz::Scratch() / "merged.h5";
  fuzz::WriteBytes(file, fuzz::AsText(data, size));
  fuzz::Refusable([&] {
    const DatasetReader reader(file);
    for (int i = 0; i < std::min(reader.NumScenes(), 4); ++i) fuzz::Refusable([&] { reader.ReadScene(i); });
  });

  std::error_code ec;
  fs::remove(out, ec);
  fs::remove(out.string() + ".partial", ec);
  CLI::App app;
  const cli::Runner merge = cli::AddMergeCommand(app);
  const std::string in_arg = file.string(), out_arg = "--out=" + out.string();
  const char* argv[] = {"wts", "merge", out_arg.c_str(), in_arg.c_str()};
  app.parse(4, const_cast<char**>(argv));
  fuzz::Refusable(merge);
  return 0;
}
