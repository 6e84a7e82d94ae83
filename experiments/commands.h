#pragma once
// Subcommands of the `wts` program. Each registers its options on the CLI11 app and returns a runner that
// is called after parsing; runners throw InputError / IoError for bad input, which main() turns into one
// line on stderr and exit code 2.
#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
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

}  // namespace wts::cli
