// The occupancy readers on an occupancy.bt of the input's bytes: ReadOccupancyBt (the strict OctoMap binary
// reader) and ReadOccupancy (the observation's file).
#include "fuzz/fuzz_support.h"
#include "perception/observation_io.h"
#include "perception/occupancy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path file = wts::fuzz::Scratch() / "occupancy.bt";
  wts::fuzz::WriteBytes(file, wts::fuzz::AsText(data, size));
  wts::fuzz::Refusable([&] { wts::ReadOccupancyBt(file); });
  wts::fuzz::Refusable([&] { wts::ReadOccupancy(file); });
  return 0;
}
