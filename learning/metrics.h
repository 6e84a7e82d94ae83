// Validation metrics of the affordance model: the weighted BCE, accuracy at p = 0.5, the exact ROC AUC over
// all samples pooled and the within-scene ranking metrics (what choosing a start among one scene's candidates
// gains over a random start). What Train reports per epoch and `wts metrics` on held-out datasets.
//
// Errors: InputError, one line naming the scene, the sample or the sizes that do not match.
#pragma once

#include <optional>
#include <vector>

#include "learning/model.h"
#include "learning/train_scene.h"

namespace wts::learning {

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
  std::optional<double> val_scene_auc;    // mean per-scene ROC AUC over the scenes with both labels
  int val_ranked_scenes = 0;              // how many scenes that mean is over
  std::optional<double> val_top1;         // fraction of scenes whose best-scored sample succeeded
  std::optional<double> val_top1_chance;  // the same scenes' mean success fraction (a random pick)
  double seconds = 0.0;                   // this epoch (training + validation)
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
// scenes[which[k]]). Throws naming the scene and sample of a non-finite logit, or on a size mismatch.
void ValidationMetrics(const std::vector<TrainScene>& scenes, const std::vector<int>& which,
                       const std::vector<std::vector<float>>& logits, double pos_weight, EpochStats& stats);
// Mean of BCEWithLogits(z, y, w) = -(w y log sigmoid(z) + (1 - y) log(1 - sigmoid(z))), computed stably.
double MeanBce(const std::vector<float>& logits, const std::vector<float>& labels, double pos_weight);

// Logits of every sample of `scenes[i]` for i in `which` (Encode once per scene, Score per sample), on
// `threads` threads; result[k] = logits of scenes[which[k]].
std::vector<std::vector<float>> PredictScenes(const AffordanceModel<float>& model,
                                              const std::vector<TrainScene>& scenes,
                                              const std::vector<int>& which, int threads);

}  // namespace wts::learning
