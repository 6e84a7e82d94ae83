// TrainSummary: JSON and reports (train_summary.h).
#include "learning/train_summary.h"

#include <cstdio>
#include <optional>
#include <sstream>

#include "core/error.h"

namespace wts::learning {
namespace {

std::string Fixed(double x, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}
std::string OptFixed(const std::optional<double>& x, int digits) {
  return x ? Fixed(*x, digits) : "n/a";
}
nlohmann::json OptJson(const std::optional<double>& x) {
  return x ? nlohmann::json(*x) : nlohmann::json(nullptr);
}

}  // namespace

const EpochStats* TrainSummary::best() const {
  if (best_epoch < 1 || best_epoch > static_cast<int>(epochs.size())) return nullptr;
  return &epochs[static_cast<size_t>(best_epoch - 1)];
}

nlohmann::json TrainSummary::ToJson() const {
  nlohmann::json per_epoch = nlohmann::json::array();
  for (const EpochStats& e : epochs)
    per_epoch.push_back({{"epoch", e.epoch},
                         {"train_loss", e.train_loss},
                         {"val_loss", OptJson(e.val_loss)},
                         {"val_accuracy", OptJson(e.val_accuracy)},
                         {"val_auc", OptJson(e.val_auc)},
                         {"val_scene_auc", OptJson(e.val_scene_auc)},
                         {"val_ranked_scenes", e.val_ranked_scenes},
                         {"val_top1", OptJson(e.val_top1)},
                         {"val_top1_chance", OptJson(e.val_top1_chance)},
                         {"seconds", e.seconds}});
  const EpochStats* b = best();
  return {{"best_epoch", best_epoch},
          {"val_accuracy", b ? OptJson(b->val_accuracy) : nlohmann::json(nullptr)},
          {"val_auc", b ? OptJson(b->val_auc) : nlohmann::json(nullptr)},
          {"val_scene_auc", b ? OptJson(b->val_scene_auc) : nlohmann::json(nullptr)},
          {"val_top1", b ? OptJson(b->val_top1) : nlohmann::json(nullptr)},
          {"val_top1_chance", b ? OptJson(b->val_top1_chance) : nlohmann::json(nullptr)},
          {"val_loss", b ? OptJson(b->val_loss) : nlohmann::json(nullptr)},
          {"train_loss", b ? nlohmann::json(b->train_loss) : nlohmann::json(nullptr)},
          {"majority_accuracy", majority_accuracy},
          {"pos_weight", pos_weight},
          {"train_seconds", train_seconds},
          {"time_to_best", time_to_best},
          {"train_samples", train_samples},
          {"val_samples", val_samples},
          {"train_scenes", train_scenes},
          {"val_scenes", val_scenes},
          {"train_positives", train_positives},
          {"val_positives", val_positives},
          {"epochs", per_epoch}};
}

TrainSummary TrainSummary::FromJson(const nlohmann::json& j) {
  auto at = [](const nlohmann::json& o, const char* key) -> const nlohmann::json& {
    if (!o.is_object() || !o.contains(key))
      throw InputError(std::string("train summary: missing field ") + key);
    return o.at(key);
  };
  auto opt = [&](const nlohmann::json& o, const char* key) -> std::optional<double> {
    const nlohmann::json& v = at(o, key);
    if (v.is_null()) return std::nullopt;
    if (!v.is_number()) throw InputError(std::string("train summary: field ") + key + " is not a number");
    return v.get<double>();
  };
  try {
    TrainSummary s;
    for (const nlohmann::json& e : at(j, "epochs")) {
      EpochStats st;
      st.epoch = at(e, "epoch").get<int>();
      st.train_loss = at(e, "train_loss").get<double>();
      st.val_loss = opt(e, "val_loss");
      st.val_accuracy = opt(e, "val_accuracy");
      st.val_auc = opt(e, "val_auc");
      // The within-scene metrics are optional fields (absent: left unset).
      if (e.contains("val_scene_auc")) {
        st.val_scene_auc = opt(e, "val_scene_auc");
        st.val_ranked_scenes = at(e, "val_ranked_scenes").get<int>();
        st.val_top1 = opt(e, "val_top1");
        st.val_top1_chance = opt(e, "val_top1_chance");
      }
      st.seconds = at(e, "seconds").get<double>();
      s.epochs.push_back(st);
    }
    s.best_epoch = at(j, "best_epoch").get<int>();
    s.train_seconds = at(j, "train_seconds").get<double>();
    s.time_to_best = at(j, "time_to_best").get<double>();
    s.majority_accuracy = at(j, "majority_accuracy").get<double>();
    s.pos_weight = at(j, "pos_weight").get<double>();
    s.train_samples = at(j, "train_samples").get<long>();
    s.val_samples = at(j, "val_samples").get<long>();
    s.train_scenes = at(j, "train_scenes").get<int>();
    s.val_scenes = at(j, "val_scenes").get<int>();
    s.train_positives = at(j, "train_positives").get<long>();
    s.val_positives = at(j, "val_positives").get<long>();
    if (s.best_epoch < 0 || s.best_epoch > static_cast<int>(s.epochs.size()))
      throw InputError("train summary: best_epoch " + std::to_string(s.best_epoch) + " out of range");
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("train summary: ") + e.what());
  }
}

std::string TrainSummary::BriefReport() const {
  std::ostringstream s;
  const EpochStats* b = best();
  s << "best epoch " << best_epoch << " of " << epochs.size();
  if (b)
    s << ": val accuracy " << OptFixed(b->val_accuracy, 3) << ", AUC " << OptFixed(b->val_auc, 3)
      << ", within-scene AUC " << OptFixed(b->val_scene_auc, 3) << " (" << b->val_ranked_scenes
      << " scenes), top-1 " << OptFixed(b->val_top1, 3) << " vs chance " << OptFixed(b->val_top1_chance, 3)
      << ", val loss " << OptFixed(b->val_loss, 4);
  s << "; majority " << Fixed(majority_accuracy, 3) << "; " << train_scenes << " + " << val_scenes
    << " scenes, " << train_samples << " + " << val_samples << " samples; " << Fixed(train_seconds, 1)
    << " s (best after " << Fixed(time_to_best, 1) << " s)";
  return s.str();
}

std::string EpochReport(const EpochStats& stats, int epochs) {
  const char* format =
      "epoch %d/%d: loss %.4f, val loss %s, acc %s, AUC %s, scene AUC %s, top-1 %s/%s, %.1f s";
  auto print = [&](char* out, size_t size) {
    return std::snprintf(out, size, format, stats.epoch, epochs, stats.train_loss,
                         OptFixed(stats.val_loss, 4).c_str(), OptFixed(stats.val_accuracy, 3).c_str(),
                         OptFixed(stats.val_auc, 3).c_str(), OptFixed(stats.val_scene_auc, 3).c_str(),
                         OptFixed(stats.val_top1, 2).c_str(), OptFixed(stats.val_top1_chance, 2).c_str(),
                         stats.seconds);
  };
  std::string line(static_cast<size_t>(print(nullptr, 0)), '\0');
  print(line.data(), line.size() + 1);
  return line;
}

}  // namespace wts::learning
