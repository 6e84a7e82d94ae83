#pragma once
// Shared by the fuzz targets (libFuzzer): a private scratch folder per process and the rule every target
// checks. A loader given any bytes either returns or refuses with InputError or IoError (the one-line error
// of the command-line program); any other exception, a crash, a sanitizer report or a hang is a finding.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"

namespace wts::fuzz {

// A folder of this process's own, made on first use under $TMPDIR (else /dev/shm, else /tmp), removed at
// exit.
const std::filesystem::path& Scratch();

// Writes the bytes to `file` (replacing it), plainly: the loaders read what is there.
void WriteBytes(const std::filesystem::path& file, std::string_view bytes);

// The input split at NUL bytes (the multi-file targets' container: "a\0b\0c" -> {"a", "b", "c"}).
std::vector<std::string_view> SplitAtNul(std::string_view bytes);

inline std::string_view AsText(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Runs f; the one-line refusals are the expected outcome of bad bytes and are swallowed.
template <class F>
void Refusable(F&& f) {
  try {
    f();
  } catch (const InputError&) {
  } catch (const IoError&) {
  }
}

}  // namespace wts::fuzz
