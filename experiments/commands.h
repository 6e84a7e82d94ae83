#pragma once
// Subcommands of the `wts` program. Each registers its options on the CLI11 app and returns a runner that
// is called after parsing; runners throw InputError / IoError for bad input, which main() turns into one
// line on stderr and exit code 2.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

namespace wts::cli {

using Runner = std::function<void()>;

Runner AddSceneCommand(CLI::App& app);
Runner AddRobotCommand(CLI::App& app);
Runner AddPlanCommand(CLI::App& app);
Runner AddViewsCommand(CLI::App& app);
Runner AddCollectCommand(CLI::App& app);  // wts collect: training rollouts -> HDF5 dataset
Runner AddEvalCommand(CLI::App& app);     // wts eval: evaluation episodes -> JSON lines
Runner AddTrainCommand(CLI::App& app);    // wts train: rollout datasets -> affordance model checkpoint
Runner AddScoreCommand(CLI::App& app);    // wts score: one configuration in a scene folder -> logit, d logit / d q
Runner AddMergeCommand(CLI::App& app);    // wts merge: shard outputs of collect (.h5) or eval (.jsonl) -> one
Runner AddDemoCommand(CLI::App& app);     // wts demo: one episode of the paper's method, its files and report
Runner AddMetricsCommand(CLI::App& app);  // wts metrics: checkpoints on held-out datasets -> ranking metrics

// --threads: 0 = every core (std::thread::hardware_concurrency(), at least 1).
inline int ResolveThreads(int threads) {
  return threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

// Runs job(jobs[k]) for every k on min(threads, jobs.size()) std::threads that pull the next k from an
// atomic counter (threads <= 1: on the calling thread). The first exception thrown by a job stops the
// others from starting new jobs (running ones finish) and is rethrown here after every worker has joined.
inline void ParallelFor(const std::vector<int>& jobs, int threads, const std::function<void(int)>& job) {
  std::atomic<size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::exception_ptr first;
  auto work = [&] {
    for (;;) {
      if (stop.load()) return;
      const size_t k = next.fetch_add(1);
      if (k >= jobs.size()) return;
      try {
        job(jobs[k]);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!first) first = std::current_exception();
        stop.store(true);
        return;
      }
    }
  };
  const size_t n = std::min(jobs.size(), static_cast<size_t>(std::max(1, threads)));
  if (n <= 1) {
    work();
  } else {
    std::vector<std::thread> workers;
    workers.reserve(n);
    try {
      for (size_t t = 0; t < n; ++t) workers.emplace_back(work);
    } catch (...) {  // could not start a thread: stop, join the started ones, report
      stop.store(true);
      for (std::thread& w : workers) w.join();
      throw;
    }
    for (std::thread& w : workers) w.join();
  }
  if (first) std::rethrow_exception(first);
}

// ---- --shard i/N (collect, eval) and wts merge ----------------------------------------------------------
// Shard i of N runs the indices k (scenes, episodes) with k % N == i; each index's result depends only on the
// flags and k, so the shards' outputs joined by `wts merge` equal the unsharded run's.
struct Shard {
  int index = 0;
  int count = 0;  // 0: no --shard (the whole run)
  bool active() const { return count > 0; }
  bool Has(int k) const { return count == 0 || k % count == index; }
  // How many of the indices 0..total-1 this shard runs.
  int Size(int total) const { return count == 0 ? total : (total > index ? (total - index + count - 1) / count : 0); }
  std::string ToString() const { return std::to_string(index) + "/" + std::to_string(count); }
};
// "i/N" with integers 0 <= i < N (N <= 100000). Throws InputError("--shard <text>: ...") otherwise.
Shard ParseShard(const std::string& text);
// A shard of `total` indices must run at least one: throws InputError naming --shard and `what` otherwise.
void CheckShardNotEmpty(const Shard& shard, int total, const std::string& what);

// Writes `bytes` to "<out>.tmp", fsyncs it, renames it to `out` and syncs the folder (eval_command.cpp).
// Throws IoError naming the file.
void WriteFinal(const std::filesystem::path& out, const std::string& bytes);

// What the eval summary needs of one episode line (EpisodeResult::ToJson).
struct EvalOutcome {
  bool success = false;
  std::string reason;
  double total_ms = -1;  // < 0: unknown
};
EvalOutcome EvalOutcomeOf(const std::string& episode_line);
// The eval summary JSON line (stdout of `wts eval`, and of `wts merge` of eval shards): the run's identity
// from its settings object (the .partial's {"eval_settings": {...}} value, as JSON text), the counts over
// `outcomes` (episode -> outcome; success_rate over outcomes.size()), then the run's facts.
struct EvalRunFacts {
  size_t resumed_episodes = 0;
  std::string out;
  int threads = 1;
  double seconds = 0;
};
std::string EvalSummaryLine(const std::string& settings_json, const std::map<int, EvalOutcome>& outcomes,
                            const EvalRunFacts& facts);

// The settings_json of a collect shard: the unsharded run's (CollectSettingsJson) with "shard": "i/N" added
// last, so that wts merge can strip it back byte for byte (merge_command.cpp).
std::string ShardSettingsJson(const std::string& settings_json, const Shard& shard);

}  // namespace wts::cli

namespace wts {
struct SceneRecord;
}

namespace wts::cli {

// Label counts of a collection's samples (the summary of wts collect, and of wts merge of collect shards).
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
// The summary JSON line of the finished dataset `out` (its fingerprint is read from the file), whose header
// has `skill` and `settings_json` (seed, env, scenes, configs_per_scene, and "shard" for a shard).
std::string CollectSummaryLine(const std::filesystem::path& out, const std::string& skill,
                               const std::string& settings_json, const CollectCounts& counts,
                               const CollectRunFacts& facts);

}  // namespace wts::cli
