#include "core/output_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "core/error.h"

namespace wts {
namespace fs = std::filesystem;

namespace {

// The pid the owner wrote into the lock file, or "unknown" (unreadable, or still not written after ~50 ms:
// the owner writes it just after taking the lock).
std::string OwnerPid(int fd) {
  for (int attempt = 0; attempt < 10; ++attempt) {
    char buf[32] = {};
    const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
    std::string pid;
    for (ssize_t i = 0; i < n && buf[i] >= '0' && buf[i] <= '9'; ++i) pid += buf[i];
    if (n > 0 && buf[n - 1] == '\n' && !pid.empty()) return pid;
    ::usleep(5000);
  }
  return "unknown";
}

// True when `fd` is still the file named `path`: an owner removes the lock file before releasing it, so a
// lock taken on a removed file owns nothing and is retried on the file that name now holds.
bool StillNamed(int fd, const fs::path& path) {
  struct stat held {
  }, named{};
  if (::fstat(fd, &held) != 0 || ::stat(path.c_str(), &named) != 0) return false;
  return held.st_dev == named.st_dev && held.st_ino == named.st_ino;
}

[[noreturn]] void Fail(const fs::path& lock, const std::string& what, int err) {
  throw IoError(lock.string() + ": " + what + ": " + std::strerror(err));
}

}  // namespace

OutputLock::OutputLock(const fs::path& out) : lock_path_(out.string() + ".lock") {
  for (int attempt = 0;; ++attempt) {
    const int fd = ::open(lock_path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) Fail(lock_path_, "cannot create", errno);
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      const std::string pid = err == EWOULDBLOCK ? OwnerPid(fd) : "";
      ::close(fd);
      if (err == EWOULDBLOCK)
        throw InputError(out.string() + ": another run (pid " + pid + ") is writing it");
      Fail(lock_path_, "cannot lock", err);
    }
    if (!StillNamed(fd, lock_path_)) {  // the previous owner removed it between our open and flock
      ::close(fd);
      if (attempt < 100) continue;
      Fail(lock_path_, "keeps being removed while locking", EAGAIN);
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd, 0) != 0 ||
        ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
      const int err = errno;
      ::unlink(lock_path_.c_str());
      ::close(fd);
      Fail(lock_path_, "cannot write the pid", err);
    }
    fd_ = fd;
    return;
  }
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  ::unlink(lock_path_.c_str());  // while still held: a run waiting on this file retries on a new one
  ::close(fd_);
}

}  // namespace wts
