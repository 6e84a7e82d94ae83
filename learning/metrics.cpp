// Validation metrics (metrics.h).
#include "learning/metrics.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <string>

#include "core/error.h"
#include "core/parallel_for.h"

namespace wts::learning {
namespace {

// Stable BCE with logits for one sample, weighted: l = w y softplus(-z) + (1 - y) softplus(z),
// softplus(x) = max(x, 0) + log1p(exp(-|x|)).
double Bce(double z, double y, double w) {
  auto softplus = [](double x) { return std::max(x, 0.0) + std::log1p(std::exp(-std::abs(x))); };
  return w * y * softplus(-z) + (1.0 - y) * softplus(z);
}

}  // namespace

std::optional<double> RocAuc(const std::vector<float>& scores, const std::vector<float>& labels) {
  if (scores.size() != labels.size())
    throw InputError("RocAuc: " + std::to_string(scores.size()) + " scores but " +
                     std::to_string(labels.size()) + " labels");
  const size_t n = scores.size();
  long positives = 0;
  for (size_t i = 0; i < n; ++i) {
    if (labels[i] != 0.0f && labels[i] != 1.0f)
      throw InputError("RocAuc: label " + std::to_string(labels[i]) + " at " + std::to_string(i) +
                       " is not 0 or 1");
    if (std::isnan(scores[i])) throw InputError("RocAuc: score " + std::to_string(i) + " is NaN");
    positives += labels[i] == 1.0f;
  }
  const long negatives = static_cast<long>(n) - positives;
  if (positives == 0 || negatives == 0) return std::nullopt;
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return scores[a] < scores[b]; });
  // Average 1-based ranks over each run of equal scores; U = sum of positive ranks - P (P + 1) / 2.
  double positive_rank_sum = 0.0;
  for (size_t i = 0; i < n;) {
    size_t j = i;
    while (j + 1 < n && scores[order[j + 1]] == scores[order[i]]) ++j;
    const double rank = 0.5 * static_cast<double>(i + 1 + j + 1);
    for (size_t k = i; k <= j; ++k)
      if (labels[order[k]] == 1.0f) positive_rank_sum += rank;
    i = j + 1;
  }
  const double p = static_cast<double>(positives), q = static_cast<double>(negatives);
  return (positive_rank_sum - p * (p + 1.0) / 2.0) / (p * q);
}

double MeanBce(const std::vector<float>& logits, const std::vector<float>& labels, double pos_weight) {
  if (logits.size() != labels.size())
    throw InputError("MeanBce: " + std::to_string(logits.size()) + " logits but " +
                     std::to_string(labels.size()) + " labels");
  if (logits.empty()) throw InputError("MeanBce: no samples");
  double sum = 0.0;
  for (size_t i = 0; i < logits.size(); ++i) sum += Bce(logits[i], labels[i], pos_weight);
  return sum / static_cast<double>(logits.size());
}

void ValidationMetrics(const std::vector<TrainScene>& scenes, const std::vector<int>& which,
                       const std::vector<std::vector<float>>& logits, double pos_weight, EpochStats& stats) {
  std::vector<float> flat, labels;
  for (size_t k = 0; k < which.size() && k < logits.size(); ++k) {
    const TrainScene& s = scenes[static_cast<size_t>(which[k])];
    for (size_t i = 0; i < logits[k].size(); ++i)
      if (!std::isfinite(logits[k][i]))
        throw InputError("non-finite logit for " + s.name + ", sample " + std::to_string(i));
  }
  SceneRankingMetrics(scenes, which, logits, stats);  // also checks the sizes
  for (size_t k = 0; k < which.size(); ++k) {
    const TrainScene& s = scenes[static_cast<size_t>(which[k])];
    flat.insert(flat.end(), logits[k].begin(), logits[k].end());
    labels.insert(labels.end(), s.labels.begin(), s.labels.end());
  }
  if (flat.empty()) return;
  stats.val_loss = MeanBce(flat, labels, pos_weight);
  long correct = 0;
  for (size_t i = 0; i < flat.size(); ++i) correct += (flat[i] >= 0.0f) == (labels[i] == 1.0f);
  stats.val_accuracy = static_cast<double>(correct) / static_cast<double>(flat.size());
  stats.val_auc = RocAuc(flat, labels);
}

void SceneRankingMetrics(const std::vector<TrainScene>& scenes, const std::vector<int>& which,
                         const std::vector<std::vector<float>>& logits, EpochStats& stats) {
  if (logits.size() != which.size())
    throw InputError("SceneRankingMetrics: " + std::to_string(logits.size()) + " logit lists for " +
                     std::to_string(which.size()) + " scenes");
  double auc_sum = 0.0, top1_sum = 0.0, chance_sum = 0.0;
  int auc_scenes = 0, top1_scenes = 0;
  std::vector<float> z, y;
  for (size_t k = 0; k < which.size(); ++k) {
    const TrainScene& s = scenes[static_cast<size_t>(which[k])];
    if (logits[k].size() != s.labels.size())
      throw InputError("SceneRankingMetrics: " + s.name + ": " + std::to_string(logits[k].size()) +
                       " logits but " + std::to_string(s.labels.size()) + " labels");
    z.clear();
    y.clear();
    for (size_t i = 0; i < s.labels.size(); ++i) {
      if (!s.extra.empty() && s.extra[i]) continue;
      z.push_back(logits[k][i]);
      y.push_back(s.labels[i]);
    }
    if (z.empty()) continue;
    size_t best = 0;
    double positives = 0.0;
    for (size_t i = 0; i < z.size(); ++i) {
      if (z[i] > z[best]) best = i;
      positives += y[i];
    }
    top1_sum += y[best];
    chance_sum += positives / static_cast<double>(z.size());
    ++top1_scenes;
    if (const std::optional<double> auc = RocAuc(z, y)) {
      auc_sum += *auc;
      ++auc_scenes;
    }
  }
  stats.val_ranked_scenes = auc_scenes;
  stats.val_scene_auc = auc_scenes > 0 ? std::optional<double>(auc_sum / auc_scenes) : std::nullopt;
  stats.val_top1 = top1_scenes > 0 ? std::optional<double>(top1_sum / top1_scenes) : std::nullopt;
  stats.val_top1_chance = top1_scenes > 0 ? std::optional<double>(chance_sum / top1_scenes) : std::nullopt;
}

std::vector<std::vector<float>> PredictScenes(const AffordanceModel<float>& model,
                                              const std::vector<TrainScene>& scenes,
                                              const std::vector<int>& which, int threads) {
  const int t = std::max(1, std::min(threads, static_cast<int>(which.size())));
  std::vector<std::unique_ptr<Workspace<float>>> ws(static_cast<size_t>(t));
  for (auto& w : ws) w = model.MakeWorkspace();
  std::vector<std::vector<float>> logits(which.size());
  wts::ParallelFor(static_cast<int>(which.size()), t, [&](int k, int thread) {
    const TrainScene& s = scenes[static_cast<size_t>(which[static_cast<size_t>(k)])];
    Workspace<float>& w = *ws[static_cast<size_t>(thread)];
    const std::unique_ptr<SceneEncoding<float>> encoding = model.Encode(s.clouds, w);
    std::vector<float>& out = logits[static_cast<size_t>(k)];
    out.resize(s.robots.size());
    for (size_t i = 0; i < s.robots.size(); ++i) out[i] = model.Score(*encoding, s.robots[i], nullptr, w);
  });
  return logits;
}

}  // namespace wts::learning
