// wts eval --method naive|ours|generative --skill grasp|place --env N --episodes K --seed S --out
// results.jsonl
//          [--threads T --no-validate --shard i/N --robot NAME | --urdf FILE]
//          ours: --model M.wtsm [--solver ipopt|ceres|none --starts N --candidates C --no-fallback --max-time
//          SECONDS]
//          generative: --model G.wtsm (a cvae from wts train --model cvae) [--samples N]
// Evaluation episodes 0..K-1 (sim/episode.h RunEpisode) of one method, one JSON line each
// (EpisodeResult::ToJson), in parallel over episodes; the results depend only on the flags, not on --threads.
//
// Resumable and atomic: results are appended to "<out>.partial" as they complete (flushed and synced per
// line), after a first line {"eval_settings": {...}} naming the run. Each result line there is followed by a
// tab and a 16-hex-digit checksum of (settings line, result line), so that a rerun continues only what this
// run wrote: a rerun with the same flags reads the .partial, checks every line's checksum (an edited line,
// or one of another run, is refused naming its line), skips the episodes it holds (a truncated last line,
// from a crash mid-write, is dropped) and runs the rest; a .partial from other flags is refused. At the end
// every line, sorted by episode and without its checksum, is written to <out> atomically, never replacing
// an existing file (core/file_io.h WriteFileAtomicNew), and the .partial removed: <out> only ever holds a
// finished run, and an existing <out> is never overwritten. The run owns <out> throughout
// (core/output_lock.h): a second run on the same --out is refused while the first runs. stderr: one progress
// line per episode; stdout: the summary JSON, one line, last.
//
// --method ours (methods/ours.h): the paper's method with the affordance checkpoint --model (from `wts
// train`), which must be of this --skill (its header's "skill") and robot (its "robot"); the solver's
// wall-clock safety limit --max-time applies to each of the --starts local solves (their budget is an
// iteration count). These flags are in the settings line (resume) and the summary of an ours run only.
//
// --method generative (methods/generative.h): the paper's Generative baseline with the CVAE checkpoint
// --model (from `wts train --model cvae`, of this --skill and robot): --samples latent samples decoded per
// episode, the first within the joint limits, free in the perceived world and viewing the target is the
// start. --model and --samples are in the settings line and the summary of a generative run only.
//
// --shard i/N: only the episodes k with k % N == i (each episode's streams depend only on the flags and k, so
// its line is the unsharded run's). The settings line carries "shard": "i/N" (a .partial of another shard is
// refused like one of other flags), and a sharded <out> keeps the settings line as its first line, so that
// `wts merge` can check the shards belong together; the merged file is then the unsharded run's <out>. The
// summary's success_rate is over the shard's episodes ("shard_episodes").
//
// Under mpirun (experiments/distributed.h): the ranks split the episodes into blocks and rank 0 writes the
// merged results, equal to the single-process run's; --threads 0 means one thread per rank there.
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

#include "core/error.h"
#include "core/file_io.h"
#include "core/mpi.h"
#include "core/output_lock.h"
#include "core/stopwatch.h"
#include "experiments/commands.h"
#include "experiments/distributed.h"
#include "experiments/flag_checks.h"
#include "experiments/objects_flag.h"
#include "experiments/ours_defaults.h"
#include "experiments/results_file.h"
#include "experiments/robot_args.h"
#include "experiments/run_summary.h"
#include "experiments/shard.h"
#include "experiments/skill_policy_flag.h"
#include "learning/model.h"
#include "methods/generative.h"
#include "methods/learning_data.h"
#include "methods/naive.h"
#include "methods/ours.h"
#include "sim/episode.h"

namespace wts::cli {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

// The episodes' and the Generative baseline's defaults (the ours flags': DefaultOursFlags): one place each.
const EpisodeOptions& EpisodeDefaults() {
  static const EpisodeOptions defaults;
  return defaults;
}
const GenerativeOptions& GenerativeDefaults() {
  static const GenerativeOptions defaults;
  return defaults;
}

struct EvalArgs {
  RobotArgs robot;
  std::string method = "naive";
  std::string skill = "grasp";
  int env = 1;
  int episodes = 1;
  uint64_t seed = 0;
  std::string out;
  int threads = 0;  // 0 = every core
  bool no_validate = !EpisodeDefaults().validate_scenes;
  double start_self_margin = EpisodeDefaults().start_self_margin;  // m
  std::string skill_policy = "scripted";  // or a behaviour-cloned skill's policy (.wtsp)
  ObjectsArgs objects;
  // --method ours
  std::string model;
  OursFlags ours = DefaultOursFlags();  // --solver, --starts, ... (experiments/ours_defaults.h)
  std::string shard;                    // "" or "i/N"
  // --method generative
  int samples = GenerativeDefaults().samples;
};

const std::vector<std::string>& MethodNames() {
  static const std::vector<std::string> names{"naive", "ours", "generative"};
  return names;
}

// The affordance checkpoint of --method ours and the robot with its key points, checked against the run: its
// skill and robot (header "extra", written by `wts train`) and its dof / key point count against the robot's.
MethodModel LoadOursModel(const EvalArgs& a) {
  if (a.model.empty())
    throw InputError(
        "--model: --method ours needs an affordance checkpoint (from wts train; --method naive needs none)");
  return LoadMethodModel(a.model, a.skill, a.robot);
}

OursOptions OursOptionsOf(const EvalArgs& a) {
  return OursOptionsOf(a.ours);
}

// The .partial's first line is {"eval_settings": <this>}: everything that determines the results (not
// --threads).
Json Settings(const EvalArgs& a, const Shard& shard, const RobotModel& model) {
  Json s{{"method", a.method},    {"skill", a.skill},       {"env", a.env},
         {"seed", a.seed},        {"episodes", a.episodes}, {"validate_scenes", !a.no_validate},
         {"robot", model.name()}, {"urdf", a.robot.urdf}};
  if (!a.robot.config.empty()) s["robot_config"] = a.robot.config;  // absent without: earlier runs resume
  if (!a.robot.package_paths.empty()) s["package_paths"] = a.robot.package_paths;
  if (a.start_self_margin > 0)
    s["start_self_margin"] = a.start_self_margin;  // absent at 0: runs without the flag resume
  if (a.skill_policy != "scripted") s["skill_policy"] = a.skill_policy;  // absent for the scripted skill
  if (a.method == "ours") {
    s["model"] = a.model;
    s["solver"] = a.ours.solver;
    s["starts"] = a.ours.starts;
    s["candidates"] = a.ours.candidates;
    s["fallback"] = !a.ours.no_fallback;
    s["max_time"] = a.ours.max_time;
    s["start_radius"] = a.ours.start_radius;
  }
  if (a.method == "generative") {
    s["model"] = a.model;
    s["samples"] = a.samples;
  }
  if (shard.active())
    s["shard"] = shard.ToString();  // last: wts merge erases it to get the unsharded settings
  return s;
}

// Appends result lines to the .partial, each with its checksum (Sealed), flushed and synced before Append
// returns. Not thread-safe by itself.
// The checks the flags' validators cannot make (one flag against another, or a library's rule); each error
// names its flag.
EpisodeOptions EpisodeOptionsOf(const EvalArgs& a) {
  if (a.method == "naive" && !a.model.empty())
    throw InputError("--model: only --method ours or generative reads a model");
  if (a.method != "generative" && a.samples != GenerativeDefaults().samples)
    throw InputError("--samples: only --method generative draws samples");
  if (a.out.empty()) throw InputError("--out: expected a file name");
  EpisodeOptions options = DefaultEpisodeOptions(a.env, ParseTask(a.skill));
  options.validate_scenes = !a.no_validate;
  std::string why;
  if (!options.IsValid(&why)) throw InputError("episode options: " + why);
  options.start_self_margin = a.start_self_margin;  // the one flag-set value: its error names the flag
  if (!options.IsValid(&why))
    throw InputError("--start-self-margin " + std::to_string(a.start_self_margin) + ": " + why);
  if (a.skill_policy != "scripted") UseSkillPolicyFlag(a.skill_policy, &options);
  UseObjectsFlag(a.objects, a.robot, &options.env);
  return options;
}

// What every shard of a run shares: made once per process.
struct EvalJob {
  EpisodeOptions options;
  int threads = 1;
  RobotModel model;  // shared read-only by the workers; for Ours, with the model's key points
  StartSelector select;
};

EvalJob MakeEvalJob(const EvalArgs& a, int threads) {
  const EpisodeOptions options = EpisodeOptionsOf(a);
  if (a.method == "generative") {
    if (a.model.empty())
      throw InputError("--model: --method generative needs a cvae checkpoint (from wts train --model cvae)");
    GenerativeModel generative = LoadGenerativeModel(a.model, a.skill, a.robot);
    GenerativeOptions g;
    g.samples = a.samples;
    StartSelector select = GenerativeSelector(std::move(generative.model), g);
    return EvalJob{options, threads, std::move(generative.robot), std::move(select)};
  }
  MethodModel ours;
  if (a.method == "ours") ours = LoadOursModel(a);
  RobotModel model = a.method == "ours" ? std::move(ours.robot) : LoadRobot(a.robot);
  StartSelector select = SelectNaive;
  if (a.method == "ours") select = SelectOurs(std::move(ours.model), OursOptionsOf(a));
  return EvalJob{options, threads, std::move(model), std::move(select)};
}

void EvalShard(const EvalArgs& a, const EvalJob& job, const Shard& shard, const fs::path& out,
               bool print_summary);

void RunEval(const EvalArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  if (mpi::Distributed()) {
    if (!a.shard.empty()) throw InputError("--shard: not under mpirun (the ranks split the run themselves)");
    const EvalJob job = MakeEvalJob(a, a.threads == 0 ? 1 : a.threads);  // one rank per core
    RunBlocks(MergeKind::Eval, a.episodes, a.out, ".jsonl", t0, job.threads,
              [&](const Shard& block, const fs::path& file) {
                EvalShard(a, job, block, file, /*print_summary=*/false);
              });
    return;
  }
  const Shard shard = a.shard.empty() ? Shard{} : ParseShard(a.shard);
  CheckShardNotEmpty(shard, a.episodes, "--episodes");
  const EvalJob job = MakeEvalJob(a, ResolveThreads(a.threads));
  EvalShard(a, job, shard, a.out, /*print_summary=*/true);
}

// The episodes of `shard` (all of them for an inactive one) into the results file `out`.
void EvalShard(const EvalArgs& a, const EvalJob& job, const Shard& shard, const fs::path& out,
               bool print_summary) {
  const auto t0 = std::chrono::steady_clock::now();
  const EpisodeOptions& options = job.options;
  const RobotModel& model = job.model;
  const StartSelector& select = job.select;
  const int threads = job.threads;
  const OutputLock lock(out);  // held to the end: no other run writes <out> or its .partial meanwhile
  if (fs::exists(out))
    throw InputError("--out " + out.string() + " exists: delete it or choose another --out");

  const fs::path partial = out.string() + ".partial";
  Json settings_object = Settings(a, shard, model);
  AddObjectSetJson(options.env, &settings_object);
  const std::string settings = Json{{"eval_settings", settings_object}}.dump();
  const int todo_total = shard.Size(a.episodes);  // this run's episodes
  std::map<int, std::string> lines;
  if (fs::exists(partial)) {
    lines = ReadPartial(partial, settings, PartialExpectation{a.method, a.skill, a.env, a.episodes, shard});
    std::fprintf(stderr, "wts eval: resuming %s: %zu of %d episodes complete\n", partial.c_str(),
                 lines.size(), todo_total);
  } else {
    WriteFileAtomic(partial, settings + "\n");
  }
  const size_t resumed = lines.size();
  std::map<int, EvalOutcome> outcomes;
  for (const auto& [e, line] : lines) outcomes[e] = EvalOutcomeOf(line);
  std::vector<int> todo;
  for (int e = 0; e < a.episodes; ++e)
    if (shard.Has(e) && !lines.count(e)) todo.push_back(e);

  PartialLog log(partial, settings);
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
  for (const auto& [e, line] : lines) bytes += line + "\n";   // std::map: sorted by episode
  WriteFileAtomicNew(out, bytes);  // refuses an <out> that appeared meanwhile (not a wts run: those lock)
  std::error_code ec;
  fs::remove(partial, ec);
  if (ec) throw IoError(partial.string() + ": cannot remove: " + ec.message());
  if (!print_summary) return;

  const std::string line = EvalSummaryLine(
      settings_object.dump(), outcomes, EvalRunFacts{resumed, out.string(), threads, MsSince(t0) / 1000.0});
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

}  // namespace

Runner AddEvalCommand(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* cmd =
      app.add_subcommand("eval", "evaluation episodes of a method -> one JSON line each (resumable)");
  cmd->add_option("--method", a->method,
                  "start-configuration method: naive | ours (the learned affordance, --model) | generative "
                  "(the CVAE baseline, --model)")
      ->capture_default_str()
      ->check(CLI::IsMember(MethodNames()));
  cmd->add_option("--model", a->model,
                  "ours: affordance checkpoint (.wtsm from wts train) of this skill and robot; generative: a "
                  "cvae checkpoint (wts train --model cvae)");
  cmd->add_option("--samples", a->samples,
                  "generative: latent samples decoded per episode; the first feasible one is the start")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  AddOursFlags(cmd, &a->ours, "ours: ");
  cmd->add_option("--skill", a->skill, "grasp or place")
      ->capture_default_str()
      ->check(CLI::IsMember({"grasp", "place"}));
  cmd->add_option("--env", a->env, "environment type 1..6")->required()->check(CLI::Range(1, 6));
  cmd->add_option("--episodes", a->episodes, "episodes 0..K-1")->required()->check(CLI::Range(1, 10000000));
  AddSkillPolicyOption(cmd, &a->skill_policy);
  AddObjectsOptions(cmd, &a->objects);
  cmd->add_option("--seed", a->seed, "evaluation seed (evaluation scenes never coincide with training ones)")
      ->capture_default_str();
  cmd->add_option("--out", a->out, "results file (.jsonl); written as <out>.partial until finished")
      ->required();
  cmd->add_option("--threads", a->threads, "worker threads, one episode each (0 = every core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  cmd->add_flag("--no-validate", a->no_validate,
                "skip the oracle check of evaluation scenes (ValidateScene)");
  cmd->add_option(
         "--start-self-margin", a->start_self_margin,
         "m: starts keep the robot's own links this far apart (0 = touching only, the training rollouts')")
      ->capture_default_str();
  cmd->add_option("--shard", a->shard,
                  "i/N: only the episodes k with k % N == i (join the shards with wts merge)");
  AddRobotOptions(cmd, &a->robot);
  return [a] { RunEval(*a); };
}

}  // namespace wts::cli
