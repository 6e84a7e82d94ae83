#pragma once
// Exclusive ownership of an output file for the whole of a run: two runs writing the same output (its
// .partial, its final rename) would lose one run's results or replace a finished file, so the second is
// refused while the first runs. The lock is an exclusive, non-blocking flock on "<out>.lock" (created if
// absent), holding the owner's pid; it is released, and the lock file removed, when the OutputLock is
// destroyed (and by the kernel if the process dies: a stale lock file is taken over by the next run).
#include <filesystem>

namespace wts {

class OutputLock {
 public:
  // Takes the lock of `out`. Throws InputError("<out>: another run (pid N) is writing it") when another
  // process holds it, IoError("<out>.lock: <reason>") when the lock file cannot be created or written.
  explicit OutputLock(const std::filesystem::path& out);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

  const std::filesystem::path& lock_path() const { return lock_path_; }

 private:
  std::filesystem::path lock_path_;
  int fd_ = -1;
};

}  // namespace wts
