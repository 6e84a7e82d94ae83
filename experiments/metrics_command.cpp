// wts metrics --model M.wtsm[,M2.wtsm...] --data D.h5[,E.h5...] [--threads T]
// How well affordance checkpoints rank starts on rollout datasets they were not trained on: the same metrics
// as wts train's validation (docs/learning.md "Validation metrics"; learning/trainer.h EpochStats), over
// every scene of the datasets. With several --model files the logits are averaged (an ensemble of models of
// the same skill, robot and key point set) and each model's own metrics are reported too.
//
// Why: wts train's validation split is 40 scenes at the table's 200-scene size, too few to tell models
// apart by their metrics (docs/measurements.md); a held-out dataset collected with another
// --seed (its scenes never coincide with the training ones) can be as large as wanted, and scoring it takes
// seconds, not the minutes of an evaluation run.
//
// stdout, one line: {"models", "data" (file names and fingerprints), "scenes", "samples", "positives", "auc",
// "scene_auc", "ranked_scenes", "top1", "top1_chance", "accuracy", "bce", "per_model": [{"model", "auc",
// "scene_auc", "top1"}, ...]}; a metric undefined on the data (one class only) is null. Errors: InputError,
// one line naming the file or option (exit 2).
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "experiments/commands.h"
#include "experiments/flag_checks.h"
#include "learning/metrics.h"
#include "methods/learning_data.h"

namespace wts::cli {
using Json = nlohmann::ordered_json;

namespace {

struct MetricsArgs {
  std::vector<std::string> models;
  std::vector<std::string> data;
  int threads = 0;
};

Json Opt(const std::optional<double>& x) {
  return x ? Json(*x) : Json(nullptr);
}

// The trainer's validation metrics (learning::ValidationMetrics) over every scene of the data, BCE
// unweighted.
learning::EpochStats Metrics(const LearningData& data, const std::vector<int>& all,
                             const std::vector<std::vector<float>>& logits, const std::string& who) {
  learning::EpochStats stats;
  try {
    learning::ValidationMetrics(data.scenes, all, logits, 1.0, stats);
  } catch (const InputError& e) {
    throw InputError(who + ": " + e.what());
  }
  return stats;
}

void RunMetrics(const MetricsArgs& a) {
  if (a.models.empty()) throw InputError("--model: expected at least one checkpoint");
  std::vector<ModelFile> files;
  for (const std::string& path : a.models) files.push_back(LoadModelFile(path));
  const ModelFile& first = files.front();
  auto field = [](const ModelFile& f, const char* key, const char* absent) {
    const std::string v = f.Field(key);
    return v.empty() ? std::string(absent) : v;
  };
  const std::string skill = first.Field("skill"), keypoints = field(first, "keypoints", kDefaultKeypoints);
  for (const ModelFile& f : files) {
    if (f.Field("skill") != skill)
      throw InputError("--model " + f.path + ": a " + f.Field("skill") + " model, but " + first.path +
                       " is " + skill);
    if (field(f, "keypoints", kDefaultKeypoints) != keypoints)
      throw InputError("--model " + f.path + ": key points " + field(f, "keypoints", kDefaultKeypoints) +
                       ", but " + first.path + " has " + keypoints +
                       " (an ensemble needs one key point set)");
  }
  const LearningData data = LoadLearningData(a.data, skill, keypoints);  // InputError naming the file
  const RobotModel robot = LearningRobot(data.robot, KeypointSetOptions(keypoints));
  for (const ModelFile& f : files) {
    CheckModelFitsRobot(f.path, *f.model, robot);
    const std::string trained_on = f.Field("robot");
    if (!trained_on.empty() && trained_on != data.robot)
      throw InputError("--model " + f.path + ": trained for robot " + trained_on + ", the data is " +
                       data.robot + "'s");
  }
  std::vector<int> all(data.scenes.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  const int threads = ResolveThreads(a.threads);

  std::vector<std::vector<float>> mean;  // per scene, the models' mean logit per sample
  Json per_model = Json::array();
  for (const ModelFile& f : files) {
    const std::vector<std::vector<float>> logits =
        learning::PredictScenes(*f.model, data.scenes, all, threads);
    const learning::EpochStats m = Metrics(data, all, logits, "--model " + f.path);
    per_model.push_back({{"model", f.path},
                         {"auc", Opt(m.val_auc)},
                         {"scene_auc", Opt(m.val_scene_auc)},
                         {"top1", Opt(m.val_top1)}});
    if (mean.empty()) {
      mean = logits;
    } else {
      for (size_t k = 0; k < mean.size(); ++k)
        for (size_t i = 0; i < mean[k].size(); ++i) mean[k][i] += logits[k][i];
    }
  }
  const float inv = 1.0f / static_cast<float>(files.size());
  for (auto& l : mean)
    for (float& z : l) z *= inv;
  const learning::EpochStats m = Metrics(data, all, mean, "the models' mean");
  Json out{{"models", a.models},
           {"data", data.ToJson()["datasets"]},
           {"scenes", data.scenes.size()},
           {"samples", data.samples},
           {"positives", data.positives},
           {"auc", Opt(m.val_auc)},
           {"scene_auc", Opt(m.val_scene_auc)},
           {"ranked_scenes", m.val_ranked_scenes},
           {"top1", Opt(m.val_top1)},
           {"top1_chance", Opt(m.val_top1_chance)},
           {"accuracy", Opt(m.val_accuracy)},
           {"bce", Opt(m.val_loss)},
           {"per_model", per_model}};
  std::printf("%s\n", out.dump().c_str());
}

}  // namespace

Runner AddMetricsCommand(CLI::App& app) {
  auto a = std::make_shared<MetricsArgs>();
  CLI::App* cmd = app.add_subcommand(
      "metrics", "how well checkpoints rank starts on held-out rollout datasets (several: their mean logit)");
  cmd->add_option("--model", a->models, "affordance checkpoints (.wtsm), comma-separated")
      ->required()
      ->check(FileList());
  cmd->add_option("--data", a->data, "rollout datasets (wts collect), comma-separated")
      ->required()
      ->check(FileList());
  cmd->add_option("--threads", a->threads, "scenes in parallel (0 = every core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  return [a] {
    a->models = SplitFileLists(a->models);
    a->data = SplitFileLists(a->data);
    RunMetrics(*a);
  };
}

}  // namespace wts::cli
