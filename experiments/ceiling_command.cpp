// wts ceiling --skill grasp|place --env N --episodes K --seed S --out FILE.jsonl
//             [--starts N --replays R --threads T --wide --no-validate --shard i/N --robot NAME | --urdf
//             FILE]
// How good the best start of each evaluation episode could be (sim/ceiling.h RunCeilingEpisode): episode k's
// scene, observation and perceived world are `wts eval` episode k's (same --seed, --env, --skill and
// --no-validate); N starts drawn as Naive draws its one, each replayed R times with other wrist noise for the
// skill. One JSON line per episode (CeilingEpisode::ToJson), sorted by episode, in parallel over episodes;
// the lines depend only on the flags, not on --threads (they hold no timings).
//
// Resumable and atomic as `wts eval` (eval_command.cpp), with eval's .partial format and reader
// (experiments/results_file.h): a first line {"eval_settings": {"method": "ceiling", ...}} naming the run,
// then each episode's line with a tab and its 16-hex-digit checksum, synced per line; a rerun with the same
// flags skips the episodes there (a torn last line is dropped) and refuses a .partial of other flags. At the
// end the lines, sorted by episode and without their checksums, are written to <out> atomically, never
// replacing an existing file; the run owns <out> throughout (core/output_lock.h).
//
// --shard i/N: only the episodes k with k % N == i, each line the unsharded run's; a sharded <out> keeps the
// settings line (with "shard": "i/N") as its first line, as eval's does.
//
// stderr: one progress line per episode; stdout: the summary JSON, one line, last: the run's settings,
// ceiling_rate (scenes with a start succeeding in >= ceil(0.8 R) of its replays), any_success_rate (scenes
// with a start succeeding at least once), mean_start_success (the mean over episodes of the mean success
// of its starts: what a random start, i.e. Naive, gets; 0 for an episode without starts), repeatability (of
// the starts with a success, the fraction succeeding in all R replays; null without any), failures (reason
// -> replays over all starts), starts_drawn, replays_run, resumed_episodes, out, threads, seconds.
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"
#include "core/output_lock.h"
#include "core/stopwatch.h"
#include "experiments/commands.h"
#include "experiments/results_file.h"
#include "experiments/robot_args.h"
#include "experiments/shard.h"
#include "sim/ceiling.h"
#include "sim/episode.h"

namespace wts::cli {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

const CeilingOptions& CeilingDefaults() {
  static const CeilingOptions defaults;
  return defaults;
}

struct CeilingArgs {
  RobotArgs robot;
  std::string skill = "grasp";
  int env = 1;
  int episodes = 1;
  uint64_t seed = 0;
  int starts = CeilingDefaults().starts;
  int replays = CeilingDefaults().replays;
  std::string out;
  int threads = 0;  // 0 = every core
  bool wide = false;
  bool no_validate = !CeilingDefaults().episode.validate_scenes;
  std::string shard;  // "" or "i/N"
};

// Everything that determines the lines (not --threads): the .partial's {"eval_settings": <this>}.
Json Settings(const CeilingArgs& a, const Shard& shard, const RobotModel& model) {
  Json s{{"method", "ceiling"},   {"skill", a.skill},       {"env", a.env},
         {"seed", a.seed},        {"episodes", a.episodes}, {"starts", a.starts},
         {"replays", a.replays},  {"wide", a.wide},         {"validate_scenes", !a.no_validate},
         {"robot", model.name()}, {"urdf", a.robot.urdf}};
  if (shard.active()) s["shard"] = shard.ToString();  // last, as eval's
  return s;
}

// Appends lines to the .partial, each sealed with its checksum (results_file.h Sealed), flushed and synced
// before Append returns. Not thread-safe by itself.
// The summary over the episode lines of this run (resumed ones included).
Json Summary(const Json& settings, const std::map<int, std::string>& lines, int replays) {
  long ceilings = 0, any = 0, drawn = 0, with_success = 0, always = 0;
  double start_success = 0;
  std::map<std::string, long> failures;
  for (const auto& [e, text] : lines) {
    const Json j = Json::parse(text);
    ceilings += j.at("ceiling").get<bool>();
    any += j.at("any_success").get<bool>();
    const Json& starts = j.at("starts");
    double sum = 0;
    for (const Json& s : starts) {
      const int k = s.at("successes").get<int>();
      sum += static_cast<double>(k) / replays;
      with_success += k > 0;
      always += k == replays;
      for (const auto& [reason, n] : s.at("reasons").items()) failures[reason] += n.get<long>();
    }
    drawn += static_cast<long>(starts.size());
    if (!starts.empty()) start_success += sum / static_cast<double>(starts.size());
  }
  const double n = static_cast<double>(lines.size());
  Json failures_json = Json::object();
  for (const auto& [reason, count] : failures) failures_json[reason.empty() ? "unknown" : reason] = count;
  Json line{{"method", "ceiling"},
            {"skill", settings.at("skill")},
            {"env", settings.at("env")},
            {"seed", settings.at("seed")},
            {"episodes", settings.at("episodes")}};
  if (settings.contains("shard")) {
    line["shard"] = settings["shard"];
    line["shard_episodes"] = lines.size();
  }
  line["starts"] = settings.at("starts");
  line["replays"] = replays;
  line["wide"] = settings.at("wide");
  line["validate_scenes"] = settings.at("validate_scenes");
  line["ceiling_threshold"] = CeilingThreshold(replays);
  line["ceiling_rate"] = n > 0 ? ceilings / n : 0.0;
  line["any_success_rate"] = n > 0 ? any / n : 0.0;
  line["mean_start_success"] = n > 0 ? start_success / n : 0.0;
  line["repeatability"] =
      with_success > 0 ? Json(static_cast<double>(always) / static_cast<double>(with_success)) : Json();
  line["failures"] = failures_json;
  line["starts_drawn"] = drawn;
  line["replays_run"] = drawn * replays;
  return line;
}

void RunCeiling(const CeilingArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  if (a.out.empty()) throw InputError("--out: expected a file name");
  CeilingOptions options;
  options.episode = DefaultEpisodeOptions(a.env, ParseTask(a.skill));
  options.episode.validate_scenes = !a.no_validate;
  options.starts = a.starts;
  options.replays = a.replays;
  options.wide = a.wide;
  std::string why;
  if (!options.IsValid(&why)) throw InputError("ceiling options: " + why);
  const Shard shard = a.shard.empty() ? Shard{} : ParseShard(a.shard);
  CheckShardNotEmpty(shard, a.episodes, "--episodes");
  const int threads = ResolveThreads(a.threads);
  const RobotModel model = LoadRobot(a.robot);

  const fs::path out(a.out);
  const OutputLock lock(out);  // held to the end: no other run writes <out> or its .partial meanwhile
  if (fs::exists(out))
    throw InputError("--out " + out.string() + " exists: delete it or choose another --out");
  const fs::path partial = out.string() + ".partial";
  const Json settings_object = Settings(a, shard, model);
  const std::string settings = Json{{"eval_settings", settings_object}}.dump();
  const int todo_total = shard.Size(a.episodes);
  std::map<int, std::string> lines;
  if (fs::exists(partial)) {
    lines = ReadPartial(partial, settings, PartialExpectation{"ceiling", a.skill, a.env, a.episodes, shard});
    std::fprintf(stderr, "wts ceiling: resuming %s: %zu of %d episodes complete\n", partial.c_str(),
                 lines.size(), todo_total);
  } else {
    WriteFileAtomic(partial, settings + "\n");
  }
  const size_t resumed = lines.size();
  std::vector<int> todo;
  for (int e = 0; e < a.episodes; ++e)
    if (shard.Has(e) && !lines.count(e)) todo.push_back(e);

  PartialLog log(partial, settings);
  std::mutex mutex;  // guards log, lines and stderr
  ParallelFor(todo, threads, [&](int e) {
    const auto te = std::chrono::steady_clock::now();
    const CeilingEpisode c = RunCeilingEpisode(model, options, a.seed, e);
    const std::string line = c.ToJson();
    std::lock_guard<std::mutex> guard(mutex);
    log.Append(line);
    lines[e] = line;
    std::fprintf(stderr, "wts ceiling: episode %d done (%zu/%d) in %.1f s: %s, %zu starts, best %d/%d\n", e,
                 lines.size(), todo_total, MsSince(te) / 1000.0, c.status.c_str(), c.starts.size(), c.Best(),
                 c.replays);
    std::fflush(stderr);
  });
  log.Close();

  std::string bytes = shard.active() ? settings + "\n" : "";  // a shard's record, as eval's
  for (const auto& [e, line] : lines) bytes += line + "\n";   // std::map: sorted by episode
  WriteFileAtomicNew(out, bytes);
  std::error_code ec;
  fs::remove(partial, ec);
  if (ec) throw IoError(partial.string() + ": cannot remove: " + ec.message());

  Json summary = Summary(settings_object, lines, a.replays);
  summary["resumed_episodes"] = resumed;
  summary["out"] = out.string();
  summary["threads"] = threads;
  summary["seconds"] = MsSince(t0) / 1000.0;
  std::printf("%s\n", summary.dump().c_str());
  std::fflush(stdout);
}

}  // namespace

Runner AddCeilingCommand(CLI::App& app) {
  auto a = std::make_shared<CeilingArgs>();
  CLI::App* cmd = app.add_subcommand(
      "ceiling",
      "how good the best start of each evaluation episode could be -> one JSON line each (resumable)");
  cmd->add_option("--skill", a->skill, "grasp or place")
      ->capture_default_str()
      ->check(CLI::IsMember({"grasp", "place"}));
  cmd->add_option("--env", a->env, "environment type 1..6")->required()->check(CLI::Range(1, 6));
  cmd->add_option("--episodes", a->episodes, "episodes 0..K-1 (those of wts eval)")
      ->required()
      ->check(CLI::Range(1, 10000000));
  cmd->add_option("--seed", a->seed, "evaluation seed (as wts eval)")->capture_default_str();
  cmd->add_option("--starts", a->starts, "N: starts drawn per episode, as Naive draws its one")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--replays", a->replays, "R: skill runs per start, each with other wrist noise")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--out", a->out, "results file (.jsonl); written as <out>.partial until finished")
      ->required();
  cmd->add_option("--threads", a->threads, "worker threads, one episode each (0 = every core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  cmd->add_flag(
      "--wide", a->wide,
      "draw the starts from a wider sampler (distance -5/+20 cm, optical axis up to 20 degrees off)");
  cmd->add_flag("--no-validate", a->no_validate, "skip the oracle check of evaluation scenes (as wts eval)");
  cmd->add_option("--shard", a->shard, "i/N: only the episodes k with k % N == i");
  AddRobotOptions(cmd, &a->robot);
  return [a] { RunCeiling(*a); };
}

}  // namespace wts::cli
