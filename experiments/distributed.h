#pragma once
// `mpirun -n N wts collect|eval ...`: the run's indices 0..K-1 (scenes, episodes) as B = min(K, 1024) blocks,
// block j being the shard j/B of --shard (the indices k with k % B == j), written to <out>.parts/j-of-B<ext>
// as the shard run writes it (.partial, resumable). Rank r runs the blocks j with j % N == r, one after the
// other, skipping a block whose file is finished; then every rank waits for the others, and rank 0 joins the
// blocks with wts merge's code into <out> and removes <out>.parts. B depends on K only, not on N: a run
// stopped part way (a rank killed, the job's time up) resumes from its finished and .partial blocks with any
// number of ranks. The output equals the single-process run's, because each index's result depends only on
// the flags and the index (experiments/shard.h).
//
// Load balance: a block is an interleaved sample of the run (every B-th index), so blocks cost about the same
// although units differ by an order of magnitude; ranks get floor or ceil(B/N) blocks.
#include <chrono>
#include <filesystem>
#include <functional>
#include <string>

#include "experiments/merge.h"
#include "experiments/shard.h"

namespace wts::cli {

constexpr int kMaxBlocks = 1024;

// The number of blocks of a run of `total` indices.
inline int BlockCount(int total) {
  return total < kMaxBlocks ? total : kMaxBlocks;
}

// Runs this rank's blocks (run_block(shard, file) for each one whose file does not exist yet), waits for
// every rank, then on rank 0 merges the blocks into `out` (prints the run's summary line) and removes the
// parts folder. `ext` is the blocks' extension (".h5", ".jsonl"). Throws InputError when `out` exists.
void RunBlocks(MergeKind kind, int total, const std::filesystem::path& out, const std::string& ext,
               std::chrono::steady_clock::time_point start, int threads,
               const std::function<void(const Shard& block, const std::filesystem::path& file)>& run_block);

}  // namespace wts::cli
