// ReadCloudPly on a cloud.ply of the input's bytes.
#include "fuzz/fuzz_support.h"
#include "perception/cloud_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path file = wts::fuzz::Scratch() / "cloud.ply";
  wts::fuzz::WriteBytes(file, wts::fuzz::AsText(data, size));
  wts::fuzz::Refusable([&] { wts::ReadCloudPly(file); });
  return 0;
}
