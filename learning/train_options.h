// The settings of Train (trainer.h): epochs, batches, split, loss weight, Adam, checkpoint selection, yaw
// augmentation, threads, checkpoint and resumable state.
//
// pos_weight. The positives' weight in the BCE; <= 0 (the default) means negatives / positives of the
// training split, so that both classes weigh the same in the loss. The validation loss uses the same weight.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "learning/adam.h"

namespace wts::learning {

// Which validation metric picks the best epoch (the checkpoint). Auc: the ROC AUC over every validation
// sample pooled, which also rewards telling easy scenes from hard ones. SceneAuc: the mean within-scene
// AUC (EpochStats::val_scene_auc), which is what choosing a start among one scene's candidates uses; in
// grasp env 6 the pooled AUC kept epoch 2 of 30 (within-scene 0.63, later epochs 0.70-0.72). Either way
// an undefined metric loses to a defined one, and ties go to the lower loss.
enum class CheckpointSelection { Auc, SceneAuc };
const char* ToString(CheckpointSelection selection);  // "auc" | "scene-auc"
// Throws InputError for another name (the caller adds the flag or field that gave it).
CheckpointSelection ParseCheckpointSelection(const std::string& name);

struct TrainOptions {
  int epochs = 10;
  int batch_size = 64;               // samples per batch (batching.h: how scenes group)
  uint64_t seed = 0;                 // split and shuffles
  double validation_fraction = 0.2;  // of the scenes (rounded, at least 1 scene each side when > 0)
  double pos_weight = 0.0;           // <= 0: negatives / positives of the training split
  AdamOptions adam;                  // lr 1e-4 by default (paper)
  CheckpointSelection selection = CheckpointSelection::Auc;  // what picks the best epoch (above)
  // Yaw augmentation (rad, 0 = off): each training scene of each epoch is turned about the robot base's z
  // axis by an angle drawn uniformly in [-yaw_augmentation, yaw_augmentation] (keyed by seed, epoch and
  // scene: independent of threads): both clouds and every key point are rotated, and q[0] is shifted by
  // the angle. That is the same physical situation when the robot's first joint turns the whole arm about
  // the base z axis (Sawyer's and Panda's do; the caller checks it, `wts train --yaw-augmentation`) and
  // the table is not in the clouds. Validation scenes are never turned. docs/learning.md "Yaw augmentation".
  double yaw_augmentation = 0.0;
  int threads = 1;         // scenes of a batch in parallel; results do not depend on it
  bool progress = true;    // per-epoch line on stderr (+ a bar within the epoch on a terminal)
  std::string checkpoint;  // best checkpoint path (SaveCheckpoint, atomic); empty = none
  nlohmann::json checkpoint_extra = nlohmann::json::object();  // merged into the header's `extra`
  // Resumable training: empty = off. Otherwise, after every epoch the training state is written to
  // `state` (current parameters, a checkpoint whose header holds the epoch, the summary so far and the
  // settings), `state`.best (the best epoch's parameters) and `state`.adam (Adam's step count and moments).
  // If `state` exists when Train starts, training continues after its epoch (up to `epochs`, which may be
  // larger than before: extending a finished run); the result is bit-identical to an uninterrupted run
  // (shuffles are keyed by epoch). The other settings (except threads and progress), the model and the
  // scene/sample counts must equal the state's (InputError naming the field otherwise). The state
  // files are kept when training completes; delete them to start over.
  std::string state;
  bool IsValid(std::string* why) const;
  nlohmann::json ToJson() const;  // the settings (not checkpoint_extra)
};

}  // namespace wts::learning
