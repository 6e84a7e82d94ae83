// ReadCuboids on a cuboids.json of the input's bytes.
#include "fuzz/fuzz_support.h"
#include "perception/observation_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path file = wts::fuzz::Scratch() / "cuboids.json";
  wts::fuzz::WriteBytes(file, wts::fuzz::AsText(data, size));
  wts::fuzz::Refusable([&] { wts::ReadCuboids(file); });
  return 0;
}
