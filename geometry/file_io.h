#pragma once
// Atomic file writes and PNG output. Nothing written is lost or left looking complete: every file is written
// under a temporary name in the same folder, flushed, then renamed over the final name.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace wts {

// Writes `bytes` to `file` atomically. Throws IoError("<file>: <reason>").
void WriteFileAtomic(const std::filesystem::path& file, const std::string& bytes);
// Calls writer(temporary_path) and renames the result over `file`; removes the temporary on failure.
void WriteAtomicWith(const std::filesystem::path& file,
                     const std::function<void(const std::filesystem::path&)>& writer);
// Reads a whole file. Throws InputError("<file>: cannot read") if missing or unreadable.
std::string ReadFile(const std::filesystem::path& file);

// 16-bit grayscale PNG (big-endian samples as PNG requires), atomic.
void WritePng16(const std::filesystem::path& file, int width, int height, const std::vector<uint16_t>& pixels);
// 8-bit RGB PNG, pixels (H*W*3), atomic.
void WritePngRgb(const std::filesystem::path& file, int width, int height, const std::vector<uint8_t>& rgb);
// Reads a 16-bit grayscale PNG back (for tests and tools). Throws InputError naming the file.
std::vector<uint16_t> ReadPng16(const std::filesystem::path& file, int* width, int* height);

}  // namespace wts
