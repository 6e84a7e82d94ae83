// wts demos --skill grasp|place --count N --seed S --out FILE.h5
//           [--env E --threads T --noise none|gaussian|stereo|kinect --shard i/N --robot NAME | --urdf FILE]
// Expert demonstrations for behaviour-cloned skills (sim/demos.h): demonstrations 0..N-1 on env E (default 1,
// the open table, as the paper's) into one HDF5 file. The run writes FILE.h5.partial, one demonstration at a
// time (each flushed); a rerun with the same flags resumes it; the finished FILE.h5 is never overwritten and
// the run owns it throughout (core/output_lock.h). The content depends only on the flags, not on --threads.
// --shard i/N: only the demonstrations k with k % N == i; the shard's file is a demonstration file of its own
// (its demonstration j is k = i + j * N of the run, its settings_json carries "shard"), and the policy
// trainer takes several files. stderr: one progress line per demonstration; stdout: the summary JSON, one
// line, last.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/mpi.h"
#include "core/output_lock.h"
#include "core/stopwatch.h"
#include "experiments/commands.h"
#include "experiments/robot_args.h"
#include "experiments/shard.h"
#include "perception/depth_noise.h"
#include "sim/demos.h"

namespace wts::cli {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

struct DemosArgs {
  RobotArgs robot;
  std::string skill = "grasp";
  int env = 1;
  int count = 1;
  uint64_t seed = 0;
  std::string out;
  int threads = 0;
  std::string noise;  // empty = DefaultEpisodeOptions' (kinect)
  std::string shard;
};

struct Tally {
  int ok = 0, failed = 0;
  long steps = 0, attempts = 0;
  std::map<std::string, int> outcomes;  // of the failed attempts' last reasons
  void Add(const Demonstration& d) {
    (d.ok() ? ok : failed) += 1;
    steps += static_cast<long>(d.steps.size());
    attempts += d.attempts;
    if (!d.ok()) ++outcomes[d.outcome];
  }
};

void RunDemos(const DemosArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  DemoOptions options = DefaultDemoOptions(a.env, ParseTask(a.skill));
  if (!a.noise.empty()) {
    NoiseModel model;
    try {
      model = ParseNoiseModel(a.noise);
    } catch (const InputError&) {
      throw InputError("--noise " + a.noise + ": expected none, gaussian, stereo or kinect");
    }
    options.episode.observe.noise.model = model;
    options.episode.execution.noise.model = model;
  }
  std::string why;
  if (!options.IsValid(&why)) throw InputError("demonstration options: " + why);
  if (a.out.empty()) throw InputError("--out: expected a file name");
  if (mpi::Distributed()) throw InputError("wts demos: not under mpirun (split a run with --shard i/N)");
  const fs::path out(a.out);
  const int threads = ResolveThreads(a.threads);
  const Shard shard = a.shard.empty() ? Shard{} : ParseShard(a.shard);
  CheckShardNotEmpty(shard, a.count, "--count");
  const RobotModel model = LoadRobot(a.robot);
  const OutputLock lock(out);
  if (fs::exists(out))
    throw InputError("--out " + out.string() + " exists: delete it or choose another --out");

  DemoHeader header;
  header.skill = a.skill;
  header.robot = model.name();
  header.nq = model.nq();
  header.joint_names = model.joint_names();
  header.settings_json = DemoSettingsJson(options, a.seed, a.count);
  if (shard.active()) header.settings_json = ShardSettingsJson(header.settings_json, shard);
  DemoWriter writer = DemoWriter::Open(out, header);

  const int n = shard.Size(a.count), first = shard.index, step = shard.active() ? shard.count : 1;
  std::vector<int> todo, resumed;
  for (int j = 0; j < n; ++j) (writer.Has(j) ? resumed : todo).push_back(j);
  if (!resumed.empty() || writer.NumDropped() > 0)
    std::fprintf(stderr,
                 "wts demos: resuming %s.partial: %zu of %d demonstrations complete, %d incomplete dropped\n",
                 out.c_str(), resumed.size(), n, writer.NumDropped());
  std::vector<Tally> tallies(static_cast<size_t>(n));
  std::mutex print_mutex;
  int done = 0;
  ParallelFor(todo, threads, [&](int j) {
    const auto ts = std::chrono::steady_clock::now();
    const int k = first + j * step;
    const Demonstration demo = CollectDemonstration(model, options, a.seed, k);
    writer.Write(j, demo);
    tallies[static_cast<size_t>(j)].Add(demo);
    std::lock_guard<std::mutex> guard(print_mutex);
    ++done;
    std::fprintf(stderr, "wts demos: demonstration %d (%zu/%d) in %.1f s: %s, %zu steps, %d attempts\n", k,
                 resumed.size() + done, n, MsSince(ts) / 1000.0, demo.outcome.c_str(), demo.steps.size(),
                 demo.attempts);
    std::fflush(stderr);
  });
  writer.Finish();
  if (!resumed.empty()) {
    const DemoReader reader(out);
    for (int j : resumed) tallies[static_cast<size_t>(j)].Add(reader.Read(j));
  }
  Tally total;
  for (const Tally& t : tallies) {
    total.ok += t.ok, total.failed += t.failed, total.steps += t.steps, total.attempts += t.attempts;
    for (const auto& [reason, c] : t.outcomes) total.outcomes[reason] += c;
  }
  Json summary;
  summary["out"] = out.string();
  summary["skill"] = a.skill;
  summary["settings"] = Json::parse(header.settings_json);
  summary["demonstrations"] = n;
  summary["successful"] = total.ok;
  summary["without_success"] = total.failed;
  summary["steps"] = total.steps;
  summary["attempts"] = total.attempts;
  summary["failed_outcomes"] = total.outcomes;
  summary["expert_success_rate"] = total.attempts > 0 ? static_cast<double>(total.ok) / total.attempts : 0.0;
  summary["resumed"] = resumed.size();
  summary["threads"] = threads;
  summary["seconds"] = MsSince(t0) / 1000.0;
  std::printf("%s\n", summary.dump().c_str());
  std::fflush(stdout);
}

}  // namespace

Runner AddDemosCommand(CLI::App& app) {
  auto a = std::make_shared<DemosArgs>();
  CLI::App* cmd = app.add_subcommand(
      "demos", "expert demonstrations on the open table for behaviour-cloned skills -> HDF5 (resumable)");
  cmd->add_option("--skill", a->skill, "grasp or place")
      ->capture_default_str()
      ->check(CLI::IsMember({"grasp", "place"}));
  cmd->add_option("--count", a->count, "demonstrations 0..N-1")
      ->required()
      ->check(CLI::Range(1, std::numeric_limits<int>::max()));
  cmd->add_option("--seed", a->seed,
                  "demonstration seed (its scenes never coincide with training or evaluation ones)")
      ->capture_default_str();
  cmd->add_option("--env", a->env, "environment type 1..6 (1: the open table, as the paper's skills)")
      ->capture_default_str()
      ->check(CLI::Range(1, 6));
  cmd->add_option("--out", a->out, "demonstration file (.h5); written as <out>.partial until finished")
      ->required();
  cmd->add_option("--threads", a->threads, "worker threads, one demonstration each (0 = every core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--noise", a->noise,
                  "depth noise of the wrist stream: none|gaussian|stereo|kinect (default kinect)");
  cmd->add_option("--shard", a->shard, "i/N: only the demonstrations k with k % N == i");
  AddRobotOptions(cmd, &a->robot);
  return [a] { RunDemos(*a); };
}

}  // namespace wts::cli
