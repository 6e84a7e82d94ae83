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
// Reads a whole file. Throws InputError("<file>: cannot read") if missing or unreadable.
std::string ReadFile(const std::filesystem::path& file);

}  // namespace wts
