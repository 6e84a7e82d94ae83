// Training the behaviour-cloning policy (learning/policy_model.h) on demonstration sequences.
//
// Data: sequences of (cloud, expert target) steps, one per demonstration (methods/policy_data.h builds them
// from demonstration files). The split is by sequence: a permutation keyed by the seed puts
// round(validation_fraction * n) sequences (at least one each side when > 0 and n >= 2) in validation.
// Each epoch shuffles the training sequences (keyed by seed and epoch) into batches of batch_size sequences;
// a batch is one Adam step on the mean per-step Loss_BC over its steps, back through time over each whole
// sequence, or over windows of `window` steps (truncated BPTT: each window starts from the state the
// forward pass reached, the gradient stops there; 0 = whole sequences). Memory per thread grows with the
// longest sequence (or window) times the per-step caches of the encoder.
//
// Threads and determinism as the other trainers: each sequence of a batch into its own gradient slot, the
// slots summed in the batch's order, so the parameters are bit-identical for any thread count. The best
// epoch is the one with the lowest validation loss (training loss without a split); the checkpoint is
// written after every new best epoch (SavePolicy, atomic) with header extra = checkpoint_extra +
// {"training": options, "summary": summary, "epoch": best}.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "learning/adam.h"
#include "learning/policy_model.h"

namespace wts::learning {

struct PolicySequence {
  std::vector<MatrixN3<float>> clouds;       // (T) each (N_t >= 1, 3), end-effector frame, m
  std::vector<PolicyTarget<float>> targets;  // (T)
};

struct PolicyTrainOptions {
  int epochs = 10;
  int batch_size = 8;  // sequences per Adam step
  int window = 0;      // truncated BPTT window (steps); 0 = whole sequences
  uint64_t seed = 0;
  double validation_fraction = 0.1;
  AdamOptions adam;  // lr 1e-4 (paper)
  PolicyLossOptions loss;
  int threads = 1;
  bool progress = true;  // one line per epoch on stderr
  std::string checkpoint;
  nlohmann::json checkpoint_extra = nlohmann::json::object();
  bool IsValid(std::string* why) const;
  nlohmann::json ToJson() const;  // the settings (not the gripper points or checkpoint_extra)
};

struct PolicyEpochStats {
  int epoch = 0;
  double train_loss = 0, train_pose = 0, train_bce = 0;  // means per training step
  std::optional<double> val_loss, val_pose, val_bce;     // means per validation step
  std::optional<double> val_gripper_accuracy;            // steps whose sigmoid(logit) > 1/2 matches the label
  // What decides a skill's run: the fraction of validation sequences whose gripper fires before the last step
  // (the skill would close or open early), and of those where it does not fire at the last (it would go on).
  std::optional<double> val_fires_early, val_misses_last;
  double seconds = 0;
  nlohmann::json ToJson() const;
};

struct PolicyTrainSummary {
  int sequences = 0, train_sequences = 0, val_sequences = 0;
  long steps = 0, train_steps = 0, val_steps = 0;
  std::vector<PolicyEpochStats> epochs;
  int best_epoch = 0;
  double train_seconds = 0;
  const PolicyEpochStats* best() const;
  nlohmann::json ToJson() const;
};

// Trains `model` and leaves it holding the best epoch's parameters. InputError naming the sequence, step or
// option for bad input (an empty sequence, clouds and targets of different lengths, a bad target).
PolicyTrainSummary TrainPolicy(PolicyNetwork<float>& model, const std::vector<PolicySequence>& data,
                               const PolicyTrainOptions& options);

}  // namespace wts::learning
