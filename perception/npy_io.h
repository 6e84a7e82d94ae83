#pragma once
// NumPy .npy files of 2-D images (format 1.0-3.0, C order, little-endian): what a recorded observation's
// depth and segmentation may be stored as (np.save of an (H, W) array). Readers check the magic, the header
// dictionary, the shape and the size, and name the file and field of anything wrong.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace wts {

// An (height, width) array as doubles, with the element type it was stored as ("<f4", "<f8", "<u2", "|u1",
// "<i4", "<u4", "<i2"; '<' and '=' are accepted alike on this little-endian host, '|' for single bytes).
struct NpyImage {
  int width = 0, height = 0;
  std::string dtype;           // as in the header: "<f4", ...
  std::vector<double> values;  // (H * W), row-major
  bool IsInteger() const;      // u1, u2, u4, i2, i4
};

// Throws InputError("<file>: ...") for a missing file, a bad magic or header, a shape that is not 2-D with
// 1..65535 per side, Fortran order, an unsupported dtype or a file shorter or longer than the shape says.
NpyImage ReadNpyImage(const std::filesystem::path& file);

// (H, W) float32 or uint16, format 1.0, written atomically (core/file_io.h).
void WriteNpyFloat32(const std::filesystem::path& file, int width, int height,
                     const std::vector<float>& values);
void WriteNpyUint16(const std::filesystem::path& file, int width, int height,
                    const std::vector<uint16_t>& values);

}  // namespace wts
