// Training the affordance model (paper, Appendix B.2): BCE with logits, Adam at a constant learning rate,
// a validation split BY SCENE, the best epoch (validation ROC AUC, then loss) kept as a checkpoint. The
// pieces: train_options.h (settings), batching.h (split, batches, yaw augmentation), metrics.h (validation),
// train_summary.h (the result), training_state.h (resuming).
//
// Batches (batching.h). Each scene of a batch is encoded once (one ForwardBackward per scene: set
// abstraction is the expensive part, so a scene costs about one encoding per epoch instead of one per
// sample). The loss of a batch is the mean BCE over its samples.
//
// Threads and determinism. The scenes of a batch run on `threads` std::threads, each scene into its own
// gradient buffer (one slot per scene of the batch, reused across batches), and the slots are summed in the
// batch's scene order on the calling thread: the trained parameters are bit-identical for any thread count
// (given a model whose ForwardBackward does not depend on its Workspace's history). Every random draw
// (split, shuffles) comes from wts-style keyed streams of `seed` (no <random> distributions).
//
// Processes (core/mpi.h, under mpirun). Rank r of N computes the scenes k % N == r of every batch into its
// slots, the slots are gathered to every rank and summed there in the same scene order: the parameters are
// bit-identical for any number of ranks too. Validation scenes are split and gathered the same way. Only
// rank 0 writes (the checkpoint, the training state) and prints progress; every rank resumes from the state.
//
// Errors: InputError, one line naming the option, the scene (TrainScene::name) or the file; IoError for a
// checkpoint or state file that cannot be read or written.
#pragma once

#include <vector>

#include "learning/model.h"
#include "learning/train_options.h"
#include "learning/train_scene.h"
#include "learning/train_summary.h"

namespace wts::learning {

// Checks the scenes (non-empty target cloud, finite points, one label in {0, 1} per robot input, robot
// inputs of the model's sizes), splits, trains for options.epochs, and leaves the model holding the best
// epoch's parameters. The checkpoint (if any) is written after every new best epoch and once more at the
// end (best parameters; header extra = checkpoint_extra + {"training": options, "summary": summary}).
TrainSummary Train(AffordanceModel<float>& model, const std::vector<TrainScene>& scenes,
                   const TrainOptions& options);

}  // namespace wts::learning
