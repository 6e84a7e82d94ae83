#pragma once
// One-line JSON objects built field by field, for result lines and detail records. Strings are escaped
// (quote, backslash, control characters as \u00xx, UTF-8 passed through, invalid UTF-8 replaced by U+FFFD);
// numbers are printed with a fixed printf format chosen by the caller, non-finite numbers as null.
#include <concepts>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>

namespace wts {

// printf %.<precision>f (fixed) or %.<precision>g (general).
struct JsonNumberFormat {
  bool fixed = false;
  int precision = 17;
};
inline constexpr JsonNumberFormat kJsonRoundTrip{false, 17};  // %.17g: reads back as the same double

// `s` as a quoted JSON string.
std::string JsonString(std::string_view s);
// `v` in `format`; "null" for NaN or infinity.
std::string JsonNumber(double v, JsonNumberFormat format);

// Writes {"key":value,...} in the order the fields are added. Keys are escaped like strings.
class JsonObjectWriter {
 public:
  JsonObjectWriter& String(std::string_view key, std::string_view value);
  JsonObjectWriter& Number(std::string_view key, double value, JsonNumberFormat format);
  JsonObjectWriter& Numbers(std::string_view key, std::span<const double> values, JsonNumberFormat format);
  JsonObjectWriter& Integers(std::string_view key, std::initializer_list<long long> values);
  JsonObjectWriter& Bool(std::string_view key, bool value);
  // An already formatted JSON value (an object, an array), written as given.
  JsonObjectWriter& Raw(std::string_view key, std::string_view json);
  template <std::integral T>
  requires(!std::same_as<T, bool>) JsonObjectWriter& Integer(std::string_view key, T value) {
    return Raw(key, std::to_string(value));
  }
  // The object: "{" fields "}".
  std::string Finish() const { return "{" + body_ + "}"; }

 private:
  std::string body_;
};

}  // namespace wts
