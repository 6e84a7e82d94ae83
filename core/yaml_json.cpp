#include "core/yaml_json.h"

#include <yaml-cpp/yaml.h>

#include "core/error.h"
#include "core/file_io.h"

namespace wts {
namespace {

nlohmann::json ToJson(const YAML::Node& n, const std::string& where) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      return nullptr;
    case YAML::NodeType::Scalar: {
      const std::string s = n.Scalar();
      if (n.Tag() == "!") return s;  // quoted
      long long i = 0;
      double d = 0;
      bool b = false;
      if (YAML::convert<long long>::decode(n, i)) return i;
      if (YAML::convert<double>::decode(n, d)) return d;
      if (YAML::convert<bool>::decode(n, b)) return b;
      return s;
    }
    case YAML::NodeType::Sequence: {
      nlohmann::json a = nlohmann::json::array();
      for (std::size_t k = 0; k < n.size(); ++k) a.push_back(ToJson(n[k], where));
      return a;
    }
    case YAML::NodeType::Map: {
      nlohmann::json o = nlohmann::json::object();
      for (const auto& kv : n) o[kv.first.as<std::string>()] = ToJson(kv.second, where);
      return o;
    }
  }
  throw InputError(where + ": unsupported YAML node");
}

}  // namespace

nlohmann::json ParseYamlAsJson(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const std::exception& e) {
    throw InputError(source + ": not YAML: " + e.what());
  }
  try {
    return ToJson(root, source);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(source + ": " + e.what());
  }
}

nlohmann::json ReadYamlAsJson(const std::filesystem::path& file) {
  std::string text;
  try {
    text = ReadFile(file);
  } catch (const InputError& e) {
    throw IoError(e.what());
  }
  return ParseYamlAsJson(text, file.string());
}

}  // namespace wts
