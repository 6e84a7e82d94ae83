// wts train --data A.h5[,B.h5...] --model graph|graph-eef|pointnet-joint|pointnet-cartesian|cvae --out M.wtsm
//           [--preset small|paper --config models/configs/x.yaml --skill grasp|place --epochs E --batch B
//            --seed S --threads T --lr LR --clip-grad-norm C --weight-decay D --yaw-augmentation DEG
//            --val-fraction F --pos-weight W
//            --keypoints links|links+gripper --pos-scale U --position-messages --select auc|scene-auc
//            --resume]
// Trains the affordance model on rollout datasets (learning/trainer.h): a validation split by scene, Adam,
// the best epoch by validation AUC, pooled or within-scene (--select; then loss) written to --out as a
// checkpoint whose header records the
// architecture, the preset, the training options, the datasets' fingerprints and the summary.
// --resume keeps a training state beside the checkpoint (M.wtsm.state, .state.best, .state.adam, written
// after every epoch) and continues from it when it exists: rerun the same command after an interruption,
// or with a larger --epochs to extend a finished run; the result equals an uninterrupted run.
// --model cvae trains the Generative baseline's conditional VAE (learning/cvae_trainer.h) on the successful
// samples only, with the same split, batches, Adam flags, threads rule and header extras; the best epoch is
// the lowest validation loss. Its own flags: --latent Z and --beta B (default 8 and 0.1, CvaeSettings'); the
// joint limits that normalise q are the datasets' robot's. --resume, --pos-weight, --select,
// --yaw-augmentation and mpirun are refused for it.
// stderr: one line per epoch (and a progress bar on a terminal); stdout: the summary JSON, one line, last.
// The trained parameters depend only on the flags and the data, not on --threads.
//
// Under mpirun (data parallel): each rank computes the gradients of its scenes of every batch (the batch's
// k-th scene on rank k % N), and every rank sums all of them in the batch's scene order after a gather, so
// the parameters are bit-identical to the single-process run's for any number of ranks; validation scenes are
// split the same way. Rank 0 holds the lock, writes the checkpoint and the training state and prints; every
// rank reads the state on --resume. --threads 0 means one thread per rank there.
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/mpi.h"
#include "core/output_lock.h"
#include "experiments/commands.h"
#include "experiments/flag_checks.h"
#include "experiments/robot_args.h"
#include "learning/cvae.h"
#include "learning/cvae_trainer.h"
#include "learning/model.h"
#include "learning/network_config.h"
#include "learning/train_options.h"
#include "learning/trainer.h"
#include "methods/learning_data.h"

namespace wts::cli {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

// The library's defaults, shown by --help and used when a flag is not given.
const learning::TrainOptions& Defaults() {
  static const learning::TrainOptions defaults;
  return defaults;
}

struct TrainArgs {
  std::vector<std::string> data;
  std::string skill;  // empty = the datasets' (they must agree)
  std::string model;
  std::string preset;  // empty = the config file's (default small)
  std::string config;
  std::string keypoints = kDefaultKeypoints;
  double pos_scale = 0.0;          // 0 = the --config's pos_scale, else kDefaultPosScale
  bool position_messages = false;  // true = on; false = the --config's (default off)
  int epochs = Defaults().epochs;
  int batch = Defaults().batch_size;
  uint64_t seed = Defaults().seed;
  int threads = 0;  // 0 = every core
  double lr = Defaults().adam.lr;
  double val_fraction = Defaults().validation_fraction;
  double pos_weight = Defaults().pos_weight;
  double clip_grad_norm = Defaults().adam.clip_grad_norm;  // 0 = off
  double weight_decay = Defaults().adam.weight_decay;
  double yaw_augmentation_deg = Defaults().yaw_augmentation * 180.0 / std::numbers::pi;  // 0 = off
  std::string select = learning::ToString(Defaults().selection);
  std::string out;
  bool resume = false;
  int latent = 0;            // cvae: Z (0 = CvaeSettings' 8)
  double beta = -1;          // cvae: KL weight (< 0 = CvaeSettings' 0.1)
  RobotArgs robot;           // when named, the datasets must have been recorded with it
  bool robot_named = false;  // --robot or --urdf given
};

// The length unit wts train gives the network unless told (NetworkSizes::pos_scale): decimetres. In metres
// the graph model fell to a constant predictor on 2400 samples (docs/network.md "Input unit").
constexpr double kDefaultPosScale = 10.0;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The architecture: --config (if any), then --model and --preset, then the robot's sizes from the data.
learning::ModelConfig MakeConfig(const TrainArgs& a, const LearningData& data) {
  learning::ModelConfig config;
  if (!a.config.empty()) {
    if (!fs::is_regular_file(a.config)) throw InputError("--config " + a.config + ": no such file");
    try {
      config = learning::ModelConfig::FromYamlFile(a.config);
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      throw InputError("--config " + a.config + ": " + e.what());
    }
  }
  config.architecture = a.model;
  if (!a.preset.empty()) config.preset = a.preset;
  if (a.pos_scale > 0)
    config.overrides["pos_scale"] = a.pos_scale;
  else if (!config.overrides.contains("pos_scale"))
    config.overrides["pos_scale"] = kDefaultPosScale;
  if (a.position_messages) config.overrides["position_messages"] = true;
  config.dof = data.nq;
  config.num_keypoints = data.num_keypoints;
  config.robot_nodes.clear();
  if (a.model == "cvae") {  // q normalised by the robot's joint limits (learning/cvae.h)
    const RobotModel robot = LearningRobot(data.robot);
    config.overrides["q_lower"] =
        std::vector<double>(robot.lower().data(), robot.lower().data() + robot.nq());
    config.overrides["q_upper"] =
        std::vector<double>(robot.upper().data(), robot.upper().data() + robot.nq());
    if (a.latent > 0) config.overrides["Z"] = a.latent;
    if (a.beta >= 0) config.overrides["beta"] = a.beta;
  }
  if (a.model == "graph-eef")
    config.robot_nodes =
        GripperKeypointIndices(LearningRobot(data.robot, KeypointSetOptions(data.keypoints)));
  return config;
}

// The checks the flags' validators cannot make (one flag against another, or a library's rule); each error
// names its flag. Returns the checkpoint selection of --select.
learning::CheckpointSelection CheckFlags(const TrainArgs& a) {
  if (a.position_messages && !learning::HasGatLayers(a.model))
    throw InputError("--position-messages: needs --model graph or graph-eef, not " + a.model);
  if (a.model == "cvae") {  // what the CVAE trainer does not take (learning/cvae_trainer.h)
    if (a.resume)
      throw InputError("--resume: not supported for --model cvae (its training keeps no state; train again)");
    if (a.pos_weight != Defaults().pos_weight)
      throw InputError("--pos-weight: --model cvae has no BCE weight");
    if (a.select != learning::ToString(Defaults().selection))
      throw InputError("--select: --model cvae picks its best epoch by the validation loss");
    if (a.yaw_augmentation_deg > 0) throw InputError("--yaw-augmentation: not supported for --model cvae");
    if (mpi::Distributed()) throw InputError("--model cvae: not under mpirun (one process only)");
  } else {
    if (a.latent != 0) throw InputError("--latent: only --model cvae has a latent space");
    if (a.beta >= 0) throw InputError("--beta: only --model cvae has a KL weight");
  }
  KeypointSetOptions(a.keypoints);  // InputError naming --keypoints
  learning::CheckpointSelection selection;
  try {
    selection = learning::ParseCheckpointSelection(a.select);
  } catch (const InputError& e) {
    throw InputError(std::string("--select: ") + e.what());
  }
  if (a.pos_scale != 0) {  // the model config's rule, named by the flag (0 = the --config's or the default)
    try {
      learning::ModelConfig::FromJson({{"overrides", {{"pos_scale", a.pos_scale}}}});
    } catch (const std::exception& e) {
      throw InputError("--pos-scale " + std::to_string(a.pos_scale) + ": " + e.what());
    }
  }
  if (a.out.empty()) throw InputError("--out: expected a file name");
  CheckFileNameText(a.out, "--out");
  const fs::path out(a.out);
  const std::string state = a.out + ".state";
  if (fs::exists(out) && !(a.resume && fs::exists(state)))
    throw InputError("--out " + a.out + " exists: delete it or choose another --out" +
                     (a.resume ? " (no training state " + state + " to resume)" : ""));
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  if (!fs::is_directory(parent)) throw InputError("--out " + a.out + ": no folder " + parent.string());
  return selection;
}

// The datasets, with a line on stderr for the scenes skipped; --yaw-augmentation must suit their robot.
LearningData LoadData(const TrainArgs& a) {
  LearningData data = LoadLearningData(a.data, a.skill, a.keypoints);
  if (data.skipped_scenes > 0 && mpi::Rank() == 0)
    std::fprintf(stderr, "wts train: skipped %d scenes without target points (%ld samples)\n",
                 data.skipped_scenes, data.skipped_samples);
  return data;
}

// --robot / --urdf, when given, must name the robot the datasets were recorded with (the key points are
// computed with that robot).
void CheckRobotFlag(const TrainArgs& a, const LearningData& data) {
  if (!a.robot_named) return;
  const RobotModel robot = LoadRobot(a.robot, KeypointSetOptions(a.keypoints));  // InputError naming it
  if (robot.name() == data.robot && robot.nq() == data.nq &&
      static_cast<int>(robot.keypoints().size()) == data.num_keypoints)
    return;
  const std::string flag = a.robot.urdf.empty() ? "--robot " + a.robot.robot : "--urdf " + a.robot.urdf;
  throw InputError(flag + ": robot " + robot.name() + " (" + std::to_string(robot.nq()) + " joints), but " +
                   data.files.front() + " was recorded with robot " + data.robot + " (" +
                   std::to_string(data.nq) + " joints)");
}

void CheckYawAugmentation(const TrainArgs& a, const LearningData& data) {
  if (a.yaw_augmentation_deg > 0 &&
      !FirstJointTurnsAboutBaseZ(LearningRobot(data.robot, KeypointSetOptions(a.keypoints))))
    throw InputError(
        "--yaw-augmentation: robot " + data.robot +
        ": its first joint does not turn the key points about the base z axis, so a turned scene is "
        "not the same situation");
}

std::unique_ptr<learning::AffordanceModel<float>> MakeModel(const TrainArgs& a,
                                                            const learning::ModelConfig& config) {
  try {
    return learning::MakeModel<float>(config, a.seed);
  } catch (const std::exception& e) {
    throw InputError(std::string(a.config.empty() ? "model settings" : "--config " + a.config) + ": " +
                     e.what());
  }
}

learning::TrainOptions MakeTrainOptions(const TrainArgs& a, learning::CheckpointSelection selection,
                                        const LearningData& data, const learning::ModelConfig& config) {
  learning::TrainOptions options;
  options.epochs = a.epochs;
  options.batch_size = a.batch;
  options.seed = a.seed;
  options.validation_fraction = a.val_fraction;
  options.pos_weight = a.pos_weight;
  options.adam.lr = a.lr;
  options.adam.clip_grad_norm = a.clip_grad_norm;
  options.adam.weight_decay = a.weight_decay;
  options.yaw_augmentation = a.yaw_augmentation_deg * std::numbers::pi / 180.0;
  options.selection = selection;
  options.threads =
      mpi::Distributed() && a.threads == 0 ? 1 : ResolveThreads(a.threads);  // one rank per core
  options.progress = true;
  options.checkpoint = a.out;
  if (a.resume) options.state = a.out + ".state";
  options.checkpoint_extra = {{"robot", data.robot},
                              {"skill", data.skill},
                              {"keypoints", data.keypoints},
                              {"preset", config.preset},
                              {"model_config", config.ToJson()},
                              {"data", data.ToJson()}};
  return options;
}

// The summary JSON line of wts train.
Json SummaryJson(const TrainArgs& a, const LearningData& data, const learning::ModelConfig& config,
                 size_t parameters, const learning::TrainSummary& summary, int threads) {
  const learning::EpochStats* best = summary.best();
  auto opt = [](const std::optional<double>& x) { return x ? Json(*x) : Json(nullptr); };
  return Json{{"out", a.out},
              {"model", config.architecture},
              {"preset", config.preset},
              {"skill", data.skill},
              {"keypoints", data.keypoints},
              {"parameters", parameters},
              {"best_epoch", summary.best_epoch},
              {"select", a.select},
              {"epochs", a.epochs},
              {"val_accuracy", best ? opt(best->val_accuracy) : Json(nullptr)},
              {"val_auc", best ? opt(best->val_auc) : Json(nullptr)},
              {"val_scene_auc", best ? opt(best->val_scene_auc) : Json(nullptr)},
              {"val_top1", best ? opt(best->val_top1) : Json(nullptr)},
              {"val_top1_chance", best ? opt(best->val_top1_chance) : Json(nullptr)},
              {"val_loss", best ? opt(best->val_loss) : Json(nullptr)},
              {"majority_accuracy", summary.majority_accuracy},
              {"pos_weight", summary.pos_weight},
              {"train_seconds", summary.train_seconds},
              {"time_to_best", summary.time_to_best},
              {"samples", data.samples},
              {"positives", data.positives},
              {"scenes", data.scenes.size()},
              {"train_scenes", summary.train_scenes},
              {"val_scenes", summary.val_scenes},
              {"train_samples", summary.train_samples},
              {"val_samples", summary.val_samples},
              {"skipped_scenes", data.skipped_scenes},
              {"threads", threads}};
}

// The summary JSON line of wts train --model cvae.
Json CvaeSummaryJson(const TrainArgs& a, const LearningData& data, const learning::CvaeModel<float>& model,
                     const learning::CvaeTrainSummary& summary, int threads) {
  const learning::CvaeEpochStats* best = summary.best();
  auto opt = [](const std::optional<double>& x) { return x ? Json(*x) : Json(nullptr); };
  return Json{{"out", a.out},
              {"model", "cvae"},
              {"preset", model.config().preset},
              {"skill", data.skill},
              {"parameters", static_cast<size_t>(model.parameters().size())},
              {"latent", model.settings().Z},
              {"beta", model.settings().beta},
              {"best_epoch", summary.best_epoch},
              {"epochs", a.epochs},
              {"val_loss", best ? opt(best->val_loss) : Json(nullptr)},
              {"val_recon", best ? opt(best->val_recon) : Json(nullptr)},
              {"val_kl", best ? opt(best->val_kl) : Json(nullptr)},
              {"train_loss", best ? Json(best->train_loss) : Json(nullptr)},
              {"train_seconds", summary.train_seconds},
              {"time_to_best", summary.time_to_best},
              {"samples", summary.samples},
              {"scenes", summary.scenes},
              {"skipped_scenes", summary.skipped_scenes},
              {"skipped_scenes_without_target", data.skipped_scenes},
              {"train_scenes", summary.train_scenes},
              {"val_scenes", summary.val_scenes},
              {"train_samples", summary.train_samples},
              {"val_samples", summary.val_samples},
              {"threads", threads}};
}

// --model cvae: the positives of the datasets into the conditional VAE.
void RunTrainCvae(const TrainArgs& a, learning::CheckpointSelection selection, const LearningData& data,
                  const learning::ModelConfig& config) {
  std::unique_ptr<learning::CvaeModel<float>> model;
  try {
    model = std::make_unique<learning::CvaeModel<float>>(config, a.seed);
  } catch (const InputError& e) {
    throw InputError(std::string(a.config.empty() ? "model settings" : "--config " + a.config) + ": " +
                     e.what());
  }
  const learning::TrainOptions options = MakeTrainOptions(a, selection, data, config);
  std::fprintf(stderr,
               "wts train: cvae (%s, Z %d, beta %g), %zu parameters, %zu scenes, %ld samples (%ld positive: "
               "the training samples), %d threads\n",
               config.preset.c_str(), model->settings().Z, model->settings().beta,
               static_cast<size_t>(model->parameters().size()), data.scenes.size(), data.samples,
               data.positives, options.threads);
  const learning::CvaeTrainSummary summary = learning::TrainCvae(*model, data.scenes, options);
  std::printf("%s\n", CvaeSummaryJson(a, data, *model, summary, options.threads).dump().c_str());
  std::fflush(stdout);
}

void RunTrain(const TrainArgs& a) {
  const learning::CheckpointSelection selection = CheckFlags(a);
  // Held to the end: no other run writes --out or its training state meanwhile. Under mpirun rank 0 holds
  // it and writes; every rank trains the same parameters.
  std::optional<OutputLock> lock;
  if (mpi::Rank() == 0) lock.emplace(a.out);
  const LearningData data = LoadData(a);
  CheckRobotFlag(a, data);
  const learning::ModelConfig config = MakeConfig(a, data);
  CheckYawAugmentation(a, data);
  if (a.model == "cvae") return RunTrainCvae(a, selection, data, config);
  const std::unique_ptr<learning::AffordanceModel<float>> model = MakeModel(a, config);
  const learning::TrainOptions options = MakeTrainOptions(a, selection, data, config);
  if (mpi::Rank() == 0)
    std::fprintf(
        stderr,
        "wts train: %s (%s), %zu parameters, %zu scenes, %ld samples (%ld positive), %d threads x %d "
        "processes\n",
        config.architecture.c_str(), config.preset.c_str(), static_cast<size_t>(model->parameters().size()),
        data.scenes.size(), data.samples, data.positives, options.threads, mpi::Size());
  const learning::TrainSummary summary = learning::Train(*model, data.scenes, options);
  if (mpi::Rank() != 0) return;
  const Json j =
      SummaryJson(a, data, config, static_cast<size_t>(model->parameters().size()), summary, options.threads);
  std::printf("%s\n", j.dump().c_str());
  std::fflush(stdout);
}

}  // namespace

Runner AddTrainCommand(CLI::App& app) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* cmd =
      app.add_subcommand("train", "train the affordance model on rollout datasets -> a checkpoint");
  cmd->add_option("--data", a->data, "rollout datasets (wts collect), comma-separated")
      ->required()
      ->check(FileList());
  cmd->add_option("--model", a->model,
                  "graph | graph-eef | pointnet-joint | pointnet-cartesian | cvae (the Generative baseline's "
                  "conditional VAE, trained on the successful samples)")
      ->required()
      ->check(CLI::IsMember({"graph", "graph-eef", "pointnet-joint", "pointnet-cartesian", "cvae"}));
  cmd->add_option("--latent", a->latent, "cvae: latent size Z (0 = 8)")->check(CLI::Range(0, 256));
  cmd->add_option("--beta", a->beta, "cvae: weight of the KL term (default 0.1; docs/network.md)")
      ->check(RealIn(0, 1e6, "[]"));
  cmd->add_option("--preset", a->preset, "small | paper (default: the --config file's, else small)")
      ->check(CLI::IsMember({"small", "paper"}));
  cmd->add_option("--config", a->config, "model settings file (YAML, models/configs/*.yaml)");
  cmd->add_option("--skill", a->skill,
                  "grasp | place: the datasets' skill (default: theirs, which must agree)")
      ->check(CLI::IsMember({"grasp", "place"}));
  cmd->add_option(
         "--keypoints", a->keypoints,
         "robot key points: links (the links' centres of mass, the paper's) | links+gripper (and the tool "
         "point and open fingertips)")
      ->capture_default_str();
  cmd->add_option(
         "--pos-scale", a->pos_scale,
         "network length unit, per metre (10 = decimetres; 1 = metres, the presets'; 0 = the --config's "
         "pos_scale, else 10)")
      ->capture_default_str();
  cmd->add_flag("--position-messages", a->position_messages,
                "graph models: GATv2 messages also carry the edge's relative position (docs/network.md "
                "\"Position messages\"; off = PyG's GATv2Conv, the paper's)");
  cmd->add_option("--epochs", a->epochs, "training epochs")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--batch", a->batch, "samples per batch (whole scenes grouped)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--seed", a->seed, "initialisation, split and shuffles")->capture_default_str();
  cmd->add_option("--threads", a->threads, "scenes of a batch in parallel (0 = every core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--lr", a->lr, "Adam learning rate (paper: 1e-4, constant)")
      ->capture_default_str()
      ->check(RealIn(0, 1, "()"));
  cmd->add_option("--clip-grad-norm", a->clip_grad_norm,
                  "Adam: clip each batch's gradient to this L2 norm (0 = off)")
      ->capture_default_str()
      ->check(RealIn(0, kInf, "[)"));
  cmd->add_option("--weight-decay", a->weight_decay, "Adam: decoupled (AdamW) weight decay (0 = off)")
      ->capture_default_str()
      ->check(RealIn(0, 1, "[)"));
  cmd->add_option(
         "--yaw-augmentation", a->yaw_augmentation_deg,
         "turn each training scene per epoch by a random angle within +-this (degrees) about the robot "
         "base's z axis, key points and q0 with it (0 = off; docs/learning.md \"Yaw augmentation\")")
      ->capture_default_str()
      ->check(RealIn(0, 180, "[]", "degrees"));
  cmd->add_option("--val-fraction", a->val_fraction, "validation scenes (split by scene)")
      ->capture_default_str()
      ->check(RealIn(0, 1, "[)"));
  cmd->add_option(
         "--select", a->select,
         "best epoch by: auc (pooled validation ROC AUC) | scene-auc (mean within-scene AUC: ranking one "
         "scene's starts, what Ours uses)")
      ->capture_default_str();
  cmd->add_option("--pos-weight", a->pos_weight,
                  "BCE weight of positives (0 = negatives / positives of the training split)")
      ->capture_default_str()
      ->check(RealIn(0, kInf, "[)"));
  cmd->add_option("--out", a->out, "checkpoint file (.wtsm); the best epoch, written atomically")->required();
  cmd->add_flag("--resume", a->resume,
                "keep a training state in <out>.state* and continue from it if it exists");
  AddRobotOptions(cmd, &a->robot);
  return [a, cmd] {
    a->data = SplitFileLists(a->data);
    a->robot_named = cmd->count("--robot") + cmd->count("--urdf") > 0;
    RunTrain(*a);
  };
}

}  // namespace wts::cli
