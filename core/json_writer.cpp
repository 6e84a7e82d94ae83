// JSON object lines (see json_writer.h).
#include "core/json_writer.h"

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace wts {

std::string JsonString(std::string_view s) {
  const std::string dumped =
      nlohmann::json(std::string(s)).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  // nlohmann writes \b \t \n \f \r as two-character escapes; every control character is written as \u00xx
  // here. Every backslash in `dumped` starts an escape, so escapes are read two characters at a time.
  std::string out;
  out.reserve(dumped.size());
  for (size_t i = 0; i < dumped.size(); ++i) {
    if (dumped[i] != '\\' || i + 1 == dumped.size()) {
      out += dumped[i];
      continue;
    }
    const char e = dumped[++i];
    const char* control = e == 'b'   ? "\\u0008"
                          : e == 't' ? "\\u0009"
                          : e == 'n' ? "\\u000a"
                          : e == 'f' ? "\\u000c"
                          : e == 'r' ? "\\u000d"
                                     : nullptr;
    if (control) {
      out += control;
    } else {
      out += '\\';
      out += e;
    }
  }
  return out;
}

std::string JsonNumber(double v, JsonNumberFormat format) {
  if (!std::isfinite(v)) return "null";
  const char* pattern = format.fixed ? "%.*f" : "%.*g";
  const int n = std::snprintf(nullptr, 0, pattern, format.precision, v);
  std::string out(static_cast<size_t>(n), '\0');
  std::snprintf(out.data(), out.size() + 1, pattern, format.precision, v);
  return out;
}

JsonObjectWriter& JsonObjectWriter::String(std::string_view key, std::string_view value) {
  return Raw(key, JsonString(value));
}

JsonObjectWriter& JsonObjectWriter::Number(std::string_view key, double value, JsonNumberFormat format) {
  return Raw(key, JsonNumber(value, format));
}

JsonObjectWriter& JsonObjectWriter::Numbers(std::string_view key, std::span<const double> values,
                                            JsonNumberFormat format) {
  std::string array = "[";
  for (size_t i = 0; i < values.size(); ++i) array += (i ? "," : "") + JsonNumber(values[i], format);
  return Raw(key, array + "]");
}

JsonObjectWriter& JsonObjectWriter::Integers(std::string_view key, std::initializer_list<long long> values) {
  std::string array = "[";
  for (const long long v : values) array += (array.size() > 1 ? "," : "") + std::to_string(v);
  return Raw(key, array + "]");
}

JsonObjectWriter& JsonObjectWriter::Bool(std::string_view key, bool value) {
  return Raw(key, value ? "true" : "false");
}

JsonObjectWriter& JsonObjectWriter::Raw(std::string_view key, std::string_view json) {
  if (!body_.empty()) body_ += ',';
  body_ += JsonString(key);
  body_ += ':';
  body_ += json;
  return *this;
}

}  // namespace wts
