#include "experiments/shard.h"

#include <stdexcept>

#include "core/error.h"

namespace wts::cli {

Shard ParseShard(const std::string& text) {
  const std::string why =
      "--shard " + text + ": expected i/N with integers 0 <= i < N (shard i of N, 0-based)";
  const size_t slash = text.find('/');
  if (slash == std::string::npos) throw InputError(why);
  auto number = [&](const std::string& part) {
    if (part.empty() || part.size() > 6 || part.find_first_not_of("0123456789") != std::string::npos)
      throw InputError(why);
    return std::stoi(part);
  };
  Shard s;
  s.index = number(text.substr(0, slash));
  s.count = number(text.substr(slash + 1));
  if (s.count < 1 || s.count > 100000 || s.index >= s.count) throw InputError(why);
  return s;
}

void CheckShardNotEmpty(const Shard& shard, int total, const std::string& what) {
  if (shard.active() && shard.Size(total) == 0)
    throw InputError("--shard " + shard.ToString() + ": no index k < " + std::to_string(total) + " (" + what +
                     " " + std::to_string(total) + ") has k % " + std::to_string(shard.count) + " == " +
                     std::to_string(shard.index) + ": use at most " + std::to_string(total) + " shards");
}

std::string ShardSettingsJson(const std::string& settings_json, const Shard& shard) {
  if (settings_json.size() < 2 || settings_json.back() != '}')
    throw std::logic_error("ShardSettingsJson: not a JSON object: " + settings_json);
  const bool empty = settings_json.find_first_not_of(" \t\n", 1) == settings_json.size() - 1;
  return settings_json.substr(0, settings_json.size() - 1) + (empty ? "" : ",") + "\"shard\":\"" +
         shard.ToString() + "\"}";
}

}  // namespace wts::cli
