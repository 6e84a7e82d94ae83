// TrainOptions: validation and JSON (train_options.h).
#include "learning/train_options.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "core/error.h"

namespace wts::learning {

bool TrainOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (epochs < 1) return fail("epochs " + std::to_string(epochs) + ": expected at least 1");
  if (batch_size < 1) return fail("batch_size " + std::to_string(batch_size) + ": expected at least 1");
  if (!(validation_fraction >= 0.0 && validation_fraction < 1.0))
    return fail("validation_fraction " + std::to_string(validation_fraction) + ": expected [0, 1)");
  if (!std::isfinite(pos_weight)) return fail("pos_weight: expected a finite number (<= 0 for the default)");
  if (threads < 1 || threads > 1024) return fail("threads " + std::to_string(threads) + ": expected 1..1024");
  if (!(yaw_augmentation >= 0.0 && yaw_augmentation <= std::numbers::pi))
    return fail("yaw_augmentation " + std::to_string(yaw_augmentation) + ": expected [0, pi] rad");
  std::string adam_why;
  if (!adam.IsValid(&adam_why)) return fail("adam: " + adam_why);
  return true;
}

const char* ToString(CheckpointSelection selection) {
  return selection == CheckpointSelection::SceneAuc ? "scene-auc" : "auc";
}

CheckpointSelection ParseCheckpointSelection(const std::string& name) {
  if (name == "auc") return CheckpointSelection::Auc;
  if (name == "scene-auc") return CheckpointSelection::SceneAuc;
  throw InputError("checkpoint selection '" + name + "': expected auc or scene-auc");
}

nlohmann::json TrainOptions::ToJson() const {
  nlohmann::json j = {{"epochs", epochs},
                      {"batch_size", batch_size},
                      {"seed", seed},
                      {"validation_fraction", validation_fraction},
                      {"pos_weight", pos_weight},
                      {"adam",
                       {{"lr", adam.lr},
                        {"beta1", adam.beta1},
                        {"beta2", adam.beta2},
                        {"eps", adam.eps},
                        {"weight_decay", adam.weight_decay},
                        {"clip_grad_norm", adam.clip_grad_norm}}},
                      {"selection", ToString(selection)},
                      {"threads", threads}};
  // Only when on: settings without the augmentation have no such field, so states and checkpoint headers
  // without it stay resumable and equal.
  if (yaw_augmentation > 0) j["yaw_augmentation"] = yaw_augmentation;
  return j;
}

}  // namespace wts::learning
