// A rollout dataset (HDF5) of the input's bytes: DatasetReader's header checks and up to 4 scenes read and
// validated, as wts train reads them, and wts merge of the file as a finished collect shard.
#include <algorithm>
#include <filesystem>
#include <string>

#include "fuzz/fuzz_support.h"
#include "fuzz/merge_input.h"
#include "sim/dataset.h"

// libhdf5 sizes some metadata buffers from the file: a corrupt one asked malloc for 3.4e15 bytes. Outside the
// sanitizer malloc returns NULL there, libhdf5 fails the read and wts refuses the file with an IoError; ASan
// by default reports the request instead. Returning NULL keeps this target testing what a user runs. wts's
// own allocations go through operator new, which then throws std::bad_alloc: still a finding.
extern "C" const char* __asan_default_options() {
  return "allocator_may_return_null=1";
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  using namespace wts;
  const fs::path file = fuzz::Scratch() / "rollouts.h5";
  fuzz::WriteBytes(file, fuzz::AsText(data, size));
  fuzz::Refusable([&] {
    const DatasetReader reader(file);
    for (int i = 0; i < std::min(reader.NumScenes(), 4); ++i) fuzz::Refusable([&] { reader.ReadScene(i); });
  });

  fuzz::MergeAsShard(file, fuzz::Scratch() / "merged.h5");
  return 0;
}
