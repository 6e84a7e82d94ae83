// Reading `wts eval` results (results_file.h).
#include "experiments/results_file.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/file_io.h"

namespace wts::cli {
namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

std::string ChecksumOf(const std::string& settings, const std::string& line) {
  uint64_t h = 1469598103934665603ull;
  auto add = [&h](unsigned char c) { h = (h ^ c) * 1099511628211ull; };
  for (char c : settings) add(static_cast<unsigned char>(c));
  add('\n');
  for (char c : line) add(static_cast<unsigned char>(c));
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

}  // namespace

std::string Sealed(const std::string& settings, const std::string& line) {
  return line + "\t" + ChecksumOf(settings, line);
}

namespace {

// The result line of a .partial line written by Sealed for `settings`; false when it has no checksum or the
// checksum does not match.
bool Unseal(const std::string& settings, const std::string& sealed, std::string* line) {
  const size_t tab = sealed.rfind('\t');
  if (tab == std::string::npos || sealed.size() - tab - 1 != 16) return false;
  *line = sealed.substr(0, tab);
  return sealed.compare(tab + 1, 16, ChecksumOf(settings, *line)) == 0;
}

// One line of the .partial (`where` names it) as JSON, and in *line the result line without its checksum
// (the settings line as it is). Sets *torn for an unparsable last line (a crash mid-write); throws
// InputError for a result line whose checksum does not match or an unparsable line before the last.
nlohmann::json ParsePartialLine(const std::string& settings, const std::string& raw, const std::string& where,
                                bool last, std::string* line, bool* torn) {
  *line = raw;
  nlohmann::json j = nlohmann::json::parse(raw, nullptr, /*allow_exceptions=*/false);
  if (j.is_object() && j.contains("eval_settings")) return j;
  const bool sealed = Unseal(settings, raw, line);
  j = nlohmann::json::parse(*line, nullptr, /*allow_exceptions=*/false);
  const bool object = !j.is_discarded() && j.is_object();
  if (!object && last) {
    *torn = true;
    return j;
  }
  if (!sealed)
    throw InputError(where +
                     ": checksum does not match (edited or from another run): delete it to start over");
  if (!object) throw InputError(where + ": not a JSON object: delete the file to start over");
  return j;
}

}  // namespace

std::map<int, std::string> ParsePartial(const std::string& text, const std::string& name,
                                        const std::string& settings, const PartialExpectation& a,
                                        size_t* intact) {
  const int episodes = a.episodes;
  const Shard& shard = a.shard;
  std::vector<std::string> lines;
  std::vector<size_t> starts;  // each line's first byte
  size_t begin = 0;
  while (begin < text.size()) {
    const size_t end = text.find('\n', begin);
    if (end == std::string::npos) break;  // no newline: the write of this line never finished
    starts.push_back(begin);
    lines.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  *intact = begin;
  std::map<int, std::string> results;
  for (size_t n = 0; n < lines.size(); ++n) {
    const std::string where = name + ": line " + std::to_string(n + 1);
    std::string line;
    bool torn = false;
    nlohmann::json j = ParsePartialLine(settings, lines[n], where, n + 1 == lines.size(), &line, &torn);
    if (torn) {
      *intact = starts[n];
      break;
    }
    if (j.contains("eval_settings")) {
      if (n != 0) throw InputError(where + ": settings line after results: delete the file to start over");
      if (lines[n] != settings)
        throw InputError(name + ": written by a run with other flags (" + lines[n] +
                         "): rerun with the same flags, or delete it to start over");
      continue;
    }
    if (n == 0)
      throw InputError(where +
                       ": not the settings line {\"eval_settings\": ...}: delete the file to start over");
    if (!j.contains("episode") || !j["episode"].is_number_integer())
      throw InputError(where + ": no integer \"episode\": delete the file to start over");
    for (const auto& [key, want] :
         {std::pair<std::string, nlohmann::json>{"method", a.method}, {"env", a.env}, {"task", a.skill}})
      if (j.contains(key) && j[key] != want)
        throw InputError(where + ": \"" + key + "\" is " + j[key].dump() + ", this run's is " + want.dump() +
                         ": rerun with the same flags, or delete the file to start over");
    const nlohmann::json& episode = j["episode"];
    const bool inside = IsEpisodeOf(episode, episodes);
    if (!inside)
      throw InputError(where + ": episode " + episode.dump() + " outside 0.." + std::to_string(episodes - 1) +
                       " (--episodes " + std::to_string(episodes) + "): delete the file to start over");
    const int e = episode.get<int>();
    if (!shard.Has(e))
      throw InputError(where + ": episode " + std::to_string(e) + " is not in --shard " + shard.ToString() +
                       ": delete the file to start over");
    if (results.count(e))
      throw InputError(where + ": episode " + std::to_string(e) +
                       " appears twice: delete the file to start over");
    results[e] = line;
  }
  if (*intact == 0) throw InputError(name + ": no settings line: delete the file to start over");
  return results;
}

std::map<int, std::string> ReadPartial(const fs::path& partial, const std::string& settings,
                                       const PartialExpectation& expect) {
  const std::string text = ReadFile(partial);
  size_t intact = 0;
  std::map<int, std::string> results = ParsePartial(text, partial.string(), settings, expect, &intact);
  if (intact < text.size()) WriteFileAtomic(partial, text.substr(0, intact));  // without the torn line
  return results;
}

ordered_json EpisodeLineOf(const std::string& text, const std::string& file, int episode) {
  int64_t lo = 0, hi = 0;
  bool any = false;
  int n = 0;
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(begin, end - begin);
    begin = end + 1;
    ++n;
    if (line.empty()) continue;
    ordered_json j = ordered_json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || !j.is_object())
      throw InputError(file + ": line " + std::to_string(n) + ": not a JSON object");
    if (j.contains("eval_settings")) continue;
    if (!j.contains("episode") || !j["episode"].is_number_integer() || !j.contains("method") ||
        !j.contains("env") || !j.contains("task"))
      throw InputError(file + ": line " + std::to_string(n) +
                       ": not a wts eval result (method, env, task, episode)");
    const ordered_json& ej = j["episode"];
    const int64_t e = ej.is_number_unsigned()
                          ? static_cast<int64_t>(std::min<uint64_t>(ej.get<uint64_t>(), INT64_MAX))
                          : ej.get<int64_t>();
    if (e == episode) return j;
    lo = any ? std::min(lo, e) : e;
    hi = any ? std::max(hi, e) : e;
    any = true;
  }
  throw InputError(
      "--episode " + std::to_string(episode) + ": " + file + " has no such episode" +
      (!any ? " (no results)" : " (episodes " + std::to_string(lo) + ".." + std::to_string(hi) + ")"));
}

ordered_json EpisodeLine(const std::string& file, int episode) {
  return EpisodeLineOf(ReadFile(file), file, episode);
}

PartialLog::PartialLog(const std::filesystem::path& path, const std::string& settings)
    : path_(path), settings_(settings) {
  file_ = std::fopen(path.c_str(), "ab");
  if (!file_) throw IoError(path.string() + ": cannot open for appending: " + std::strerror(errno));
}

PartialLog::~PartialLog() {
  if (file_) std::fclose(file_);
}

void PartialLog::Append(const std::string& line) {
  const std::string bytes = Sealed(settings_, line) + "\n";
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size() || std::fflush(file_) != 0)
    throw IoError(path_.string() + ": write failed: " + std::strerror(errno));
  if (::fsync(::fileno(file_)) != 0)
    throw IoError(path_.string() + ": fsync failed: " + std::strerror(errno));
}

void PartialLog::Close() {
  FILE* f = file_;
  file_ = nullptr;
  if (f && std::fclose(f) != 0) throw IoError(path_.string() + ": close failed: " + std::strerror(errno));
}

}  // namespace wts::cli
