// wts train-policy --data D.h5 [--data D2.h5 ...] --out P.wtsp
//                  [--epochs E --batch-size B --window W --lr LR --beta B --seed S --val-fraction F --threads
//                  T
//                   --config FILE.json --robot NAME | --urdf FILE]
// Trains the behaviour-cloning policy (learning/policy_model.h, the paper's network by default; --config
// takes a JSON object of PolicyConfig fields) on demonstration files (wts demos) with the paper's loss
// (point matching over the gripper's points, GripperPointsT of the robot, plus the weighted gripper BCE) and
// Adam at --lr (the paper's 1e-4). The best epoch (lowest validation loss) is written to --out atomically
// after every improvement; --out is never overwritten and the run owns it throughout. Deterministic for any
// --threads. stderr: one line per epoch; stdout: the summary JSON, one line, last.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"
#include "core/output_lock.h"
#include "core/stopwatch.h"
#include "experiments/commands.h"
#include "experiments/robot_args.h"
#include "methods/policy_data.h"
#include "robot/robot_source.h"
#include "sim/execution.h"

namespace wts::cli {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

struct TrainPolicyArgs {
  RobotArgs robot;
  std::vector<std::string> data;
  std::string out;
  std::string config;
  int epochs = 10;
  int batch_size = 8;
  int window = 0;
  double lr = 1e-4;
  uint64_t seed = 0;
  double val_fraction = 0.1;
  double beta = 1e-3;
  int threads = 0;
};

void RunTrainPolicy(const TrainPolicyArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  learning::PolicyConfig config;
  if (!a.config.empty()) {
    const nlohmann::json j = nlohmann::json::parse(ReadFile(a.config), nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || !j.is_object()) throw InputError("--config " + a.config + ": not a JSON object");
    try {
      config = learning::PolicyConfig::FromJson(j);
    } catch (const InputError& e) {
      throw InputError("--config " + a.config + ": " + e.what());
    }
  }
  if (a.out.empty()) throw InputError("--out: expected a file name");
  const fs::path out(a.out);
  const OutputLock lock(out);
  if (fs::exists(out))
    throw InputError("--out " + out.string() + " exists: delete it or choose another --out");
  const RobotModel model = LoadRobot(a.robot);
  const PolicyData data = LoadPolicyData(a.data);
  if (data.robot != model.name())
    throw InputError(a.data.front() + ": demonstrations of robot " + data.robot + ", not " + model.name() +
                     " (pass --robot or --urdf)");
  learning::PolicyTrainOptions options;
  options.epochs = a.epochs;
  options.batch_size = a.batch_size;
  options.window = a.window;
  options.seed = a.seed;
  options.validation_fraction = a.val_fraction;
  options.adam.lr = a.lr;
  options.loss.beta = a.beta;
  options.threads = ResolveThreads(a.threads);
  const std::vector<Vec3> points = GripperPointsT(model);
  options.loss.gripper_points.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i)
    options.loss.gripper_points.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  options.checkpoint = out.string();
  options.checkpoint_extra = {{"skill", data.skill}, {"robot", data.robot}, {"data", a.data}};
  std::string why;
  if (!options.IsValid(&why)) throw InputError("training options: " + why);
  learning::PolicyNetwork<float> policy(config, a.seed);
  std::fprintf(stderr,
               "wts train-policy: %zu sequences (%d demonstrations, %d without success), %lld parameters\n",
               data.sequences.size(), data.demonstrations, data.without_success,
               static_cast<long long>(policy.parameters().size()));
  const learning::PolicyTrainSummary summary = learning::TrainPolicy(policy, data.sequences, options);
  Json s;
  s["out"] = out.string();
  s["skill"] = data.skill;
  s["parameters"] = policy.parameters().size();
  s["demonstrations"] = data.demonstrations;
  s["without_success"] = data.without_success;
  s["skipped_steps"] = data.skipped_steps;
  s["remembered_steps"] = data.remembered_steps;
  s["training"] = options.ToJson();
  s["summary"] = summary.ToJson();
  s["threads"] = options.threads;
  s["seconds"] = MsSince(t0) / 1000.0;
  std::printf("%s\n", s.dump().c_str());
  std::fflush(stdout);
}

}  // namespace

Runner AddTrainPolicyCommand(CLI::App& app) {
  auto a = std::make_shared<TrainPolicyArgs>();
  CLI::App* cmd =
      app.add_subcommand("train-policy", "demonstrations -> a behaviour-cloned skill's policy (.wtsp)");
  cmd->add_option("--data", a->data, "demonstration file (wts demos), repeatable")->required();
  cmd->add_option("--out", a->out, "policy checkpoint (.wtsp), written atomically at every better epoch")
      ->required();
  cmd->add_option("--config", a->config, "JSON object of network sizes (default: the paper's network)");
  cmd->add_option("--epochs", a->epochs, "epochs")->capture_default_str()->check(CLI::Range(1, 100000));
  cmd->add_option("--batch-size", a->batch_size, "sequences per Adam step")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--window", a->window,
                  "truncated back-propagation through time, steps (0 = whole sequences)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--lr", a->lr, "Adam learning rate (paper: 1e-4)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--beta", a->beta,
                  "weight of the gripper BCE against the point-matching loss (paper: 1e-3)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", a->seed, "initialisation, split and shuffles")->capture_default_str();
  cmd->add_option("--val-fraction", a->val_fraction, "sequences held out for validation")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.9));
  cmd->add_option("--threads", a->threads,
                  "sequences of a batch in parallel (0 = every core); results do not depend on it")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  AddRobotOptions(cmd, &a->robot);
  return [a] { RunTrainPolicy(*a); };
}

}  // namespace wts::cli
