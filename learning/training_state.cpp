// Resumable training state (training_state.h).
#include "learning/training_state.h"

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <utility>

#include "core/error.h"

namespace wts::learning {

nlohmann::json ResumeSettings(const TrainOptions& options, const AffordanceModel<float>& model,
                              std::size_t num_scenes, const TrainSummary& summary) {
  nlohmann::json settings = options.ToJson();
  settings.erase("threads");
  settings.erase("epochs");  // a resume may extend the training
  settings["scenes"] = num_scenes;
  settings["train_samples"] = summary.train_samples;
  settings["val_samples"] = summary.val_samples;
  settings["parameters"] = model.parameters().size();
  settings["model"] = model.config().ToJson();
  return settings;
}

TrainingState::TrainingState(const TrainOptions& options, nlohmann::json settings)
    : path_(options.state),
      best_path_(options.state + ".best"),
      adam_path_(options.state + ".adam"),
      epochs_(options.epochs),
      progress_(options.progress),
      settings_(std::move(settings)) {}

ResumePoint TrainingState::Resume(AffordanceModel<float>& model, VectorX<float>& best_params,
                                  Adam<float>& adam, TrainSummary& summary) const {
  ResumePoint start;
  if (path_.empty() || !std::filesystem::exists(path_)) return start;
  nlohmann::json header;
  const std::unique_ptr<AffordanceModel<float>> current = LoadCheckpoint(path_, &header);
  const nlohmann::json st =
      header.contains("extra") ? header["extra"].value("train_state", nlohmann::json()) : nlohmann::json();
  if (!st.is_object() || !st.contains("settings") || !st.contains("epoch") || !st.contains("adam_step"))
    throw InputError(path_ + ": not a training state (no extra.train_state)");
  for (auto it = settings_.begin(); it != settings_.end(); ++it)
    if (!st["settings"].contains(it.key()) || st["settings"][it.key()] != it.value())
      throw InputError(path_ + ": cannot resume with other settings: " + it.key() + " was " +
                       st["settings"].value(it.key(), nlohmann::json()).dump() + ", now " +
                       it.value().dump() + " (delete the state files to start over)");
  model.parameters() = current->parameters();
  best_params = LoadCheckpoint(best_path_)->parameters();
  adam.LoadState(adam_path_);
  if (adam.step_count() != st["adam_step"].get<std::int64_t>())
    throw InputError(adam_path_ + ": Adam step " + std::to_string(adam.step_count()) +
                     " but the state is at step " + st["adam_step"].dump() +
                     " (interrupted while saving; delete the state files to start over)");
  summary = TrainSummary::FromJson(st["summary"]);
  start.first_epoch = st["epoch"].get<int>() + 1;
  start.seconds_before = summary.train_seconds;
  if (progress_)
    std::fprintf(stderr, "resuming %s after epoch %d of %d\n", path_.c_str(), start.first_epoch - 1, epochs_);
  return start;
}

void TrainingState::Save(int epoch, bool best, const AffordanceModel<float>& model, const Adam<float>& adam,
                         const TrainSummary& summary) const {
  if (path_.empty()) return;
  if (best) SaveCheckpoint(best_path_, model, nlohmann::json::object());
  adam.SaveState(adam_path_);
  nlohmann::json st = {{"epoch", epoch},
                       {"adam_step", adam.step_count()},
                       {"settings", settings_},
                       {"summary", summary.ToJson()}};
  SaveCheckpoint(path_, model, {{"train_state", st}});  // last: the commit point
}

}  // namespace wts::learning
