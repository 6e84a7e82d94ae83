// A rollout dataset (HDF5) of the input's bytes: DatasetReader's header checks and up to 4 scenes read and
// validated, as wts train and wts merge read them.
#include <algorithm>

#include "fuzz/fuzz_support.h"
#include "sim/dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path file = wts::fuzz::Scratch() / "rollouts.h5";
  wts::fuzz::WriteBytes(file, wts::fuzz::AsText(data, size));
  wts::fuzz::Refusable([&] {
    const wts::DatasetReader reader(file);
    for (int i = 0; i < std::min(reader.NumScenes(), 4); ++i)
      wts::fuzz::Refusable([&] { reader.ReadScene(i); });
  });
  return 0;
}
