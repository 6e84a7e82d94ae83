// wts merge --out FILE IN1 IN2 ...
// Joins the outputs of a run split with --shard i/N into the unsharded run's output:
//   .jsonl (wts eval --shard): every input is a finished shard (its first line the settings line with
//     "shard"), all with the same settings apart from the shard, the shards exactly 0..N-1 once each, each
//     holding exactly its episodes k % N == i of 0..K-1. Writes the episode lines sorted by episode (no
//     settings line: the unsharded <out> has none) to FILE atomically, never replacing an existing file
//     (core/file_io.h WriteFileAtomicNew), and prints the summary JSON line the unsharded `wts eval` prints
//     (EvalSummaryLine; threads 1, resumed 0).
//   .h5 (wts collect --shard): the same checks on the datasets' headers (equal apart from "shard" in
//     settings_json) and scene counts, then the dataset of the unsharded run: scene k from shard k % N (its
//     scene k / N, checked against the scene seed of k), header settings_json without the shard. Written like
//     collect's (FILE.partial, resumable, renamed on Finish); prints collect's summary line.
// FILE must not exist; the run owns it throughout (core/output_lock.h: a second run on the same --out is
// refused while the first runs); every problem is one InputError line naming the file and what is wrong.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/bounds.h"
#include "core/error.h"
#include "core/file_io.h"
#include "core/output_lock.h"
#include "core/stopwatch.h"
#include "experiments/commands.h"
#include "experiments/merge.h"
#include "experiments/results_file.h"
#include "experiments/run_summary.h"
#include "experiments/shard.h"
#include "sim/dataset.h"
#include "sim/episode.h"

namespace wts::cli {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

// The first top-level key whose value differs between two settings objects ("" if none).
std::string FirstDifference(const Json& a, const Json& b) {
  for (const auto& [key, value] : a.items())
    if (!b.contains(key) || b[key] != value) return key;
  for (const auto& [key, value] : b.items())
    if (!a.contains(key)) return key;
  return "";
}

std::string Show(const Json& settings, const std::string& key) {
  return settings.contains(key) ? settings[key].dump() : std::string("absent");
}

// One input's shard, checked against the first input's settings (`base`, without the shard) and against the
// shards seen so far (by_index: shard index -> input number). Sets *base from the first input.
Shard CheckShard(const std::string& name, Json settings, size_t input, const std::vector<std::string>& inputs,
                 Json* base, std::map<int, size_t>* by_index, int* count) {
  if (!settings.is_object() || !settings.contains("shard") || !settings["shard"].is_string())
    throw InputError(name + ": its settings have no \"shard\": not the output of a --shard run");
  Shard shard;
  try {
    shard = ParseShard(settings["shard"].get<std::string>());
  } catch (const InputError&) {
    throw InputError(name + ": \"shard\" " + settings["shard"].dump() + " is not i/N");
  }
  settings.erase("shard");
  if (input == 0) {
    *base = settings;
    *count = shard.count;
  } else {
    const std::string key = FirstDifference(*base, settings);
    if (!key.empty())
      throw InputError(name + ": settings differ from " + inputs[0] + "'s apart from the shard: \"" + key +
                       "\" is " + Show(settings, key) + " here, " + Show(*base, key) + " there");
    if (shard.count != *count)
      throw InputError(name + ": shard " + shard.ToString() + " of " + std::to_string(shard.count) +
                       ", but " + inputs[0] + " is one of " + std::to_string(*count));
  }
  if (by_index->count(shard.index))
    throw InputError(name + ": shard " + shard.ToString() + " given twice (also " +
                     inputs[by_index->at(shard.index)] + ")");
  (*by_index)[shard.index] = input;
  return shard;
}

void CheckEveryShard(const std::map<int, size_t>& by_index, int count) {
  for (int i = 0; i < count; ++i)
    if (!by_index.count(i))
      throw InputError("shard " + std::to_string(i) + "/" + std::to_string(count) +
                       " missing: give every shard 0.." + std::to_string(count - 1) + " of the run once");
}

// ---- eval shards (.jsonl) -------------------------------------------------------------------------------
void MergeEval(const fs::path& out, const std::vector<std::string>& inputs,
               std::chrono::steady_clock::time_point t0, int threads) {
  Json base;
  std::map<int, size_t> by_index;
  int count = 0;
  std::map<int, std::string> lines;  // episode -> its line, from every shard
  std::map<int, EvalOutcome> outcomes;
  for (size_t n = 0; n < inputs.size(); ++n) {
    const std::string& name = inputs[n];
    const std::string text = ReadFile(name);
    if (text.empty() || text.back() != '\n')
      throw InputError(name + ": does not end with a newline: not a finished wts eval output (a .partial?)");
    std::vector<std::string> file_lines;
    for (size_t begin = 0; begin < text.size();) {
      const size_t end = text.find('\n', begin);
      file_lines.push_back(text.substr(begin, end - begin));
      begin = end + 1;
    }
    const Json first = Json::parse(file_lines[0], nullptr, /*allow_exceptions=*/false);
    if (!first.is_object() || !first.contains("eval_settings"))
      throw InputError(name + ": line 1 is not {\"eval_settings\": ...}: not the output of wts eval --shard");
    const Shard shard = CheckShard(name, first["eval_settings"], n, inputs, &base, &by_index, &count);
    for (const char* key :
         {"method", "skill", "env", "seed", "episodes", "validate_scenes"})  // the summary's
      if (!base.contains(key)) throw InputError(name + ": settings line without \"" + key + "\"");
    const int episodes = CheckedInteger<int>(base["episodes"], 1, 10000000, name + ": settings \"episodes\"");
    int held = 0;
    for (size_t l = 1; l < file_lines.size(); ++l) {
      const std::string where = name + ": line " + std::to_string(l + 1);
      const Json j = Json::parse(file_lines[l], nullptr, /*allow_exceptions=*/false);
      if (!j.is_object() || !j.contains("episode") || !j["episode"].is_number_integer())
        throw InputError(where + ": not an episode line (no integer \"episode\")");
      for (const auto& [key, want] : {std::pair<std::string, Json>{"method", base["method"]},
                                      {"env", base["env"]},
                                      {"task", base["skill"]}})
        if (!j.contains(key) || j[key] != want)
          throw InputError(where + ": \"" + key + "\" is " + (j.contains(key) ? j[key].dump() : "absent") +
                           ", the settings' is " + want.dump());
      const Json& episode = j["episode"];
      const bool inside = IsEpisodeOf(episode, episodes);
      const int e = inside ? episode.get<int>() : -1;
      if (!inside || !shard.Has(e))
        throw InputError(where + ": episode " + episode.dump() + " is not one of shard " + shard.ToString() +
                         " of " + std::to_string(episodes) + " episodes");
      if (lines.count(e)) throw InputError(where + ": episode " + std::to_string(e) + " appears twice");
      lines[e] = file_lines[l];
      outcomes[e] = EvalOutcomeOf(file_lines[l]);
      ++held;
    }
    if (held != shard.Size(episodes))
      throw InputError(name + ": " + std::to_string(held) + " of shard " + shard.ToString() + "'s " +
                       std::to_string(shard.Size(episodes)) + " episodes: not a finished run");
  }
  CheckEveryShard(by_index, count);

  std::string bytes;
  for (const auto& [e, line] : lines) bytes += line + "\n";  // sorted by episode, as the unsharded run writes
  WriteFileAtomicNew(out, bytes);  // refuses a FILE that appeared meanwhile (not a wts run: those lock)
  const std::string summary =
      EvalSummaryLine(base.dump(), outcomes, EvalRunFacts{0, out.string(), threads, MsSince(t0) / 1000.0});
  std::printf("%s\n", summary.c_str());
  std::fflush(stdout);
}

// ---- collect shards (.h5) -------------------------------------------------------------------------------
void MergeCollect(const fs::path& out, const std::vector<std::string>& inputs,
                  std::chrono::steady_clock::time_point t0, int threads) {
  Json base;
  std::map<int, size_t> by_index;
  int count = 0;
  std::vector<std::unique_ptr<DatasetReader>> readers(inputs.size());
  std::vector<Shard> shards(inputs.size());
  DatasetHeader header;  // the unsharded run's
  int scenes = 0;
  for (size_t n = 0; n < inputs.size(); ++n) {
    const std::string& name = inputs[n];
    readers[n] = std::make_unique<DatasetReader>(name);  // InputError for a missing or unfinished dataset
    const DatasetHeader& h = readers[n]->header();
    const Json settings = Json::parse(h.settings_json, nullptr, /*allow_exceptions=*/false);
    shards[n] = CheckShard(name, settings, n, inputs, &base, &by_index, &count);
    DatasetHeader unsharded = h;
    unsharded.settings_json = base.dump();
    if (n == 0) {
      // Byte for byte the unsharded run's: ShardSettingsJson appended the shard to CollectSettingsJson's
      // text.
      const std::string suffix = ",\"shard\":\"" + shards[n].ToString() + "\"}";
      if (h.settings_json.size() <= suffix.size() ||
          h.settings_json.compare(h.settings_json.size() - suffix.size(), suffix.size(), suffix) != 0)
        throw InputError(name + ": settings_json does not end with the shard (" + suffix +
                         "): not written by wts collect --shard");
      unsharded.settings_json = h.settings_json.substr(0, h.settings_json.size() - suffix.size()) + "}";
      header = unsharded;
      for (const char* key : {"scenes", "seed", "env", "configs_per_scene"})  // the summary's
        if (!base.contains(key) || !base[key].is_number_integer() ||
            (std::string(key) == "seed" && !base[key].is_number_unsigned()))
          throw InputError(name + ": settings_json without integer \"" + key + "\"");
      scenes = CheckedInteger<int>(base["scenes"], 1, std::numeric_limits<int>::max(),
                                   name + ": settings_json \"scenes\"");
    } else {
      for (const auto& [field, same] : {std::pair<const char*, bool>{"skill", h.skill == header.skill},
                                        {"robot", h.robot == header.robot},
                                        {"nq", h.nq == header.nq},
                                        {"joint_names", h.joint_names == header.joint_names},
                                        {"format", h.format == header.format}})
        if (!same) throw InputError(name + ": header " + field + " differs from " + inputs[0] + "'s");
    }
    if (readers[n]->NumScenes() != shards[n].Size(scenes))
      throw InputError(name + ": " + std::to_string(readers[n]->NumScenes()) + " scenes, shard " +
                       shards[n].ToString() + " of " + std::to_string(scenes) + " has " +
                       std::to_string(shards[n].Size(scenes)));
  }
  CheckEveryShard(by_index, count);
  if (fs::exists(out.string() + ".partial"))
    std::fprintf(stderr, "wts merge: resuming %s.partial\n", out.c_str());

  const uint64_t seed = base["seed"].get<uint64_t>();
  const int env = base["env"].get<int>();
  const Task task = ParseTask(header.skill);
  DatasetWriter writer = DatasetWriter::Open(out, header);  // resumes a .partial with the same header
  CollectCounts counts;
  size_t resumed = 0;
  for (int k = 0; k < scenes; ++k) {
    const size_t n = by_index.at(k % count);
    const int j = k / count;  // scene k is the shard's scene j
    const SceneRecord record = readers[n]->ReadScene(j);
    if (record.scene_seed != TrainSceneSeed(seed, env, task, k))
      throw InputError(inputs[n] + ": " + SceneGroupPath(j) + " has scene_seed " +
                       std::to_string(record.scene_seed) + ", scene " + std::to_string(k) +
                       " of the run has " + std::to_string(TrainSceneSeed(seed, env, task, k)));
    if (writer.HasScene(k)) {
      ++resumed;
    } else {
      writer.WriteScene(k, record);
    }
    counts.Add(record);
  }
  writer.Finish();
  const std::string summary =
      CollectSummaryLine(out, header.skill, header.settings_json, counts,
                         CollectRunFacts{resumed, writer.NumDropped(), threads, MsSince(t0) / 1000.0});
  std::printf("%s\n", summary.c_str());
  std::fflush(stdout);
}

bool EndsWith(const std::string& s, const std::string& end) {
  return s.size() >= end.size() && s.compare(s.size() - end.size(), end.size(), end) == 0;
}

struct MergeArgs {
  std::string out;
  std::vector<std::string> inputs;
};

void RunMerge(const MergeArgs& a) {
  const bool eval = EndsWith(a.out, ".jsonl"), collect = EndsWith(a.out, ".h5");
  if (!eval && !collect)
    throw InputError("--out " + a.out +
                     ": expected a .jsonl (wts eval shards) or .h5 (wts collect shards) file name");
  if (a.inputs.empty()) throw InputError("inputs: expected the shard outputs to merge");
  for (const std::string& in : a.inputs) {
    if (!EndsWith(in, eval ? ".jsonl" : ".h5"))
      throw InputError(in + ": expected a " + std::string(eval ? ".jsonl" : ".h5") + " file like --out " +
                       a.out);
  }
  MergeShardOutputs(eval ? MergeKind::Eval : MergeKind::Collect, a.out, a.inputs,
                    std::chrono::steady_clock::now(), 1);
}

}  // namespace

void MergeShardOutputs(MergeKind kind, const fs::path& out, const std::vector<std::string>& inputs,
                       std::chrono::steady_clock::time_point start, int threads) {
  for (const std::string& in : inputs) {
    if (!fs::exists(in)) throw InputError(in + ": no such file");
    std::error_code ec;
    if (fs::equivalent(in, out, ec)) throw InputError(in + ": is --out");
  }
  const OutputLock lock(out);  // held to the end: no other run writes FILE or its .partial meanwhile
  if (fs::exists(out))
    throw InputError("--out " + out.string() + " exists: delete it or choose another --out");
  if (kind == MergeKind::Eval) {
    MergeEval(out, inputs, start, threads);
  } else {
    MergeCollect(out, inputs, start, threads);
  }
}

Runner AddMergeCommand(CLI::App& app) {
  auto a = std::make_shared<MergeArgs>();
  CLI::App* cmd = app.add_subcommand("merge",
                                     "join the shard outputs of wts eval --shard (.jsonl) or wts collect "
                                     "--shard (.h5) into the unsharded run's");
  cmd->add_option("--out", a->out, "merged file (.jsonl or .h5; must not exist)")->required();
  cmd->add_option("inputs", a->inputs, "the shard outputs, every shard 0..N-1 of one run once, in any order")
      ->required();
  return [a] { RunMerge(*a); };
}

}  // namespace wts::cli
