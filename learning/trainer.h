// Training the affordance model (paper, Appendix B.2): BCE with logits, Adam at a constant learning rate,
// a validation split BY SCENE, the best epoch (validation ROC AUC, then loss) kept as a checkpoint.
//
// Batches. A batch is batch_size consecutive samples of the epoch's stream: scenes in a shuffled order, each
// scene's samples in a shuffled order. A batch therefore holds a few whole scenes (a scene is split only at
// a batch boundary), and each of its scenes is encoded once (one ForwardBackward per scene: set abstraction
// is the expensive part, so a scene costs about one encoding per epoch instead of one per sample). The loss
// of a batch is the mean BCE over its samples.
//
// Threads and determinism. The scenes of a batch run on `threads` std::threads, each scene into its own
// gradient buffer (one slot per scene of the batch, reused across batches), and the slots are summed in the
// batch's scene order on the calling thread: the trained parameters are bit-identical for any thread count
// (given a model whose ForwardBackward does not depend on its Workspace's history). Every random draw
// (split, shuffles) comes from wts-style keyed streams of `seed` (no <random> distributions).
//
// pos_weight. The positives' weight in the BCE; <= 0 (the default) means negatives / positives of the
// training split, so that both classes weigh the same in the loss. The validation loss uses the same weight.
//
// Errors: std::runtime_error, one line naming the option, the scene (TrainScene::name) or the file.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "learning/adam.h"
#include "learning/model.h"

namespace wts::learning {

// One training scene: what the model sees and the labelled configurations rolled out in it.
struct TrainScene {
  std::string name;                        // for messages, e.g. "a.h5:/scenes/000003"
  SceneClouds<float> clouds;               // target (N_t >= 1, 3), obstacle (N_o, 3), robot base frame
  std::vector<RobotInput<float>> robots;   // (S)
  std::vector<float> labels;               // (S), 0 or 1
  // (S) or empty (= all false): true for a sample not drawn from the viewing sampler (the dataset's extra
  // facing-away negatives). Such samples train as any other; the within-scene ranking metrics leave them out,
  // since at deployment the candidates all come from the viewing sampler.
  std::vector<bool> extra;
};

// Which validation metric picks the best epoch (the checkpoint). Auc: the ROC AUC over every validation
// sample pooled, which also rewards telling easy scenes from hard ones. SceneAuc: the mean within-scene
// AUC (EpochStats::val_scene_auc), which is what choosing a start among one scene's candidates uses; in
// grasp env 6 the pooled AUC kept epoch 2 of 30 (within-scene 0.63, later epochs 0.70-0.72). Either way
// an undefined metric loses to a defined one, and ties go to the lower loss.
enum class CheckpointSelection { Auc, SceneAuc };
const char* ToString(CheckpointSelection selection);                    // "auc" | "scene-auc"
CheckpointSelection ParseCheckpointSelection(const std::string& name);  // throws std::invalid_argument

struct TrainOptions {
  int epochs = 10;
  int batch_size = 64;                 // samples per batch (see the header comment for how scenes group)
  uint64_t seed = 0;                   // split and shuffles
  double validation_fraction = 0.2;    // of the scenes (rounded, at least 1 scene each side when > 0)
  double pos_weight = 0.0;             // <= 0: negatives / positives of the training split
  AdamOptions adam;                    // lr 1e-4 by default (paper)
  CheckpointSelection selection = CheckpointSelection::Auc;  // what picks the best epoch (above)
  // Yaw augmentation (rad, 0 = off): each training scene of each epoch is turned about the robot base's z
  // axis by an angle drawn uniformly in [-yaw_augmentation, yaw_augmentation] (keyed by seed, epoch and
  // scene: independent of threads): both clouds and every key point are rotated, and q[0] is shifted by
  // the angle. That is the same physical situation when the robot's first joint turns the whole arm about
  // the base z axis (Sawyer's and Panda's do; the caller checks it, `wts train --yaw-augmentation`) and
  // the table is not in the clouds. Validation scenes are never turned. docs/learning.md "Yaw augmentation".
  double yaw_augmentation = 0.0;
  int threads = 1;                     // scenes of a batch in parallel; results do not depend on it
  bool progress = true;                // per-epoch line on stderr (+ a bar within the epoch on a terminal)
  std::string checkpoint;              // best checkpoint path (SaveCheckpoint, atomic); empty = none
  nlohmann::json checkpoint_extra = nlohmann::json::object();  // merged into the header's `extra`
  // Resumable training: empty = off. Otherwise, after every epoch the training state is written to
  // `state` (current parameters, a checkpoint whose header holds the epoch, the summary so far and the
  // settings), `state`.best (the best epoch's parameters) and `state`.adam (Adam's step count and moments).
  // If `state` exists when Train starts, training continues after its epoch (up to `epochs`, which may be
  // larger than before: extending a finished run); the result is bit-identical to an uninterrupted run
  // (shuffles are keyed by epoch). The other settings (except threads and progress), the model and the
  // scene/sample counts must equal the state's (std::runtime_error naming the field otherwise). The state
  // files are kept when training completes; delete them to start over.
  std::string state;
  bool IsValid(std::string* why) const;
  nlohmann::json ToJson() const;       // the settings (not checkpoint_extra)
};

// One epoch's metrics. Validation fields are absent (nullopt) without a validation split; the AUC is also
// absent when the validation split has only one class.
struct EpochStats {
  int epoch = 0;                       // 1-based
  double train_loss = 0.0;             // mean weighted BCE over the epoch's training samples (running)
  std::optional<double> val_loss;      // mean weighted BCE over the validation samples, after the epoch
  std::optional<double> val_accuracy;  // at p = 0.5 (logit >= 0 predicts success)
  std::optional<double> val_auc;       // exact ROC AUC, ties count 1/2
  // Within-scene ranking over the validation scenes' viewing samples (TrainScene::extra left out): what
  // choosing a start by the model can gain over a random start in the same scene.
  std::optional<double> val_scene_auc;  // mean per-scene ROC AUC over the scenes with both labels
  int val_ranked_scenes = 0;            // how many scenes that mean is over
  std::optional<double> val_top1;       // fraction of scenes whose best-scored sample succeeded
  std::optional<double> val_top1_chance;  // the same scenes' mean success fraction (a random pick)
  double seconds = 0.0;                // this epoch (training + validation)
};

struct TrainSummary {
  std::vector<EpochStats> epochs;
  int best_epoch = 0;                  // 1-based; 0 before the first epoch
  double train_seconds = 0.0;          // all epochs
  double time_to_best = 0.0;           // from the start of training to the end of the best epoch
  double majority_accuracy = 0.0;      // of the validation split (of the training split without one)
  double pos_weight = 1.0;             // the weight used
  long train_samples = 0, val_samples = 0;
  int train_scenes = 0, val_scenes = 0;
  long train_positives = 0, val_positives = 0;

  const EpochStats* best() const;      // nullptr before the first epoch
  nlohmann::json ToJson() const;       // every field + per-epoch array; absent metrics are null
  static TrainSummary FromJson(const nlohmann::json& j);  // inverse of ToJson; throws naming a bad field
  std::string BriefReport() const;     // one line
};

// Exact ROC AUC = P(score of a random positive > that of a random negative) + 1/2 P(equal), by average
// ranks (Mann-Whitney U), O(n log n). nullopt when there is no positive or no negative. Throws on a size
// mismatch, a label outside {0, 1} or a NaN score.
std::optional<double> RocAuc(const std::vector<float>& scores, const std::vector<float>& labels);

// The within-scene ranking metrics of EpochStats (val_scene_auc, val_ranked_scenes, val_top1,
// val_top1_chance) from per-scene logits (logits[k] for scenes[which[k]]); a top-1 tie goes to the first
// sample. Throws on a size mismatch.
void SceneRankingMetrics(const std::vector<TrainScene>& scenes, const std::vector<int>& which,
                         const std::vector<std::vector<float>>& logits, EpochStats& stats);

// Every validation metric of EpochStats (val_loss with pos_weight, val_accuracy at logit 0, val_auc over all
// samples pooled, and the within-scene ones of SceneRankingMetrics) from per-scene logits (logits[k] for
// scenes[which[k]]); what Train reports per epoch and `wts metrics` on held-out datasets. Throws naming the
// scene and sample of a non-finite logit, or on a size mismatch.
void ValidationMetrics(const std::vector<TrainScene>& scenes, const std::vector<int>& which,
                       const std::vector<std::vector<float>>& logits, double pos_weight, EpochStats& stats);
// Mean of BCEWithLogits(z, y, w) = -(w y log sigmoid(z) + (1 - y) log(1 - sigmoid(z))), computed stably.
double MeanBce(const std::vector<float>& logits, const std::vector<float>& labels, double pos_weight);

// The validation split: which scenes are validation scenes (true) for `num_scenes` scenes. A keyed shuffle
// of the scene indices; the first round(fraction * num_scenes) (clamped to [1, num_scenes - 1] when
// fraction > 0 and num_scenes >= 2; 0 scenes when fraction == 0) are validation scenes. Deterministic in
// (seed, num_scenes).
std::vector<bool> SplitByScene(int num_scenes, double fraction, uint64_t seed);

// The batches of one epoch over `train` (indices into `scenes`): each batch is a list of (scene, sample
// indices) parts, at most batch_size samples in all. Deterministic in (seed, epoch).
struct BatchPart {
  int scene = 0;
  std::vector<int> samples;
};
std::vector<std::vector<BatchPart>> MakeBatches(const std::vector<TrainScene>& scenes, const std::vector<int>& train,
                                                int batch_size, uint64_t seed, int epoch);

// Logits of every sample of `scenes[i]` for i in `which` (Encode once per scene, Score per sample), on
// `threads` threads; result[k] = logits of scenes[which[k]].
std::vector<std::vector<float>> PredictScenes(const AffordanceModel<float>& model, const std::vector<TrainScene>& scenes,
                                              const std::vector<int>& which, int threads);

// The yaw augmentation's turn (TrainOptions::yaw_augmentation): *turned = the clouds turned by `yaw` (rad)
// about the base z axis; each robot input's key points turned in place and its q[0] shifted by yaw.
void TurnAboutBaseZ(const SceneClouds<float>& clouds, double yaw, SceneClouds<float>* turned,
                    std::vector<RobotInput<float>>& robots);

// Checks the scenes (non-empty target cloud, finite points, one label in {0, 1} per robot input, robot
// inputs of the model's sizes), splits, trains for options.epochs, and leaves the model holding the best
// epoch's parameters. The checkpoint (if any) is written after every new best epoch and once more at the
// end (best parameters; header extra = checkpoint_extra + {"training": options, "summary": summary}).
TrainSummary Train(AffordanceModel<float>& model, const std::vector<TrainScene>& scenes, const TrainOptions& options);

}  // namespace wts::learning
