// wts eval --method naive|ours --skill grasp|place --env N --episodes K --seed S --out results.jsonl
//          [--threads T --no-validate --shard i/N --robot NAME | --urdf FILE]
//          ours: --model M.wtsm [--solver ipopt|ceres|none --starts N --candidates C --no-fallback --max-time SECONDS]
// Evaluation episodes 0..K-1 (sim/episode.h RunEpisode) of one method, one JSON line each
// (EpisodeResult::ToJson), in parallel over episodes; the results depend only on the flags, not on --threads.
//
// Resumable and atomic: results are appended to "<out>.partial" as they complete (flushed and synced per
// line), after a first line {"eval_settings": {...}} naming the run. A rerun with the same flags reads the
// .partial, skips the episodes it holds (a truncated last line, from a crash mid-write, is dropped) and runs
// the rest; a .partial from other flags is refused. At the end every line, sorted by episode, is written to
// "<out>.tmp", synced and renamed to <out>, and the .partial removed: <out> only ever holds a finished run,
// and an existing <out> is never overwritten.
// stderr: one progress line per episode; stdout: the summary JSON, one line, last.
//
// --method ours (sim/ours.h): the paper's method with the affordance checkpoint --model (from `wts train`),
// which must be of this --skill (its header's "skill") and robot (its "robot"); the solver's wall-clock
// safety limit --max-time applies to each of the --starts local solves (their budget is an iteration count). These flags are in the settings line (resume)
// and the summary; Naive's lines are unchanged.
//
// --shard i/N: only the episodes k with k % N == i (each episode's streams depend only on the flags and k, so
// its line is the unsharded run's). The settings line carries "shard": "i/N" (a .partial of another shard is
// refused like one of other flags), and a sharded <out> keeps the settings line as its first line, so that
// `wts merge` can check the shards belong together; the merged file is then the unsharded run's <out>. The
// summary's success_rate is over the shard's episodes ("shard_episodes").
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "experiments/commands.h"
#include "experiments/learning_data.h"
#include "experiments/robot_args.h"
#include "geometry/error.h"
#include "geometry/file_io.h"
#include "geometry/stopwatch.h"
#include "learning/model.h"
#include "sim/episode.h"
#include "sim/ours.h"

namespace wts::cli {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

struct EvalArgs {
  RobotArgs robot;
  std::string method = "naive";
  std::string skill = "grasp";
  int env = 1;
  int episodes = 1;
  uint64_t seed = 0;
  std::string out;
  int threads = 0;
  bool no_validate = false;
  double start_self_margin = 0.0;  // m (EpisodeOptions::start_self_margin)
  // --method ours
  std::string model;
  std::string solver = "ipopt";
  int starts = 3;
  int candidates = 16;
  bool no_fallback = false;
  // s per start: a safety net only. The budget of a solve is the solver's iteration limit (Ipopt 100,
  // Ceres 500 over its rounds), which no table episode reached in 0.5 s even with 3-5 runs on 2 cores; a
  // wall-clock limit that binds makes the episode depend on the machine's load (session 13: with 0.5 s and
  // a niced run beside two collections, 2 of 50 place env 6 starts differed).
  double max_time = 5.0;
  double start_radius = 0.2;  // rad, 0 = no trust region (OursOptions)
  std::string shard;      // "" or "i/N"
};

const std::vector<std::string>& MethodNames() {
  static const std::vector<std::string> names{"naive", "ours"};
  return names;
}

// The affordance checkpoint of --method ours and the robot with its key points, checked against the run: its
// skill and robot (header "extra", written by `wts train`) and its dof / key point count against the robot's.
MethodModel LoadOursModel(const EvalArgs& a) {
  if (a.model.empty()) throw InputError("--model: --method ours needs an affordance checkpoint (from wts train; --method naive needs none)");
  return LoadMethodModel(a.model, a.skill, a.robot);
}

OursOptions OursOptionsOf(const EvalArgs& a) {
  OursOptions o;
  if (a.solver == "none")
    o.optimize = false;  // ranking only: the best-scoring drawn start
  else
    o.optimizer.solver = ParseStartSolverType(a.solver);  // InputError naming the value
  if (a.starts < 1 || a.starts > 100) throw InputError("--starts " + std::to_string(a.starts) + ": expected 1..100");
  if (!(a.max_time > 0 && a.max_time <= 3600))
    throw InputError("--max-time " + std::to_string(a.max_time) + ": expected seconds in (0, 3600]");
  if (a.candidates < a.starts || a.candidates > 1000)
    throw InputError("--candidates " + std::to_string(a.candidates) + ": expected --starts (" + std::to_string(a.starts) + ")..1000");
  o.starts = a.starts;
  o.candidates = a.candidates;
  if (!(a.start_radius >= 0 && a.start_radius <= 10))
    throw InputError("--start-radius " + std::to_string(a.start_radius) + ": expected rad in [0, 10] (0 = no trust region)");
  o.start_radius = a.start_radius;
  o.fallback_to_start = !a.no_fallback;
  o.optimizer.ipopt.max_time_s = a.max_time;
  o.optimizer.ceres.max_time_s = a.max_time;
  std::string why;
  if (!o.IsValid(&why)) throw InputError("--method ours: " + why);
  return o;
}

// The .partial's first line is {"eval_settings": <this>}: everything that determines the results (not --threads).
Json Settings(const EvalArgs& a, const Shard& shard, const RobotModel& model) {
  Json s{{"method", a.method}, {"skill", a.skill},       {"env", a.env},
         {"seed", a.seed},     {"episodes", a.episodes}, {"validate_scenes", !a.no_validate},
         {"robot", model.name()}, {"urdf", a.robot.urdf}};
  if (a.start_self_margin > 0)
    s["start_self_margin"] = a.start_self_margin;  // absent at 0: older runs resume
  if (a.method == "ours") {
    s["model"] = a.model;
    s["solver"] = a.solver;
    s["starts"] = a.starts;
    s["candidates"] = a.candidates;
    s["fallback"] = !a.no_fallback;
    s["max_time"] = a.max_time;
    s["start_radius"] = a.start_radius;
  }
  if (shard.active()) s["shard"] = shard.ToString();  // last: wts merge erases it to get the unsharded settings
  return s;
}

// Syncs a file's contents (or a folder's entries) to disk; best effort for folders.
void Sync(const fs::path& path, bool is_dir) {
  const int fd = ::open(path.c_str(), is_dir ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) {
    if (is_dir) return;
    throw IoError(path.string() + ": cannot open to sync: " + std::strerror(errno));
  }
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && !is_dir) throw IoError(path.string() + ": fsync failed: " + std::strerror(err));
}

// The results already in "<out>.partial": episode -> line. Drops a truncated last line (and rewrites the
// file without it). Throws InputError for a .partial of another run (settings line, or a result's method,
// env or task) or a corrupt line before the last.
std::map<int, std::string> ReadPartial(const fs::path& partial, const std::string& settings, const EvalArgs& a,
                                       const Shard& shard) {
  const int episodes = a.episodes;
  const std::string text = ReadFile(partial);
  std::vector<std::string> lines;
  size_t begin = 0;
  bool dropped = false;
  while (begin < text.size()) {
    const size_t end = text.find('\n', begin);
    if (end == std::string::npos) {  // no newline: the write of this line never finished
      dropped = true;
      break;
    }
    lines.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  std::map<int, std::string> results;
  std::vector<std::string> kept;
  const std::string name = partial.string();
  for (size_t n = 0; n < lines.size(); ++n) {
    const std::string where = name + ": line " + std::to_string(n + 1);
    nlohmann::json j = nlohmann::json::parse(lines[n], nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || !j.is_object()) {
      if (n + 1 == lines.size()) {  // a torn last line
        dropped = true;
        break;
      }
      throw InputError(where + ": not a JSON object: delete the file to start over");
    }
    if (j.contains("eval_settings")) {
      if (n != 0) throw InputError(where + ": settings line after results: delete the file to start over");
      if (lines[n] != settings)
        throw InputError(name + ": written by a run with other flags (" + lines[n] + "): rerun with the same flags, or delete it to start over");
      kept.push_back(lines[n]);
      continue;
    }
    if (!j.contains("episode") || !j["episode"].is_number_integer())
      throw InputError(where + ": no integer \"episode\": delete the file to start over");
    for (const auto& [key, want] : {std::pair<std::string, nlohmann::json>{"method", a.method}, {"env", a.env}, {"task", a.skill}})
      if (j.contains(key) && j[key] != want)
        throw InputError(where + ": \"" + key + "\" is " + j[key].dump() + ", this run's is " + want.dump() +
                         ": rerun with the same flags, or delete the file to start over");
    const int e = j["episode"].get<int>();
    if (e < 0 || e >= episodes)
      throw InputError(where + ": episode " + std::to_string(e) + " outside 0.." + std::to_string(episodes - 1) +
                       " (--episodes " + std::to_string(episodes) + "): delete the file to start over");
    if (!shard.Has(e))
      throw InputError(where + ": episode " + std::to_string(e) + " is not in --shard " + shard.ToString() +
                       ": delete the file to start over");
    if (results.count(e)) throw InputError(where + ": episode " + std::to_string(e) + " appears twice: delete the file to start over");
    results[e] = lines[n];
    kept.push_back(lines[n]);
  }
  if (dropped) {
    std::string rewritten;
    for (const std::string& line : kept) rewritten += line + "\n";
    WriteFileAtomic(partial, rewritten);
  }
  return results;
}

// Appends lines to the .partial, each flushed and synced before Append returns. Not thread-safe by itself.
class PartialLog {
 public:
  explicit PartialLog(const fs::path& path) : path_(path) {
    file_ = std::fopen(path.c_str(), "ab");
    if (!file_) throw IoError(path.string() + ": cannot open for appending: " + std::strerror(errno));
  }
  ~PartialLog() {
    if (file_) std::fclose(file_);
  }
  PartialLog(const PartialLog&) = delete;
  PartialLog& operator=(const PartialLog&) = delete;
  void Append(const std::string& line) {
    const std::string bytes = line + "\n";
    if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size() || std::fflush(file_) != 0)
      throw IoError(path_.string() + ": write failed: " + std::strerror(errno));
    if (::fsync(::fileno(file_)) != 0) throw IoError(path_.string() + ": fsync failed: " + std::strerror(errno));
  }
  void Close() {
    if (file_ && std::fclose(file_) != 0) {
      file_ = nullptr;
      throw IoError(path_.string() + ": close failed: " + std::strerror(errno));
    }
    file_ = nullptr;
  }

 private:
  fs::path path_;
  FILE* file_ = nullptr;
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void RunEval(const EvalArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  if (std::find(MethodNames().begin(), MethodNames().end(), a.method) == MethodNames().end()) {
    std::string names;
    for (const std::string& name : MethodNames()) names += (names.empty() ? "" : ", ") + name;
    throw InputError("--method " + a.method + ": expected one of: " + names);
  }
  if (a.method != "ours" && !a.model.empty()) throw InputError("--model: only --method ours reads a model");
  if (a.skill != "grasp" && a.skill != "place") throw InputError("--skill " + a.skill + ": expected grasp or place");
  const Task task = ParseTask(a.skill);
  if (a.env < 1 || a.env > 6) throw InputError("--env " + std::to_string(a.env) + ": expected an environment type 1..6");
  if (a.episodes < 1 || a.episodes > 10000000)
    throw InputError("--episodes " + std::to_string(a.episodes) + ": expected 1..10000000");
  if (a.threads < 0 || a.threads > 1024)
    throw InputError("--threads " + std::to_string(a.threads) + ": expected 0 (every core) .. 1024");
  if (a.out.empty()) throw InputError("--out: expected a file name");
  const Shard shard = a.shard.empty() ? Shard{} : ParseShard(a.shard);
  CheckShardNotEmpty(shard, a.episodes, "--episodes");
  EpisodeOptions options = DefaultEpisodeOptions(a.env, task);
  options.validate_scenes = !a.no_validate;
  std::string why;
  if (!options.IsValid(&why)) throw InputError("episode options: " + why);
  options.start_self_margin = a.start_self_margin;  // the one flag-set value: its error names the flag
  if (!options.IsValid(&why))
    throw InputError("--start-self-margin " + std::to_string(a.start_self_margin) + ": " + why);
  const int threads = ResolveThreads(a.threads);
  const fs::path out(a.out);
  if (fs::exists(out)) throw InputError("--out " + a.out + " exists: delete it or choose another --out");
  MethodModel ours;
  if (a.method == "ours") ours = LoadOursModel(a);
  // The robot, shared read-only by the workers; for Ours, with the model's key points.
  const RobotModel model = a.method == "ours" ? std::move(ours.robot) : LoadRobot(a.robot);
  StartSelector select = SelectNaive;
  if (a.method == "ours") select = SelectOurs(std::move(ours.model), OursOptionsOf(a));

  const fs::path partial = out.string() + ".partial";
  const Json settings_object = Settings(a, shard, model);
  const std::string settings = Json{{"eval_settings", settings_object}}.dump();
  const int todo_total = shard.Size(a.episodes);  // this run's episodes
  std::map<int, std::string> lines;
  if (fs::exists(partial)) {
    lines = ReadPartial(partial, settings, a, shard);
    std::fprintf(stderr, "wts eval: resuming %s: %zu of %d episodes complete\n", partial.c_str(), lines.size(), todo_total);
  } else {
    WriteFileAtomic(partial, settings + "\n");
  }
  const size_t resumed = lines.size();
  std::map<int, EvalOutcome> outcomes;
  for (const auto& [e, line] : lines) outcomes[e] = EvalOutcomeOf(line);
  std::vector<int> todo;
  for (int e = 0; e < a.episodes; ++e)
    if (shard.Has(e) && !lines.count(e)) todo.push_back(e);

  PartialLog log(partial);
  std::mutex mutex;  // guards log, lines, outcomes and stderr
  ParallelFor(todo, threads, [&](int e) {
    const EpisodeResult r = RunEpisode(a.method, select, model, options, a.seed, e);
    const std::string line = r.ToJson();
    std::lock_guard<std::mutex> lock(mutex);
    log.Append(line);
    lines[e] = line;
    outcomes[e] = EvalOutcome{r.success, r.reason, r.total_ms};
    std::fprintf(stderr, "wts eval: episode %d done (%zu/%d) in %.1f s: %s\n", e, lines.size(), todo_total,
                 r.total_ms / 1000.0, r.success ? "success" : r.reason.c_str());
    std::fflush(stderr);
  });
  log.Close();

  std::string bytes = shard.active() ? settings + "\n" : "";  // a shard's record, for wts merge
  for (const auto& [e, line] : lines) bytes += line + "\n";  // std::map: sorted by episode
  WriteFinal(out, bytes);
  std::error_code ec;
  fs::remove(partial, ec);
  if (ec) throw IoError(partial.string() + ": cannot remove: " + ec.message());

  const std::string line =
      EvalSummaryLine(settings_object.dump(), outcomes, EvalRunFacts{resumed, out.string(), threads, MsSince(t0) / 1000.0});
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

}  // namespace

// Writes `bytes` to "<out>.tmp", syncs it and renames it to <out>.
void WriteFinal(const fs::path& out, const std::string& bytes) {
  const fs::path tmp = out.string() + ".tmp";
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw IoError(tmp.string() + ": cannot open for writing: " + std::strerror(errno));
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() && std::fflush(f) == 0 &&
                       ::fsync(::fileno(f)) == 0;
  const int err = errno;
  if (std::fclose(f) != 0 || !written) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw IoError(tmp.string() + ": write failed: " + std::strerror(written ? errno : err));
  }
  std::error_code ec;
  fs::rename(tmp, out, ec);
  if (ec) throw IoError(out.string() + ": cannot rename " + tmp.string() + " into place: " + ec.message());
  Sync(out.has_parent_path() ? out.parent_path() : fs::path("."), /*is_dir=*/true);
}

EvalOutcome EvalOutcomeOf(const std::string& episode_line) {
  const nlohmann::json j = nlohmann::json::parse(episode_line, nullptr, /*allow_exceptions=*/false);
  EvalOutcome o;
  if (!j.is_object()) return o;
  if (j.contains("success") && j["success"].is_boolean()) o.success = j["success"].get<bool>();
  if (j.contains("reason") && j["reason"].is_string()) o.reason = j["reason"].get<std::string>();
  if (j.contains("total_ms") && j["total_ms"].is_number()) o.total_ms = j["total_ms"].get<double>();
  if (j.contains("ms") && j["ms"].is_object() && j["ms"].contains("total") && j["ms"]["total"].is_number())
    o.total_ms = j["ms"]["total"].get<double>();  // ToJson nests the stage timings: "ms": {"total": ...}
  return o;
}

std::string EvalSummaryLine(const std::string& settings_json, const std::map<int, EvalOutcome>& outcomes,
                            const EvalRunFacts& facts) {
  const Json s = Json::parse(settings_json);
  int successes = 0;
  std::map<std::string, int> failures;
  std::vector<double> ms;
  for (const auto& [e, o] : outcomes) {
    if (o.success) {
      ++successes;
    } else {
      ++failures[o.reason.empty() ? "unknown" : o.reason];
    }
    if (o.total_ms >= 0) ms.push_back(o.total_ms);
  }
  Json failures_json = Json::object();
  for (const auto& [reason, n] : failures) failures_json[reason] = n;
  Json line{{"method", s.at("method")}, {"skill", s.at("skill")}, {"env", s.at("env")}, {"seed", s.at("seed")},
            {"episodes", s.at("episodes")}};
  if (s.contains("shard")) {
    line["shard"] = s["shard"];
    line["shard_episodes"] = outcomes.size();
  }
  line["successes"] = successes;
  line["success_rate"] = outcomes.empty() ? 0.0 : static_cast<double>(successes) / static_cast<double>(outcomes.size());
  line["failures"] = failures_json;
  line["episode_ms_median"] = Median(ms);
  line["validate_scenes"] = s.at("validate_scenes");
  line["resumed_episodes"] = facts.resumed_episodes;
  line["out"] = facts.out;
  line["threads"] = facts.threads;
  line["seconds"] = facts.seconds;
  for (const char* key : {"start_self_margin", "model", "solver", "starts", "candidates", "fallback",
                          "max_time", "start_radius"})  // --method ours (and a non-zero self margin)
    if (s.contains(key)) line[key] = s[key];
  return line.dump();
}

Runner AddEvalCommand(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand("eval", "evaluation episodes of a method -> one JSON line each (resumable)");
  cmd->add_option("--method", a->method, "start-configuration method: naive | ours (the learned affordance, --model)")
      ->capture_default_str();
  cmd->add_option("--model", a->model, "ours: affordance checkpoint (.wtsm from wts train) of this skill and robot");
  cmd->add_option("--solver", a->solver, "ours: ipopt (the paper's) | ceres | none (no optimisation: the best-scoring of --candidates drawn starts)")->capture_default_str();
  cmd->add_option("--starts", a->starts, "ours: viewing configurations optimised from")->capture_default_str();
  cmd->add_option("--candidates", a->candidates,
                  "ours: viewing configurations drawn and scored; the --starts best are optimised (= --starts: the paper's)")
      ->capture_default_str();
  cmd->add_flag("--no-fallback", a->no_fallback,
                "ours: no optimised start usable = a failed episode (default: the best-scoring drawn start)");
  cmd->add_option("--max-time", a->max_time,
                  "ours: wall-clock safety limit per start (s); the budget is the solver's iteration limit")
      ->capture_default_str();
  cmd->add_option("--start-radius", a->start_radius,
                  "ours: trust region, rad: each joint stays within this of its start (0 = none)")
      ->capture_default_str();
  cmd->add_option("--skill", a->skill, "grasp or place")->capture_default_str();
  cmd->add_option("--env", a->env, "environment type 1..6")->required();
  cmd->add_option("--episodes", a->episodes, "episodes 0..K-1")->required();
  cmd->add_option("--seed", a->seed, "evaluation seed (evaluation scenes never coincide with training ones)")->capture_default_str();
  cmd->add_option("--out", a->out, "results file (.jsonl); written as <out>.partial until finished")->required();
  cmd->add_option("--threads", a->threads, "worker threads, one episode each (0 = every core)")->capture_default_str();
  cmd->add_flag("--no-validate", a->no_validate, "skip the oracle check of evaluation scenes (ValidateScene)");
  cmd->add_option(
         "--start-self-margin", a->start_self_margin,
         "m: starts keep the robot's own links this far apart (0 = touching only, the training rollouts')")
      ->capture_default_str();
  cmd->add_option("--shard", a->shard, "i/N: only the episodes k with k % N == i (join the shards with wts merge)");
  AddRobotOptions(cmd, &a->robot);
  return [a] { RunEval(*a); };
}

}  // namespace wts::cli
