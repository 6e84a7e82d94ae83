// LoadScene on a scene folder made from the input: "<scene.json>\0<name>\0<bytes>\0<name>\0<bytes>..." (the
// names relative to the folder, e.g. meshes/target.off; at most 32 files; names that leave the folder are
// skipped, which the loader must then report as missing).
#include <filesystem>
#include <string>

#include "fuzz/fuzz_support.h"
#include "geometry/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  const fs::path dir = wts::fuzz::Scratch() / "scene";
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir / "meshes");
  const auto parts = wts::fuzz::SplitAtNul(wts::fuzz::AsText(data, size));
  wts::fuzz::WriteBytes(dir / "scene.json", parts[0]);
  for (size_t i = 1; i + 1 < parts.size() && i < 64; i += 2) {
    const std::string name(parts[i]);
    if (name.empty() || name.size() > 64 || name.find("..") != std::string::npos || name.front() == '/' ||
        name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_./-") !=
            std::string::npos)
      continue;
    fs::create_directories((dir / name).parent_path(), ec);
    if (!ec && !fs::is_directory(dir / name)) wts::fuzz::WriteBytes(dir / name, parts[i + 1]);
  }
  wts::fuzz::Refusable([&] { wts::LoadScene(dir); });
  return 0;
}
