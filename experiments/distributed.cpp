#include "experiments/distributed.h"

#include <cstdio>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/mpi.h"
#include "core/stopwatch.h"

namespace wts::cli {
namespace fs = std::filesystem;

void RunBlocks(MergeKind kind, int total, const fs::path& out, const std::string& ext,
               std::chrono::steady_clock::time_point start, int threads,
               const std::function<void(const Shard& block, const fs::path& file)>& run_block) {
  if (fs::exists(out))
    throw InputError("--out " + out.string() + " exists: delete it or choose another --out");
  const int blocks = BlockCount(total);
  const fs::path dir = out.string() + ".parts";
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IoError(dir.string() + ": cannot create: " + ec.message());
  std::vector<std::string> files;
  for (int j = 0; j < blocks; ++j)
    files.push_back((dir / (std::to_string(j) + "-of-" + std::to_string(blocks) + ext)).string());
  const int rank = mpi::Rank(), ranks = mpi::Size();
  int finished = 0;
  for (int j = rank; j < blocks; j += ranks) {
    if (fs::exists(files[static_cast<size_t>(j)])) {
      ++finished;
      continue;
    }
    run_block(Shard{j, blocks}, files[static_cast<size_t>(j)]);
  }
  if (finished > 0)
    std::fprintf(stderr, "wts (%s): %d of its blocks were finished already\n", mpi::RankLabel().c_str(),
                 finished);
  const auto t_wait = std::chrono::steady_clock::now();
  mpi::Barrier();
  const double waited = MsSince(t_wait) / 1000.0;
  std::fprintf(stderr, "wts (%s): blocks done after %.2f s, then %.2f s waiting for the other ranks\n",
               mpi::RankLabel().c_str(), MsSince(start) / 1000.0 - waited, waited);
  if (rank != 0) return;
  const auto t_merge = std::chrono::steady_clock::now();
  MergeShardOutputs(kind, out, files, start, threads);
  fs::remove_all(dir, ec);
  if (ec) throw IoError(dir.string() + ": cannot remove: " + ec.message());
  std::fprintf(stderr, "wts (%s): merged %d blocks in %.2f s\n", mpi::RankLabel().c_str(), blocks,
               MsSince(t_merge) / 1000.0);
}

}  // namespace wts::cli
