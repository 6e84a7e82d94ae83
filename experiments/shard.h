#pragma once
// --shard i/N (collect, eval) and what `wts merge` checks of it. Shard i of N runs the indices k (scenes,
// episodes) with k % N == i; each index's result depends only on the flags and k, so the shards' outputs
// joined by `wts merge` equal the unsharded run's.
#include <string>

namespace wts::cli {

struct Shard {
  int index = 0;
  int count = 0;  // 0: no --shard (the whole run)
  bool active() const { return count > 0; }
  bool Has(int k) const { return count == 0 || k % count == index; }
  // How many of the indices 0..total-1 this shard runs.
  int Size(int total) const {
    return count == 0 ? total : (total > index ? (total - index + count - 1) / count : 0);
  }
  std::string ToString() const { return std::to_string(index) + "/" + std::to_string(count); }
};
// "i/N" with integers 0 <= i < N (N <= 100000). Throws InputError("--shard <text>: ...") otherwise.
Shard ParseShard(const std::string& text);
// A shard of `total` indices must run at least one: throws InputError naming --shard and `what` otherwise.
void CheckShardNotEmpty(const Shard& shard, int total, const std::string& what);

// The settings_json of a collect shard: the unsharded run's (CollectSettingsJson) with "shard": "i/N" added
// last, so that wts merge can strip it back byte for byte (merge_command.cpp).
std::string ShardSettingsJson(const std::string& settings_json, const Shard& shard);

}  // namespace wts::cli
