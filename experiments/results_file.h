#pragma once
// Reading `wts eval` results: the checksummed lines of a run's "<out>.partial" (resume) and one episode's
// line of a finished results file (`wts view --results`). Every line is checked before it is trusted; each
// error is an InputError naming the file and line.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "experiments/shard.h"

namespace wts::cli {

// A result line as the .partial holds it: the line, a tab and the 16-hex-digit FNV-1a hash of the settings
// line, a newline byte and the result line. The hash ties each line to its bytes and to its run's settings.
std::string Sealed(const std::string& settings, const std::string& line);

// Appends result lines to a .partial, each sealed with its checksum (Sealed), flushed and synced before
// Append returns (a line on disk survives a crash). Not thread-safe by itself. IoError naming the file.
class PartialLog {
 public:
  PartialLog(const std::filesystem::path& path, const std::string& settings);
  ~PartialLog();
  PartialLog(const PartialLog&) = delete;
  PartialLog& operator=(const PartialLog&) = delete;
  void Append(const std::string& line);
  void Close();

 private:
  std::filesystem::path path_;
  std::string settings_;
  FILE* file_ = nullptr;
};

// Whether `episode` (a JSON integer, of any nlohmann::basic_json) is in 0..episodes-1, compared at 64 bits:
// 4294967297 is not episode 1.
template <class JsonT>
bool IsEpisodeOf(const JsonT& episode, int episodes) {
  return episode.is_number_unsigned()
             ? episode.template get<uint64_t>() < static_cast<uint64_t>(std::max(episodes, 0))
             : episode.template get<int64_t>() >= 0 && episode.template get<int64_t>() < episodes;
}

// What a resumed run expects of its .partial's result lines.
struct PartialExpectation {
  std::string method;
  std::string skill;  // the lines' "task"
  int env = 0;
  int episodes = 0;  // every "episode" is in 0..episodes-1 and in `shard`
  Shard shard;
};

// The results already in `partial` (the text of the file at that path): episode -> line (without its
// checksum). The first line must be `settings`. A truncated last line (a crash mid-write) is dropped:
// *intact is the length of the text before it (the whole text when nothing is dropped). Throws InputError for
// a .partial of another run (settings line, a line's checksum, or a result's method, env or task), a line
// that is not a result, an episode outside the run, a repeated episode, or a corrupt or edited line before
// the last.
std::map<int, std::string> ParsePartial(const std::string& text, const std::string& partial,
                                        const std::string& settings, const PartialExpectation& expect,
                                        size_t* intact);

// ParsePartial of the file; rewrites it atomically without a dropped last line.
std::map<int, std::string> ReadPartial(const std::filesystem::path& partial, const std::string& settings,
                                       const PartialExpectation& expect);

// Episode `episode`'s line of a finished `wts eval` results file (a shard's settings line skipped); `text` is
// the file's content. InputError naming the file and line for a line that is not a result, or naming
// --episode when the file has no such episode.
nlohmann::ordered_json EpisodeLineOf(const std::string& text, const std::string& file, int episode);
nlohmann::ordered_json EpisodeLine(const std::string& file, int episode);

}  // namespace wts::cli
