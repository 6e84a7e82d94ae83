#include "fuzz/fuzz_support.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace wts::fuzz {
namespace fs = std::filesystem;

namespace {
fs::path MakeScratch() {
  const char* tmp = std::getenv("TMPDIR");
  fs::path base = tmp && *tmp              ? fs::path(tmp)
                  : fs::exists("/dev/shm") ? fs::path("/dev/shm")
                                           : fs::path("/tmp");
  std::string pattern = (base / "wts-fuzz-XXXXXX").string();
  if (!::mkdtemp(pattern.data())) {
    std::perror("wts fuzz: mkdtemp");
    std::abort();
  }
  return pattern;
}

struct ScratchFolder {
  fs::path path = MakeScratch();
  ~ScratchFolder() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};
}  // namespace

const fs::path& Scratch() {
  static const ScratchFolder folder;
  return folder.path;
}

void WriteBytes(const fs::path& file, std::string_view bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) {
    std::fprintf(stderr, "wts fuzz: cannot write %s\n", file.c_str());
    std::abort();
  }
}

std::vector<std::string_view> SplitAtNul(std::string_view bytes) {
  std::vector<std::string_view> parts;
  size_t begin = 0;
  while (true) {
    const size_t end = bytes.find('\0', begin);
    if (end == std::string_view::npos) {
      parts.push_back(bytes.substr(begin));
      return parts;
    }
    parts.push_back(bytes.substr(begin, end - begin));
    begin = end + 1;
  }
}

}  // namespace wts::fuzz
