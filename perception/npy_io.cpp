#include "perception/npy_io.h"

#include <bit>
#include <cctype>
#include <cstring>
#include <map>

#include "core/error.h"
#include "core/file_io.h"

namespace wts {
namespace {

static_assert(std::endian::native == std::endian::little, "npy_io reads and writes little-endian data");

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicSize = 6;
constexpr int kMaxSide = 65535;

[[noreturn]] void Fail(const std::filesystem::path& file, const std::string& what) {
  throw InputError(file.string() + ": " + what);
}

// The header dictionary, e.g. "{'descr': '<f4', 'fortran_order': False, 'shape': (480, 640), }": a Python
// literal with string keys and string, bool or tuple-of-int values (what np.save writes).
class HeaderParser {
 public:
  HeaderParser(const std::string& text, const std::filesystem::path& file) : s_(text), file_(file) {}

  std::map<std::string, std::string> Parse() {
    std::map<std::string, std::string> fields;
    Expect('{');
    while (true) {
      Skip();
      if (Peek() == '}') break;
      const std::string key = String();
      Expect(':');
      Skip();
      std::string value;
      if (Peek() == '\'' || Peek() == '"') {
        value = "s" + String();
      } else if (Peek() == '(') {
        value = "t" + Tuple();
      } else {
        value = "w" + Word();
      }
      if (!fields.emplace(key, value).second) Fail(file_, "header: key '" + key + "' repeated");
      Skip();
      if (Peek() == ',') {
        ++i_;
        continue;
      }
      if (Peek() != '}') Fail(file_, "header: expected ',' or '}' at byte " + std::to_string(i_));
    }
    ++i_;
    Skip();
    if (i_ != s_.size()) Fail(file_, "header: text after the dictionary");
    return fields;
  }

 private:
  char Peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void Skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  void Expect(char c) {
    Skip();
    if (Peek() != c) Fail(file_, std::string("header: expected '") + c + "' at byte " + std::to_string(i_));
    ++i_;
  }
  std::string String() {
    const char quote = Peek();
    if (quote != '\'' && quote != '"')
      Fail(file_, "header: expected a quoted key at byte " + std::to_string(i_));
    const size_t end = s_.find(quote, i_ + 1);
    if (end == std::string::npos) Fail(file_, "header: unterminated string");
    std::string out = s_.substr(i_ + 1, end - i_ - 1);
    i_ = end + 1;
    return out;
  }
  std::string Word() {
    const size_t start = i_;
    while (i_ < s_.size() && std::isalnum(static_cast<unsigned char>(s_[i_]))) ++i_;
    return s_.substr(start, i_ - start);
  }
  std::string Tuple() {  // "(480, 640)" -> "480,640"
    const size_t end = s_.find(')', i_);
    if (end == std::string::npos) Fail(file_, "header: unterminated shape tuple");
    std::string out;
    for (size_t k = i_ + 1; k < end; ++k)
      if (!std::isspace(static_cast<unsigned char>(s_[k]))) out += s_[k];
    i_ = end + 1;
    return out;
  }

  const std::string& s_;
  const std::filesystem::path& file_;
  size_t i_ = 0;
};

size_t ElementSize(const std::string& dtype) {
  static const std::map<std::string, size_t> sizes = {{"f4", 4}, {"f8", 8}, {"u1", 1}, {"u2", 2},
                                                      {"u4", 4}, {"i2", 2}, {"i4", 4}};
  if (dtype.size() != 3) return 0;
  const char order = dtype[0];
  const auto it = sizes.find(dtype.substr(1));
  if (it == sizes.end()) return 0;
  if (it->second == 1 ? (order != '|' && order != '<' && order != '=') : (order != '<' && order != '='))
    return 0;
  return it->second;
}

double Element(const char* p, const std::string& dtype) {
  const std::string t = dtype.substr(1);
  if (t == "f4") {
    float v;
    std::memcpy(&v, p, 4);
    return v;
  }
  if (t == "f8") {
    double v;
    std::memcpy(&v, p, 8);
    return v;
  }
  if (t == "u1") return static_cast<unsigned char>(*p);
  if (t == "u2") {
    uint16_t v;
    std::memcpy(&v, p, 2);
    return v;
  }
  if (t == "u4") {
    uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
  }
  if (t == "i2") {
    int16_t v;
    std::memcpy(&v, p, 2);
    return v;
  }
  int32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

std::string Header(const std::string& descr, int width, int height) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (" +
                     std::to_string(height) + ", " + std::to_string(width) + "), }";
  const size_t unpadded = kMagicSize + 2 + 2 + dict.size() + 1;  // magic, version, length, dict, '\n'
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  std::string out(kMagic, kMagicSize);
  out += '\x01';
  out += '\x00';
  const uint16_t length = static_cast<uint16_t>(dict.size());
  out += static_cast<char>(length & 0xFF);
  out += static_cast<char>(length >> 8);
  return out + dict;
}

void CheckSize(int width, int height, size_t count) {
  if (width < 1 || height < 1 || width > kMaxSide || height > kMaxSide ||
      count != static_cast<size_t>(width) * static_cast<size_t>(height))
    throw InputError("npy image: " + std::to_string(count) + " values for a " + std::to_string(width) +
                     " x " + std::to_string(height) + " image");
}

}  // namespace

bool NpyImage::IsInteger() const {
  return dtype.size() == 3 && (dtype[1] == 'u' || dtype[1] == 'i');
}

NpyImage ReadNpyImage(const std::filesystem::path& file) {
  const std::string bytes = ReadFile(file);
  if (bytes.size() < kMagicSize + 4 || bytes.compare(0, kMagicSize, kMagic, kMagicSize) != 0)
    Fail(file, "not a NumPy .npy file (no \\x93NUMPY magic)");
  const int major = static_cast<unsigned char>(bytes[6]);
  size_t header_length = 0, offset = 0;
  if (major == 1) {
    header_length = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) Fail(file, "truncated header");
    for (int k = 3; k >= 0; --k)
      header_length = (header_length << 8) | static_cast<unsigned char>(bytes[8 + k]);
    offset = 12;
  } else {
    Fail(file, "format version " + std::to_string(major) + " is not 1, 2 or 3");
  }
  if (header_length > bytes.size() - offset) Fail(file, "truncated header");
  const std::map<std::string, std::string> fields =
      HeaderParser(bytes.substr(offset, header_length), file).Parse();
  auto field = [&](const char* key, char kind) {
    const auto it = fields.find(key);
    if (it == fields.end()) Fail(file, std::string("header has no '") + key + "'");
    if (it->second[0] != kind) Fail(file, std::string("header '") + key + "' has the wrong type");
    return it->second.substr(1);
  };
  NpyImage image;
  image.dtype = field("descr", 's');
  const size_t element = ElementSize(image.dtype);
  if (element == 0)
    Fail(file,
         "dtype '" + image.dtype + "' is not supported (float32/64, uint8/16/32, int16/32, little-endian)");
  if (field("fortran_order", 'w') != "False") Fail(file, "fortran_order is not False (save a C-order array)");
  const std::string shape = field("shape", 't');
  long dims[2] = {0, 0};
  int n = 0;
  size_t pos = 0;
  while (pos < shape.size()) {
    size_t comma = shape.find(',', pos);
    if (comma == std::string::npos) comma = shape.size();
    const std::string item = shape.substr(pos, comma - pos);
    pos = comma + 1;
    if (item.empty()) continue;
    if (n == 2 || item.size() > 6 || item.find_first_not_of("0123456789") != std::string::npos)
      Fail(file, "shape (" + shape + ") is not (height, width)");
    dims[n++] = std::stol(item);
  }
  if (n != 2 || dims[0] < 1 || dims[1] < 1 || dims[0] > kMaxSide || dims[1] > kMaxSide)
    Fail(file, "shape (" + shape + ") is not (height, width) with 1..65535 per side");
  image.height = static_cast<int>(dims[0]);
  image.width = static_cast<int>(dims[1]);
  const size_t count = static_cast<size_t>(image.width) * static_cast<size_t>(image.height);
  const size_t data = offset + header_length;
  if (bytes.size() - data != count * element)
    Fail(file, "holds " + std::to_string(bytes.size() - data) + " data bytes, the shape (" + shape +
                   ") of '" + image.dtype + "' needs " + std::to_string(count * element));
  image.values.resize(count);
  for (size_t i = 0; i < count; ++i)
    image.values[i] = Element(bytes.data() + data + i * element, image.dtype);
  return image;
}

void WriteNpyFloat32(const std::filesystem::path& file, int width, int height,
                     const std::vector<float>& values) {
  CheckSize(width, height, values.size());
  std::string bytes = Header("<f4", width, height);
  const size_t start = bytes.size();
  bytes.resize(start + 4 * values.size());
  std::memcpy(bytes.data() + start, values.data(), 4 * values.size());
  WriteFileAtomic(file, bytes);
}

void WriteNpyUint16(const std::filesystem::path& file, int width, int height,
                    const std::vector<uint16_t>& values) {
  CheckSize(width, height, values.size());
  std::string bytes = Header("<u2", width, height);
  const size_t start = bytes.size();
  bytes.resize(start + 2 * values.size());
  std::memcpy(bytes.data() + start, values.data(), 2 * values.size());
  WriteFileAtomic(file, bytes);
}

}  // namespace wts
