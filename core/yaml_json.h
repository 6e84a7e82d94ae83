#pragma once
// YAML files read as JSON values, so that one validating reader serves both (model settings, robot
// descriptions). Quoted scalars stay strings; plain ones become integers, numbers or booleans where they
// read as one.
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace wts {

// Throws IoError("<file>: cannot read ...") for a missing or unreadable file, InputError("<file>: ...") for
// text that is not YAML (with yaml-cpp's line and column).
nlohmann::json ReadYamlAsJson(const std::filesystem::path& file);
// The same for text; `source` names it in errors.
nlohmann::json ParseYamlAsJson(const std::string& text, const std::string& source);

}  // namespace wts
