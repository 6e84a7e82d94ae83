#pragma once
// The summary JSON lines of runs: `wts eval` (and `wts merge` of eval shards) and `wts collect` (and `wts
// merge` of collect shards). Each is one line on stdout, printed last.
#include <cstddef>
#include <filesystem>
#include <map>
#include <string>

namespace wts {
struct SceneRecord;
}

namespace wts::cli {

// ---- eval -------------------------------------------------------------------------------------------------
// What the eval summary needs of one episode line (EpisodeResult::ToJson).
struct EvalOutcome {
  bool success = false;
  std::string reason;
  double total_ms = -1;  // < 0: unknown
};
EvalOutcome EvalOutcomeOf(const std::string& episode_line);
struct EvalRunFacts {
  size_t resumed_episodes = 0;
  std::string out;
  int threads = 1;
  double seconds = 0;
};
// The eval summary line: the run's identity from its settings object (the .partial's {"eval_settings": {...}}
// value, as JSON text), the counts over `outcomes` (episode -> outcome; success_rate over outcomes.size()),
// then the run's facts.
std::string EvalSummaryLine(const std::string& settings_json, const std::map<int, EvalOutcome>& outcomes,
                            const EvalRunFacts& facts);

// ---- collect ----------------------------------------------------------------------------------------------
// Label counts of a collection's samples.
struct CollectCounts {
  long samples = 0, positives = 0, negatives = 0, extra_negatives = 0;
  std::map<std::string, long> reasons;  // over the negatives; "" is reported as "unknown"
  void Add(const SceneRecord& record);
  void Add(const CollectCounts& c);
};
struct CollectRunFacts {
  size_t resumed_scenes = 0;
  int dropped_incomplete = 0;
  int threads = 1;
  double seconds = 0;
};
// The summary line of the finished dataset `out` (its fingerprint is read from the file), whose header has
// `skill` and `settings_json` (seed, env, scenes, configs_per_scene, and "shard" for a shard).
std::string CollectSummaryLine(const std::filesystem::path& out, const std::string& skill,
                               const std::string& settings_json, const CollectCounts& counts,
                               const CollectRunFacts& facts);

}  // namespace wts::cli
