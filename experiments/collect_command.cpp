// wts collect --skill grasp|place --env N --scenes K --configs-per-scene M --seed S --out FILE.h5
//             [--threads T --extra-negatives F --noise none|gaussian|stereo|kinect --skill-noise-salt K
//             --shard i/N
//              --robot NAME | --urdf FILE]
// Training rollouts (sim/episode.h CollectScene) for scenes 0..K-1 into one HDF5 dataset (sim/dataset.h).
// The run writes FILE.h5.partial, scene by scene (each flushed when written); a rerun with the same flags
// resumes it, skipping the scenes already complete; Finish renames it to FILE.h5 once all K are in. A
// finished FILE.h5 is never overwritten. The run owns FILE.h5 throughout (core/output_lock.h): a second run
// on the same --out is refused while the first runs. The content depends only on the flags, not on
// --threads.
// stderr: one progress line per scene; stdout: the summary JSON, one line, last.
//
// --shard i/N: only the scenes k with k % N == i (each scene's streams depend only on the flags and k, so its
// record is the unsharded run's). The shard's dataset is a complete dataset of its own: its scene j is scene
// k = i + j * N of the run, and its header's settings_json is the unsharded one with "shard": "i/N" added
// (a .partial of another shard is refused like one of other flags). `wts merge` joins the shards into the
// unsharded run's dataset.
//
// Under mpirun (experiments/distributed.h): the ranks split the scenes into blocks and rank 0 writes the
// merged dataset, equal to the single-process run's; --threads 0 means one thread per rank there.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/mpi.h"
#include "core/output_lock.h"
#include "core/stopwatch.h"
#include "experiments/commands.h"
#include "experiments/distributed.h"
#include "experiments/objects_flag.h"
#include "experiments/robot_args.h"
#include "experiments/run_summary.h"
#include "experiments/shard.h"
#include "experiments/skill_policy_flag.h"
#include "perception/depth_noise.h"
#include "sim/dataset.h"
#include "sim/episode.h"

namespace wts::cli {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

// The library's defaults: one place for each.
const CollectOptions& CollectDefaults() {
  static const CollectOptions defaults;
  return defaults;
}

struct CollectArgs {
  RobotArgs robot;
  std::string skill = "grasp";
  int env = 1;
  int scenes = 1;
  int configs_per_scene = CollectDefaults().configs_per_scene;
  uint64_t seed = 0;
  std::string out;
  int threads = 0;              // 0 = every core
  std::string extra_negatives;  // empty = CollectOptions' (parsed by std::stod, as the datasets were)
  std::string noise;            // empty = DefaultEpisodeOptions' (kinect)
  uint64_t skill_noise_salt = CollectDefaults().skill_noise_salt;
  std::string shard;  // "" or "i/N"
  std::string skill_policy = "scripted";
  ObjectsArgs objects;
};

// "x" with 0 <= x <= 1, parsed by std::stod. Throws InputError naming `option` otherwise.
double ParseFraction(const std::string& text, const std::string& option) {
  double x = 0;
  try {
    size_t used = 0;
    x = std::stod(text, &used);
    if (used != text.size()) throw std::invalid_argument(text);
  } catch (const std::exception&) {
    throw InputError(option + " " + text + ": not a number");
  }
  if (!(x >= 0.0 && x <= 1.0)) throw InputError(option + " " + text + ": expected a fraction in [0, 1]");
  return x;
}

CollectOptions MakeCollectOptions(const CollectArgs& a) {
  const Task task = ParseTask(a.skill);
  CollectOptions options;
  options.episode = DefaultEpisodeOptions(a.env, task);
  options.configs_per_scene = a.configs_per_scene;
  if (!a.extra_negatives.empty())
    options.extra_negative_fraction = ParseFraction(a.extra_negatives, "--extra-negatives");
  options.skill_noise_salt = a.skill_noise_salt;
  if (!a.noise.empty()) {
    NoiseModel model;
    try {
      model = ParseNoiseModel(a.noise);
    } catch (const InputError&) {
      throw InputError("--noise " + a.noise + ": expected none, gaussian, stereo or kinect");
    }
    options.episode.observe.noise.model = model;    // head + initial wrist observation
    options.episode.execution.noise.model = model;  // the skill's wrist stream
  }
  std::string why;
  if (!options.IsValid(&why)) throw InputError("collect options: " + why);
  if (a.skill_policy != "scripted") UseSkillPolicyFlag(a.skill_policy, &options.episode);
  UseObjectsFlag(a.objects, a.robot, &options.episode.env);
  return options;
}

// What every shard of a run shares: made once per process.
struct CollectJob {
  CollectOptions options;
  int threads = 1;
  RobotModel model;  // shared read-only by the workers (CollectScene takes const&)
};

void CollectShard(const CollectArgs& a, const CollectJob& job, const Shard& shard, const fs::path& out,
                  bool print_summary);

void RunCollect(const CollectArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const CollectOptions options = MakeCollectOptions(a);  // flags first: each error names its flag
  if (a.out.empty()) throw InputError("--out: expected a file name");
  const fs::path out(a.out);
  if (mpi::Distributed()) {
    if (!a.shard.empty()) throw InputError("--shard: not under mpirun (the ranks split the run themselves)");
    const CollectJob job{options, a.threads == 0 ? 1 : a.threads, LoadRobot(a.robot)};  // one rank per core
    RunBlocks(MergeKind::Collect, a.scenes, out, ".h5", t0, job.threads,
              [&](const Shard& block, const fs::path& file) {
                CollectShard(a, job, block, file, /*print_summary=*/false);
              });
    return;
  }
  const int threads = ResolveThreads(a.threads);
  const Shard shard = a.shard.empty() ? Shard{} : ParseShard(a.shard);
  CheckShardNotEmpty(shard, a.scenes, "--scenes");
  const CollectJob job{options, threads, LoadRobot(a.robot)};
  CollectShard(a, job, shard, out, /*print_summary=*/true);
}

// The scenes of `shard` (all of them for an inactive one) into the dataset `out`.
void CollectShard(const CollectArgs& a, const CollectJob& job, const Shard& shard, const fs::path& out,
                  bool print_summary) {
  const auto t0 = std::chrono::steady_clock::now();
  const CollectOptions& options = job.options;
  const RobotModel& model = job.model;
  const int threads = job.threads;
  const OutputLock lock(out);  // held to the end: no other run writes <out> or its .partial meanwhile
  if (fs::exists(out))
    throw InputError("--out " + out.string() + " exists: delete it or choose another --out");

  DatasetHeader header;
  header.skill = a.skill;
  header.robot = model.name();
  header.nq = model.nq();
  header.joint_names = model.joint_names();
  header.settings_json =
      WithObjectSetSettings(CollectSettingsJson(options, a.seed, a.scenes), options.episode.env);
  if (shard.active()) header.settings_json = ShardSettingsJson(header.settings_json, shard);
  DatasetWriter writer = DatasetWriter::Open(out, header);  // resumes a .partial with the same header

  // This run's scenes are j = 0..n-1 in the file, scene k = j * step + first of the collection.
  const int n = shard.Size(a.scenes), first = shard.index, step = shard.active() ? shard.count : 1;
  std::vector<int> todo, resumed;
  for (int j = 0; j < n; ++j) (writer.HasScene(j) ? resumed : todo).push_back(j);
  if (!resumed.empty() || writer.NumDropped() > 0)
    std::fprintf(stderr, "wts collect: resuming %s: %zu of %d scenes complete, %d incomplete dropped\n",
                 writer.partial_path().c_str(), resumed.size(), n, writer.NumDropped());

  std::vector<CollectCounts> counts(static_cast<size_t>(n));
  std::mutex print_mutex;
  int done = 0;
  ParallelFor(todo, threads, [&](int j) {
    const auto ts = std::chrono::steady_clock::now();
    const int i = first + j * step;  // the scene's index in the collection: its streams
    const SceneRecord record = CollectScene(model, options, a.seed, i);
    writer.WriteScene(j, record);  // thread-safe (one process-wide HDF5 lock), flushed on return
    CollectCounts c;
    c.Add(record);
    counts[static_cast<size_t>(j)] = c;  // each worker writes its own scenes' slots
    std::lock_guard<std::mutex> lock(print_mutex);
    ++done;
    std::fprintf(stderr,
                 "wts collect: scene %d done (%zu/%d) in %.1f s: %ld samples, %ld positive, %ld negative "
                 "(%ld facing away)\n",
                 i, resumed.size() + done, n, MsSince(ts) / 1000.0, c.samples, c.positives, c.negatives,
                 c.extra_negatives);
    std::fflush(stderr);
  });
  writer.Finish();

  // The summary covers the whole dataset: the resumed scenes are read back from the finished file.
  if (!resumed.empty()) {
    const DatasetReader reader(out);
    for (int j : resumed) counts[static_cast<size_t>(j)].Add(reader.ReadScene(j));
  }
  if (!print_summary) return;
  CollectCounts total;
  for (const CollectCounts& c : counts) total.Add(c);
  const std::string summary =
      CollectSummaryLine(out, a.skill, header.settings_json, total,
                         CollectRunFacts{resumed.size(), writer.NumDropped(), threads, MsSince(t0) / 1000.0});
  std::printf("%s\n", summary.c_str());
  std::fflush(stdout);
}

}  // namespace

Runner AddCollectCommand(CLI::App& app) {
  auto a = std::make_shared<CollectArgs>();
  CLI::App* cmd =
      app.add_subcommand("collect", "training rollouts in generated scenes -> an HDF5 dataset (resumable)");
  cmd->add_option("--skill", a->skill, "grasp or place")
      ->capture_default_str()
      ->check(CLI::IsMember({"grasp", "place"}));
  cmd->add_option("--env", a->env, "environment type 1..6")->required()->check(CLI::Range(1, 6));
  cmd->add_option("--scenes", a->scenes, "scenes 0..K-1")
      ->required()
      ->check(CLI::Range(1, std::numeric_limits<int>::max()));
  cmd->add_option("--configs-per-scene", a->configs_per_scene, "start configurations rolled out per scene")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--seed", a->seed, "collection seed (training scenes never coincide with evaluation ones)")
      ->capture_default_str();
  cmd->add_option("--out", a->out, "dataset file (.h5); written as <out>.partial until finished")->required();
  cmd->add_option("--threads", a->threads, "worker threads, one scene each (0 = every core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  char fraction[32];
  std::snprintf(fraction, sizeof fraction, "%g", CollectDefaults().extra_negative_fraction);
  cmd->add_option("--extra-negatives", a->extra_negatives,
                  std::string("fraction of each scene's samples that are facing-away negatives (default ") +
                      fraction + ")");
  cmd->add_option("--noise", a->noise,
                  "depth noise of every camera: none|gaussian|stereo|kinect (default kinect)");
  cmd->add_option("--skill-noise-salt", a->skill_noise_salt,
                  "other wrist noise for the skill, same scenes and starts (0 = the datasets'): how "
                  "repeatable labels are")
      ->capture_default_str();
  cmd->add_option("--shard", a->shard,
                  "i/N: only the scenes k with k % N == i (join the shards with wts merge)");
  AddSkillPolicyOption(cmd, &a->skill_policy);
  AddObjectsOptions(cmd, &a->objects);
  AddRobotOptions(cmd, &a->robot);
  return [a] { RunCollect(*a); };
}

}  // namespace wts::cli
