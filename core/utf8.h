#pragma once
// Text checks for what wts hands to libraries that assume well-formed text: TinyXML steps over the end of its
// buffer on a truncated UTF-8 sequence, nlohmann's dump throws on invalid UTF-8.
#include <cstddef>
#include <string_view>

namespace wts {

// The offset of the first byte that does not begin a well-formed UTF-8 sequence (RFC 3629: no overlong
// forms, no surrogates, nothing above U+10FFFF) or is a NUL; npos when the whole text is well formed.
inline std::size_t FirstInvalidUtf8(std::string_view text) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  const auto continuation = [&](std::size_t i) { return i < text.size() && (byte(i) & 0xC0) == 0x80; };
  std::size_t i = 0;
  while (i < text.size()) {
    const unsigned c = byte(i);
    std::size_t n = 0;  // continuation bytes
    if (c == 0) return i;
    if (c < 0x80)
      n = 0;
    else if (c >= 0xC2 && c <= 0xDF)
      n = 1;
    else if (c >= 0xE0 && c <= 0xEF)
      n = 2;
    else if (c >= 0xF0 && c <= 0xF4)
      n = 3;
    else
      return i;
    for (std::size_t k = 1; k <= n; ++k)
      if (!continuation(i + k)) return i;
    if (n >= 2) {  // the second byte's range rules out overlong forms, surrogates and code points > U+10FFFF
      const unsigned d = byte(i + 1);
      if ((c == 0xE0 && d < 0xA0) || (c == 0xED && d > 0x9F) || (c == 0xF0 && d < 0x90) ||
          (c == 0xF4 && d > 0x8F))
        return i;
    }
    i += n + 1;
  }
  return std::string_view::npos;
}

inline bool IsUtf8(std::string_view text) {
  return FirstInvalidUtf8(text) == std::string_view::npos;
}

}  // namespace wts
