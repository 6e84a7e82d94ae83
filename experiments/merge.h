#pragma once
// The code of `wts merge` (merge_command.cpp), for the commands that merge their own shards under mpirun
// (experiments/distributed.h).
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

namespace wts::cli {

enum class MergeKind { Eval, Collect };

// Joins the finished shard outputs `inputs` of one wts eval (.jsonl) or wts collect (.h5) run into the
// unsharded run's output `out`, which must not exist (held under an OutputLock throughout), and prints the
// unsharded run's summary line on stdout, with the run's facts: its seconds since `start` and its `threads`
// (wts merge: the merge's own, 1). Every problem is one InputError line naming the file.
void MergeShardOutputs(MergeKind kind, const std::filesystem::path& out,
                       const std::vector<std::string>& inputs, std::chrono::steady_clock::time_point start,
                       int threads);

}  // namespace wts::cli
