// Resumable training (TrainOptions::state). After every epoch Train writes, in this order, `state`.best (the
// best epoch's parameters, when the epoch is a new best), `state`.adam (Adam's step count and moments) and
// last `state`: the current parameters as a checkpoint whose header extra.train_state holds the epoch, Adam's
// step count, the settings and the summary so far. `state` is the commit point: an interrupted save leaves
// an Adam step that disagrees with it, which Resume reports.
#pragma once

#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

#include "learning/adam.h"
#include "learning/model.h"
#include "learning/train_options.h"
#include "learning/train_summary.h"

namespace wts::learning {

// The settings a resumed run must share with the state: TrainOptions::ToJson without threads and epochs (a
// resume may extend the training), the scene and sample counts, the parameter count and the model config.
nlohmann::json ResumeSettings(const TrainOptions& options, const AffordanceModel<float>& model,
                              std::size_t num_scenes, const TrainSummary& summary);

// Where training continues: the first epoch to run and the training time of the epochs before it.
struct ResumePoint {
  int first_epoch = 1;
  double seconds_before = 0.0;
};

class TrainingState {
 public:
  // `settings` from ResumeSettings. An empty TrainOptions::state turns saving and resuming off.
  TrainingState(const TrainOptions& options, nlohmann::json settings);

  // When the state file exists: loads the current parameters into `model`, the best ones into
  // `best_params`, Adam's state and the summary so far, and returns the epoch after the state's (a line on
  // stderr with TrainOptions::progress). Otherwise changes nothing and returns epoch 1. Throws InputError
  // naming the file and the setting that differs, or a state interrupted while saving.
  ResumePoint Resume(AffordanceModel<float>& model, VectorX<float>& best_params, Adam<float>& adam,
                     TrainSummary& summary) const;

  // The state after `epoch` (nothing when off); `best`: the model holds this epoch's parameters, a new best.
  void Save(int epoch, bool best, const AffordanceModel<float>& model, const Adam<float>& adam,
            const TrainSummary& summary) const;

 private:
  std::string path_, best_path_, adam_path_;
  int epochs_;
  bool progress_;
  nlohmann::json settings_;
};

}  // namespace wts::learning
