#pragma once
// PNG images: 16-bit depth and 8-bit RGB, written atomically (core/file_io.h).
#include <cstdint>
#include <filesystem>
#include <vector>

namespace wts {

// 16-bit grayscale PNG (big-endian samples as PNG requires), atomic.
void WritePng16(const std::filesystem::path& file, int width, int height,
                const std::vector<uint16_t>& pixels);
// 8-bit RGB PNG, pixels (H*W*3), atomic.
void WritePngRgb(const std::filesystem::path& file, int width, int height, const std::vector<uint8_t>& rgb);
// Reads a 16-bit grayscale PNG back (for tests and tools). Throws InputError naming the file.
std::vector<uint16_t> ReadPng16(const std::filesystem::path& file, int* width, int* height);

}  // namespace wts
