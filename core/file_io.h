#pragma once
// Atomic file writes and whole-file reads. Nothing written is lost or left looking complete: every file is
// written under a temporary name in the same folder, synced to disk, renamed over the final name, and the
// folder synced so that the rename itself survives a crash.
#include <filesystem>
#include <functional>
#include <string>

namespace wts {

// Writes `bytes` to `file` atomically. Throws IoError("<file>: <reason>").
void WriteFileAtomic(const std::filesystem::path& file, const std::string& bytes);
// Calls writer(temporary_path), syncs the result, renames it over `file` and syncs the folder; removes the
// temporary on failure. Throws IoError("<file>: <reason>") when the sync or the rename fails.
void WriteAtomicWith(const std::filesystem::path& file,
                     const std::function<void(const std::filesystem::path&)>& writer);
// As WriteFileAtomic / WriteAtomicWith, but never replaces an existing `file`: the temporary is moved into
// place only if no file has that name (RenameNoReplace), so a finished output written by another process
// meanwhile is kept. Throws InputError("<file>: exists: ...") then, IoError for the other failures.
void WriteFileAtomicNew(const std::filesystem::path& file, const std::string& bytes);
void WriteAtomicNewWith(const std::filesystem::path& file,
                        const std::function<void(const std::filesystem::path&)>& writer);
// Renames `from` to `to` atomically unless `to` exists (renameat2 RENAME_NOREPLACE; where the file system
// cannot, link() then unlink() of `from`), and syncs the folder. Throws InputError("<to>: exists: ...") when
// `to` exists, IoError("<to>: ...") for the other failures; `from` is left in place on failure.
void RenameNoReplace(const std::filesystem::path& from, const std::filesystem::path& to);
// Flushes a closed file's contents to disk (before renaming it into place). Throws IoError naming it.
void SyncFile(const std::filesystem::path& file);
// Reads a whole file. Throws InputError("<file>: cannot read") if missing or unreadable.
std::string ReadFile(const std::filesystem::path& file);

}  // namespace wts
