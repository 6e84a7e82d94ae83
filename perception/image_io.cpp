#include "perception/image_io.h"

#include <png.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "core/error.h"
#include "core/file_io.h"

namespace wts {
namespace fs = std::filesystem;

namespace {

// libpng reports errors through a callback that must not return; we turn them into exceptions by
// recording the message and longjmp-ing back to the caller, which throws.
struct PngFile {
  FILE* fp = nullptr;
  ~PngFile() {
    if (fp) std::fclose(fp);
  }
};

void WritePng(const fs::path& file, int width, int height, int color_type, int bit_depth, int channels,
              const uint8_t* data_be) {
  if (width <= 0 || height <= 0) throw InputError(file.string() + ": bad image size");
  WriteAtomicWith(file, [&](const fs::path& tmp) {
    PngFile f;
    f.fp = std::fopen(tmp.c_str(), "wb");
    if (!f.fp) throw IoError(file.string() + ": cannot open for writing: " + std::strerror(errno));
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info) {
      png_destroy_write_struct(&png, &info);
      throw IoError(file.string() + ": libpng initialisation failed");
    }
    if (setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, &info);
      throw IoError(file.string() + ": PNG write failed");
    }
    png_init_io(png, f.fp);
    png_set_compression_level(png, 3);
    png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), bit_depth,
                 color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    const size_t stride = static_cast<size_t>(width) * channels * (bit_depth / 8);
    for (int v = 0; v < height; ++v) {
      png_write_row(png, const_cast<png_bytep>(data_be + v * stride));
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    if (std::fflush(f.fp) != 0) throw IoError(file.string() + ": write failed: " + std::strerror(errno));
  });
}

}  // namespace

void WritePng16(const fs::path& file, int width, int height, const std::vector<uint16_t>& pixels) {
  if (pixels.size() != static_cast<size_t>(width) * height)
    throw InputError(file.string() + ": pixel count does not match " + std::to_string(width) + "x" +
                     std::to_string(height));
  std::vector<uint8_t> be(pixels.size() * 2);  // PNG stores 16-bit samples big-endian
  for (size_t i = 0; i < pixels.size(); ++i) {
    be[2 * i] = static_cast<uint8_t>(pixels[i] >> 8);
    be[2 * i + 1] = static_cast<uint8_t>(pixels[i] & 0xFF);
  }
  WritePng(file, width, height, PNG_COLOR_TYPE_GRAY, 16, 1, be.data());
}

void WritePngRgb(const fs::path& file, int width, int height, const std::vector<uint8_t>& rgb) {
  if (rgb.size() != static_cast<size_t>(width) * height * 3)
    throw InputError(file.string() + ": RGB byte count does not match the image size");
  WritePng(file, width, height, PNG_COLOR_TYPE_RGB, 8, 3, rgb.data());
}

std::vector<uint16_t> ReadPng16(const fs::path& file, int* width, int* height) {
  PngFile f;
  f.fp = std::fopen(file.c_str(), "rb");
  if (!f.fp) throw InputError(file.string() + ": cannot read (" + std::strerror(errno) + ")");
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw InputError(file.string() + ": libpng initialisation failed");
  }
  std::vector<uint16_t> out;
  std::vector<uint8_t> row;  // declared before setjmp: a longjmp must not skip a constructor
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw InputError(file.string() + ": not a readable PNG");
  }
  png_init_io(png, f.fp);
  png_read_info(png, info);
  const int w = static_cast<int>(png_get_image_width(png, info));
  const int h = static_cast<int>(png_get_image_height(png, info));
  if (png_get_bit_depth(png, info) != 16 || png_get_color_type(png, info) != PNG_COLOR_TYPE_GRAY) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw InputError(file.string() + ": expected a 16-bit grayscale PNG");
  }
  row.resize(static_cast<size_t>(w) * 2);
  out.resize(static_cast<size_t>(w) * h);
  for (int v = 0; v < h; ++v) {
    png_read_row(png, row.data(), nullptr);
    for (int u = 0; u < w; ++u)
      out[static_cast<size_t>(v) * w + u] = static_cast<uint16_t>(row[2 * u] << 8 | row[2 * u + 1]);
  }
  png_destroy_read_struct(&png, &info, nullptr);
  *width = w;
  *height = h;
  return out;
}

}  // namespace wts
