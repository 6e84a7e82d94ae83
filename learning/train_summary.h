// What Train (trainer.h) returns and records in checkpoints and training states: the per-epoch metrics, the
// best epoch, timings and the split's counts.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "learning/metrics.h"

namespace wts::learning {

struct TrainSummary {
  std::vector<EpochStats> epochs;
  int best_epoch = 0;              // 1-based; 0 before the first epoch
  double train_seconds = 0.0;      // all epochs
  double time_to_best = 0.0;       // from the start of training to the end of the best epoch
  double majority_accuracy = 0.0;  // of the validation split (of the training split without one)
  double pos_weight = 1.0;         // the weight used
  long train_samples = 0, val_samples = 0;
  int train_scenes = 0, val_scenes = 0;
  long train_positives = 0, val_positives = 0;

  const EpochStats* best() const;  // nullptr before the first epoch
  nlohmann::json ToJson() const;   // every field + per-epoch array; absent metrics are null
  static TrainSummary FromJson(const nlohmann::json& j);  // inverse of ToJson; throws naming a bad field
  std::string BriefReport() const;                        // one line
};

// One epoch's progress line as Train prints it: "epoch e/E: loss ..., val loss ..., acc ..., AUC ...,
// scene AUC ..., top-1 .../..., s.s s" (absent metrics are "n/a").
std::string EpochReport(const EpochStats& stats, int epochs);

}  // namespace wts::learning
