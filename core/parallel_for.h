#pragma once
// The one parallel loop of wts: jobs pulled from an atomic counter by a fixed set of std::threads. Work is
// keyed by the job index, never by the thread, so results do not depend on the thread count.
#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace wts {

// A thread count from a --threads flag: 0 = every core (std::thread::hardware_concurrency(), at least 1).
inline int ResolveThreads(int threads) {
  return threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

// Runs job(k, thread) for every k in [0, n) on min(threads, n) std::threads that pull the next k from an
// atomic counter (one thread or fewer: on the calling thread, in order). `thread` in [0, min(threads, n))
// indexes per-thread buffers. The first exception thrown by a job stops the others from starting new jobs
// (running ones finish) and is rethrown here after every worker has joined; so is a failure to start a
// thread.
inline void ParallelFor(int n, int threads, const std::function<void(int k, int thread)>& job) {
  std::atomic<int> next{0};
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::exception_ptr first;
  auto work = [&](int thread) {
    for (;;) {
      if (stop.load()) return;
      const int k = next.fetch_add(1);
      if (k >= n) return;
      try {
        job(k, thread);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!first) first = std::current_exception();
        stop.store(true);
        return;
      }
    }
  };
  const int t = std::min(n, std::max(1, threads));
  if (t <= 1) {
    work(0);
  } else {
    std::vector<std::thread> workers;
    workers.reserve(static_cast<size_t>(t));
    try {
      for (int i = 0; i < t; ++i) workers.emplace_back(work, i);
    } catch (...) {  // could not start a thread: stop, join the started ones, report
      stop.store(true);
      for (std::thread& w : workers) w.join();
      throw;
    }
    for (std::thread& w : workers) w.join();
  }
  if (first) std::rethrow_exception(first);
}

// Runs job(jobs[k]) for every k: ParallelFor over a list of job ids.
inline void ParallelFor(const std::vector<int>& jobs, int threads, const std::function<void(int)>& job) {
  ParallelFor(static_cast<int>(jobs.size()), threads, [&](int k, int) { job(jobs[static_cast<size_t>(k)]); });
}

}  // namespace wts
