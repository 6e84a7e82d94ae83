#include "core/file_io.h"

#include <fcntl.h>
#include <stdio.h>  // renameat2
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace wts {
namespace fs = std::filesystem;

namespace {

// Unique temporary sibling of `file`: same folder (so rename is atomic), hidden, never a final name.
fs::path TemporaryFor(const fs::path& file) {
  static std::atomic<uint64_t> counter{0};
  const fs::path dir = file.has_parent_path() ? file.parent_path() : fs::path(".");
  return dir / ("." + file.filename().string() + ".tmp" + std::to_string(::getpid()) + "_" +
                std::to_string(counter.fetch_add(1)));
}

// Flushes `path`'s contents to disk, errors naming `file`.
void SyncAs(const fs::path& path, const fs::path& file) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) throw IoError(file.string() + ": cannot open to sync: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw IoError(file.string() + ": fsync failed: " + std::strerror(err));
}

// Flushes a folder's entries (the rename) to disk; best effort: some file systems cannot sync a folder.
void SyncFolder(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// Writes through a temporary, syncs it, then `place`(temporary) moves it to `file` (and syncs the folder);
// removes the temporary on failure.
void WriteThroughTemporary(const fs::path& file, const std::function<void(const fs::path&)>& writer,
                           const std::function<void(const fs::path&)>& place) {
  const fs::path tmp = TemporaryFor(file);
  try {
    writer(tmp);
    SyncAs(tmp, file);
    place(tmp);
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

fs::path FolderOf(const fs::path& file) {
  return file.has_parent_path() ? file.parent_path() : fs::path(".");
}

void WriteBytes(const fs::path& file, const fs::path& tmp, const std::string& bytes) {
  std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
  if (!out) throw IoError(file.string() + ": cannot open for writing: " + std::strerror(errno));
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw IoError(file.string() + ": write failed: " + std::strerror(errno));
}

[[noreturn]] void ThrowExists(const fs::path& to) {
  throw InputError(to.string() + ": exists (written meanwhile by another program): not replaced");
}

// link() + unlink(): for file systems without RENAME_NOREPLACE. link() never replaces an existing name.
void LinkThenUnlink(const fs::path& from, const fs::path& to) {
  if (::link(from.c_str(), to.c_str()) != 0) {
    if (errno == EEXIST) ThrowExists(to);
    throw IoError(to.string() + ": cannot move " + from.string() + " into place: " + std::strerror(errno));
  }
  if (::unlink(from.c_str()) != 0)
    throw IoError(from.string() + ": cannot remove after linking it to " + to.string() + ": " +
                  std::strerror(errno));
}

}  // namespace

void WriteAtomicWith(const fs::path& file, const std::function<void(const fs::path&)>& writer) {
  WriteThroughTemporary(file, writer, [&](const fs::path& tmp) {
    std::error_code ec;
    fs::rename(tmp, file, ec);
    if (ec) throw IoError(file.string() + ": cannot rename into place: " + ec.message());
    SyncFolder(FolderOf(file));
  });
}

void WriteFileAtomic(const fs::path& file, const std::string& bytes) {
  WriteAtomicWith(file, [&](const fs::path& tmp) { WriteBytes(file, tmp, bytes); });
}

void RenameNoReplace(const fs::path& from, const fs::path& to) {
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) != 0) {
    const int err = errno;
    if (err == EEXIST) ThrowExists(to);
    if (err != EINVAL && err != ENOSYS)  // EINVAL, ENOSYS: the file system or kernel cannot refuse to replace
      throw IoError(to.string() + ": cannot rename " + from.string() + " into place: " + std::strerror(err));
    LinkThenUnlink(from, to);
  }
  SyncFolder(FolderOf(to));
}

void SyncFile(const fs::path& file) {
  SyncAs(file, file);
}

void WriteAtomicNewWith(const fs::path& file, const std::function<void(const fs::path&)>& writer) {
  WriteThroughTemporary(file, writer, [&](const fs::path& tmp) { RenameNoReplace(tmp, file); });
}

void WriteFileAtomicNew(const fs::path& file, const std::string& bytes) {
  WriteAtomicNewWith(file, [&](const fs::path& tmp) { WriteBytes(file, tmp, bytes); });
}

std::string ReadFile(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot read (" + std::strerror(errno) + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace wts
