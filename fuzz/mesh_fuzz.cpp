// ReadMesh on a file of the input's bytes; the extension (the format CGAL's reader takes) is the build's
// WTS_FUZZ_MESH_EXT: one target per format.
#include "fuzz/fuzz_support.h"
#include "geometry/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path file = wts::fuzz::Scratch() / ("mesh" WTS_FUZZ_MESH_EXT);
  wts::fuzz::WriteBytes(file, wts::fuzz::AsText(data, size));
  wts::fuzz::Refusable([&] { wts::ReadMesh(file); });
  return 0;
}
