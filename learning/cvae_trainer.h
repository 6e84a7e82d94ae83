// Training the Generative baseline's CVAE (learning/cvae.h) on the successful rollouts of rollout datasets.
//
// Data: the positive samples (label 1) of each scene; scenes without a positive are skipped (counted in the
// summary). The split is by scene (learning/batching.h SplitByScene over the kept scenes), the batches are
// the affordance trainer's (MakeBatches: shuffled scenes, shuffled samples, keyed by seed and epoch), each
// batch one Adam step on the mean per-sample loss (reconstruction + beta KL). The reparameterisation's eps is
// drawn from counter-based streams: training eps keyed by (seed, epoch, scene, sample), validation eps by
// (seed, scene, sample) and so the same every epoch, which makes the validation losses of two epochs
// comparable. The best epoch is the one with the lowest validation loss (training loss without a split).
//
// Threads and determinism as learning/trainer.h: each scene of a batch into its own gradient slot, the slots
// summed in the batch's scene order, so the parameters are bit-identical for any thread count.
//
// TrainOptions used: epochs, batch_size, seed, validation_fraction, adam, threads, progress, checkpoint,
// checkpoint_extra. pos_weight and selection do not apply (ignored); yaw_augmentation and state (resuming)
// are not supported and refused with InputError. Single process only (InputError under mpirun).
#pragma once

#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "learning/cvae.h"
#include "learning/train_options.h"
#include "learning/train_scene.h"

namespace wts::learning {

struct CvaeEpochStats {
  int epoch = 0;
  double train_loss = 0, train_recon = 0, train_kl = 0;  // means per training sample
  std::optional<double> val_loss, val_recon, val_kl;     // means per validation sample (none without a split)
  double seconds = 0;
  nlohmann::json ToJson() const;
};

struct CvaeTrainSummary {
  int scenes = 0;          // scenes with at least one positive
  int skipped_scenes = 0;  // scenes without a positive
  long samples = 0;        // positives of the kept scenes
  int train_scenes = 0, val_scenes = 0;
  long train_samples = 0, val_samples = 0;
  std::vector<CvaeEpochStats> epochs;
  int best_epoch = 0;
  double train_seconds = 0, time_to_best = 0;
  const CvaeEpochStats* best() const;
  nlohmann::json ToJson() const;
};

// Trains `model` on the positives of `scenes` (robot inputs' q; the key points are not read) and leaves it
// holding the best epoch's parameters. The checkpoint (when options.checkpoint is set) is written after every
// new best epoch and once more at the end: SaveCvae with header extra = checkpoint_extra + {"training":
// options, "summary": summary, "epoch": best}. InputError naming the scene or option for bad input.
CvaeTrainSummary TrainCvae(CvaeModel<float>& model, const std::vector<TrainScene>& scenes,
                           const TrainOptions& options);

}  // namespace wts::learning
