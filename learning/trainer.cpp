// Training loop, split, batching and metrics (see trainer.h).
#include "learning/trainer.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <mutex>
#include <numbers>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace wts::learning {
namespace {

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// ---- keyed random streams (the same construction as geometry/rng.h: SplitMix64 mixing) -------------------
constexpr uint64_t Mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
uint64_t Key(std::initializer_list<uint64_t> parts) {
  uint64_t h = 0x243F6A8885A308D3ull;
  for (uint64_t p : parts) h = Mix64(h ^ Mix64(p));
  return h;
}
// Counter-based stream: draw k is Mix64(key + k); Fisher-Yates with a multiply-shift bounded draw.
class Stream {
 public:
  explicit Stream(uint64_t key) : key_(key) {}
  uint64_t Next() { return Mix64(key_ + 0x9E3779B97F4A7C15ull * ++count_); }
  double Unit() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }  // uniform in [0, 1)
  size_t Below(size_t n) {  // uniform in [0, n) up to a 2^-64 bias
    return static_cast<size_t>((static_cast<unsigned __int128>(Next()) * n) >> 64);
  }
  template <typename T>
  void Shuffle(std::vector<T>* v) {
    for (size_t i = v->size(); i > 1; --i) std::swap((*v)[i - 1], (*v)[Below(i)]);
  }

 private:
  uint64_t key_, count_ = 0;
};
constexpr uint64_t kPurposeSplit = 0x5917, kPurposeScenes = 0x5CE2E5, kPurposeSamples = 0x5A3F1E,
                   kPurposeYaw = 0x9A3;

// Runs job(k, thread) for k in [0, n) on min(threads, n) std::threads pulling k from a counter. The first
// exception stops further jobs and is rethrown after all have joined. thread indexes per-thread buffers.
void ParallelFor(int n, int threads, const std::function<void(int, int)>& job) {
  std::atomic<int> next{0};
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::exception_ptr first;
  auto work = [&](int thread) {
    for (;;) {
      if (stop.load()) return;
      const int k = next.fetch_add(1);
      if (k >= n) return;
      try {
        job(k, thread);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!first) first = std::current_exception();
        stop.store(true);
        return;
      }
    }
  };
  const int t = std::min(n, std::max(1, threads));
  if (t <= 1) {
    work(0);
  } else {
    std::vector<std::thread> workers;
    workers.reserve(static_cast<size_t>(t));
    for (int i = 0; i < t; ++i) workers.emplace_back(work, i);
    for (std::thread& w : workers) w.join();
  }
  if (first) std::rethrow_exception(first);
}

// Stable BCE with logits for one sample, weighted: l = w y softplus(-z) + (1 - y) softplus(z),
// softplus(x) = max(x, 0) + log1p(exp(-|x|)).
double Bce(double z, double y, double w) {
  auto softplus = [](double x) { return std::max(x, 0.0) + std::log1p(std::exp(-std::abs(x))); };
  return w * y * softplus(-z) + (1.0 - y) * softplus(z);
}

std::string Fixed(double x, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}
std::string OptFixed(const std::optional<double>& x, int digits) { return x ? Fixed(*x, digits) : "n/a"; }
nlohmann::json OptJson(const std::optional<double>& x) { return x ? nlohmann::json(*x) : nlohmann::json(nullptr); }

bool AllFinite(const MatrixX3<float>& m) { return m.allFinite(); }

// Validates the scenes against the model's input sizes (one line naming the scene and what is wrong).
void CheckScenes(const AffordanceModel<float>& model, const std::vector<TrainScene>& scenes) {
  const ModelConfig& config = model.config();
  for (const TrainScene& s : scenes) {
    auto fail = [&](const std::string& what) { throw std::runtime_error(s.name + ": " + what); };
    if (s.clouds.target.rows() < 1) fail("empty target cloud");
    if (!AllFinite(s.clouds.target)) fail("non-finite value in the target cloud");
    if (!AllFinite(s.clouds.obstacle)) fail("non-finite value in the obstacle cloud");
    if (s.robots.size() != s.labels.size())
      fail(std::to_string(s.robots.size()) + " robot inputs but " + std::to_string(s.labels.size()) + " labels");
    if (!s.extra.empty() && s.extra.size() != s.labels.size())
      fail(std::to_string(s.extra.size()) + " extra flags but " + std::to_string(s.labels.size()) + " labels");
    for (size_t i = 0; i < s.robots.size(); ++i) {
      const RobotInput<float>& r = s.robots[i];
      const std::string which = "sample " + std::to_string(i) + ": ";
      if (r.q.size() != config.dof)
        fail(which + "expected " + std::to_string(config.dof) + " joint values, got " + std::to_string(r.q.size()));
      if (r.keypoints.rows() != config.num_keypoints)
        fail(which + "expected " + std::to_string(config.num_keypoints) + " key points, got " +
             std::to_string(r.keypoints.rows()));
      if (!r.q.allFinite() || !r.keypoints.allFinite()) fail(which + "non-finite joint value or key point");
      if (s.labels[i] != 0.0f && s.labels[i] != 1.0f) fail(which + "label " + std::to_string(s.labels[i]) + " is not 0 or 1");
    }
  }
}

// Progress bar on stderr (only when it is a terminal), redrawn at most every 0.2 s.
class ProgressBar {
 public:
  ProgressBar(bool enabled, int epoch, int epochs, int total)
      : enabled_(enabled && ::isatty(STDERR_FILENO)), epoch_(epoch), epochs_(epochs), total_(total) {}
  void Update(int done, double loss) {
    if (!enabled_ || (done < total_ && SecondsSince(last_) < 0.2)) return;
    last_ = Clock::now();
    constexpr int kWidth = 30;
    const int filled = total_ > 0 ? kWidth * done / total_ : kWidth;
    std::string bar(static_cast<size_t>(filled), '=');
    bar.resize(kWidth, ' ');
    std::fprintf(stderr, "\r\033[Kepoch %d/%d [%s] %d/%d batches, loss %.4f", epoch_, epochs_, bar.c_str(), done, total_,
                 loss);
    std::fflush(stderr);
  }
  void Clear() {
    if (enabled_) std::fprintf(stderr, "\r\033[K");
  }

 private:
  bool enabled_;
  int epoch_, epochs_, total_;
  Clock::time_point last_ = Clock::now() - std::chrono::seconds(1);
};

}  // namespace

void TurnAboutBaseZ(const SceneClouds<float>& clouds, double yaw, SceneClouds<float>* turned,
                    std::vector<RobotInput<float>>& robots) {
  Eigen::Matrix3f R_T = Eigen::Matrix3f::Identity();  // rows are points: p' = p R^T
  const float c = static_cast<float>(std::cos(yaw)), s = static_cast<float>(std::sin(yaw));
  R_T(0, 0) = c;
  R_T(0, 1) = s;
  R_T(1, 0) = -s;
  R_T(1, 1) = c;
  turned->target.noalias() = clouds.target * R_T;
  turned->obstacle.noalias() = clouds.obstacle * R_T;
  for (RobotInput<float>& r : robots) {  // row by row: fixed-size products, no temporary matrix
    for (Eigen::Index k = 0; k < r.keypoints.rows(); ++k) {
      const Eigen::RowVector3f p = r.keypoints.row(k);
      r.keypoints.row(k).noalias() = p * R_T;
    }
    if (r.q.size() > 0) r.q[0] += static_cast<float>(yaw);
  }
}

// ---- options and summary -----------------------------------------------------------------------------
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
  throw std::invalid_argument("checkpoint selection '" + name + "': expected auc or scene-auc");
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
  // Only when on: training states and checkpoint headers written before it existed stay resumable and equal.
  if (yaw_augmentation > 0) j["yaw_augmentation"] = yaw_augmentation;
  return j;
}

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
    if (!o.is_object() || !o.contains(key)) throw std::runtime_error(std::string("train summary: missing field ") + key);
    return o.at(key);
  };
  auto opt = [&](const nlohmann::json& o, const char* key) -> std::optional<double> {
    const nlohmann::json& v = at(o, key);
    if (v.is_null()) return std::nullopt;
    if (!v.is_number()) throw std::runtime_error(std::string("train summary: field ") + key + " is not a number");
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
      // Within-scene metrics: absent in summaries written before they existed.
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
      throw std::runtime_error("train summary: best_epoch " + std::to_string(s.best_epoch) + " out of range");
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("train summary: ") + e.what());
  }
}

std::string TrainSummary::BriefReport() const {
  std::ostringstream s;
  const EpochStats* b = best();
  s << "best epoch " << best_epoch << " of " << epochs.size();
  if (b) s << ": val accuracy " << OptFixed(b->val_accuracy, 3) << ", AUC " << OptFixed(b->val_auc, 3)
           << ", within-scene AUC " << OptFixed(b->val_scene_auc, 3) << " (" << b->val_ranked_scenes
           << " scenes), top-1 " << OptFixed(b->val_top1, 3) << " vs chance " << OptFixed(b->val_top1_chance, 3)
           << ", val loss " << OptFixed(b->val_loss, 4);
  s << "; majority " << Fixed(majority_accuracy, 3) << "; " << train_scenes << " + " << val_scenes << " scenes, "
    << train_samples << " + " << val_samples << " samples; " << Fixed(train_seconds, 1) << " s (best after "
    << Fixed(time_to_best, 1) << " s)";
  return s.str();
}

// ---- metrics -------------------------------------------------------------------------------------------
std::optional<double> RocAuc(const std::vector<float>& scores, const std::vector<float>& labels) {
  if (scores.size() != labels.size())
    throw std::runtime_error("RocAuc: " + std::to_string(scores.size()) + " scores but " +
                             std::to_string(labels.size()) + " labels");
  const size_t n = scores.size();
  long positives = 0;
  for (size_t i = 0; i < n; ++i) {
    if (labels[i] != 0.0f && labels[i] != 1.0f)
      throw std::runtime_error("RocAuc: label " + std::to_string(labels[i]) + " at " + std::to_string(i) + " is not 0 or 1");
    if (std::isnan(scores[i])) throw std::runtime_error("RocAuc: score " + std::to_string(i) + " is NaN");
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
    throw std::runtime_error("MeanBce: " + std::to_string(logits.size()) + " logits but " +
                             std::to_string(labels.size()) + " labels");
  if (logits.empty()) throw std::runtime_error("MeanBce: no samples");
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
        throw std::runtime_error("non-finite logit for " + s.name + ", sample " + std::to_string(i));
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
    throw std::runtime_error("SceneRankingMetrics: " + std::to_string(logits.size()) + " logit lists for " +
                             std::to_string(which.size()) + " scenes");
  double auc_sum = 0.0, top1_sum = 0.0, chance_sum = 0.0;
  int auc_scenes = 0, top1_scenes = 0;
  std::vector<float> z, y;
  for (size_t k = 0; k < which.size(); ++k) {
    const TrainScene& s = scenes[static_cast<size_t>(which[k])];
    if (logits[k].size() != s.labels.size())
      throw std::runtime_error("SceneRankingMetrics: " + s.name + ": " + std::to_string(logits[k].size()) +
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

// ---- split and batches ------------------------------------------------------------------------------
std::vector<bool> SplitByScene(int num_scenes, double fraction, uint64_t seed) {
  if (num_scenes < 0) throw std::runtime_error("SplitByScene: num_scenes " + std::to_string(num_scenes) + " < 0");
  if (!(fraction >= 0.0 && fraction < 1.0))
    throw std::runtime_error("validation_fraction " + std::to_string(fraction) + ": expected [0, 1)");
  std::vector<bool> val(static_cast<size_t>(num_scenes), false);
  if (fraction == 0.0 || num_scenes == 0) return val;
  if (num_scenes < 2) throw std::runtime_error("a validation split needs at least 2 scenes, got " + std::to_string(num_scenes));
  const int n_val = std::clamp(static_cast<int>(std::lround(fraction * num_scenes)), 1, num_scenes - 1);
  std::vector<int> order(static_cast<size_t>(num_scenes));
  std::iota(order.begin(), order.end(), 0);
  Stream(Key({seed, kPurposeSplit, static_cast<uint64_t>(num_scenes)})).Shuffle(&order);
  for (int k = 0; k < n_val; ++k) val[static_cast<size_t>(order[static_cast<size_t>(k)])] = true;
  return val;
}

std::vector<std::vector<BatchPart>> MakeBatches(const std::vector<TrainScene>& scenes, const std::vector<int>& train,
                                                int batch_size, uint64_t seed, int epoch) {
  if (batch_size < 1) throw std::runtime_error("batch_size " + std::to_string(batch_size) + ": expected at least 1");
  std::vector<int> order = train;
  Stream(Key({seed, kPurposeScenes, static_cast<uint64_t>(epoch)})).Shuffle(&order);
  std::vector<std::vector<BatchPart>> batches;
  std::vector<BatchPart> batch;
  int in_batch = 0;
  for (int scene : order) {
    std::vector<int> samples(scenes[static_cast<size_t>(scene)].labels.size());
    std::iota(samples.begin(), samples.end(), 0);
    Stream(Key({seed, kPurposeSamples, static_cast<uint64_t>(epoch), static_cast<uint64_t>(scene)})).Shuffle(&samples);
    for (size_t i = 0; i < samples.size();) {
      const size_t take = std::min(samples.size() - i, static_cast<size_t>(batch_size - in_batch));
      batch.push_back({scene, std::vector<int>(samples.begin() + static_cast<long>(i),
                                               samples.begin() + static_cast<long>(i + take))});
      in_batch += static_cast<int>(take);
      i += take;
      if (in_batch == batch_size) {
        batches.push_back(std::move(batch));
        batch.clear();
        in_batch = 0;
      }
    }
  }
  if (!batch.empty()) batches.push_back(std::move(batch));
  return batches;
}

std::vector<std::vector<float>> PredictScenes(const AffordanceModel<float>& model, const std::vector<TrainScene>& scenes,
                                              const std::vector<int>& which, int threads) {
  const int t = std::max(1, std::min(threads, static_cast<int>(which.size())));
  std::vector<std::unique_ptr<Workspace<float>>> ws(static_cast<size_t>(t));
  for (auto& w : ws) w = model.MakeWorkspace();
  std::vector<std::vector<float>> logits(which.size());
  ParallelFor(static_cast<int>(which.size()), t, [&](int k, int thread) {
    const TrainScene& s = scenes[static_cast<size_t>(which[static_cast<size_t>(k)])];
    Workspace<float>& w = *ws[static_cast<size_t>(thread)];
    const std::unique_ptr<SceneEncoding<float>> encoding = model.Encode(s.clouds, w);
    std::vector<float>& out = logits[static_cast<size_t>(k)];
    out.resize(s.robots.size());
    for (size_t i = 0; i < s.robots.size(); ++i) out[i] = model.Score(*encoding, s.robots[i], nullptr, w);
  });
  return logits;
}

// ---- training --------------------------------------------------------------------------------------
TrainSummary Train(AffordanceModel<float>& model, const std::vector<TrainScene>& scenes, const TrainOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::runtime_error("train options: " + why);
  if (scenes.empty()) throw std::runtime_error("no training scenes");
  CheckScenes(model, scenes);

  TrainSummary summary;
  const std::vector<bool> is_val = SplitByScene(static_cast<int>(scenes.size()), options.validation_fraction, options.seed);
  std::vector<int> train, val;
  for (size_t i = 0; i < scenes.size(); ++i) (is_val[i] ? val : train).push_back(static_cast<int>(i));
  for (int i : train)
    for (float y : scenes[static_cast<size_t>(i)].labels) {
      ++summary.train_samples;
      summary.train_positives += y == 1.0f;
    }
  for (int i : val)
    for (float y : scenes[static_cast<size_t>(i)].labels) {
      ++summary.val_samples;
      summary.val_positives += y == 1.0f;
    }
  summary.train_scenes = static_cast<int>(train.size());
  summary.val_scenes = static_cast<int>(val.size());
  if (summary.train_samples == 0) throw std::runtime_error("the training split has no samples");
  if (!val.empty() && summary.val_samples == 0) throw std::runtime_error("the validation split has no samples");
  const long train_negatives = summary.train_samples - summary.train_positives;
  if (options.pos_weight > 0.0) {
    summary.pos_weight = options.pos_weight;
  } else {
    if (summary.train_positives == 0 || train_negatives == 0)
      throw std::runtime_error("the training split has " + std::to_string(summary.train_positives) + " positives and " +
                               std::to_string(train_negatives) +
                               " negatives: the default pos_weight (negatives / positives) needs both; set pos_weight");
    summary.pos_weight = static_cast<double>(train_negatives) / static_cast<double>(summary.train_positives);
  }
  {
    const long n = val.empty() ? summary.train_samples : summary.val_samples;
    const long p = val.empty() ? summary.train_positives : summary.val_positives;
    summary.majority_accuracy = static_cast<double>(std::max(p, n - p)) / static_cast<double>(n);
  }

  Eigen::Map<VectorX<float>> params = model.parameters();
  const Eigen::Index n_params = params.size();
  Adam<float> adam(static_cast<size_t>(n_params), options.adam);
  const int threads = options.threads;
  std::vector<std::unique_ptr<Workspace<float>>> ws(static_cast<size_t>(threads));
  for (auto& w : ws) w = model.MakeWorkspace();
  // Per-scene-slot buffers of a batch, grown to the largest batch and reused.
  std::vector<VectorX<float>> slot_grad;               // (n_params) each
  std::vector<std::vector<RobotInput<float>>> slot_robots;
  std::vector<SceneClouds<float>> slot_clouds;  // a turned copy of the part's scene (yaw augmentation)
  std::vector<std::vector<float>> slot_labels, slot_logits;
  std::vector<double> slot_loss;
  VectorX<float> grad(n_params);                        // (n_params) the batch gradient
  VectorX<float> best_params = params;                  // (n_params)
  const float pos_weight = static_cast<float>(summary.pos_weight);

  auto save = [&](int epoch) {
    if (options.checkpoint.empty()) return;
    nlohmann::json extra = options.checkpoint_extra.is_object() ? options.checkpoint_extra : nlohmann::json::object();
    extra["training"] = options.ToJson();
    extra["summary"] = summary.ToJson();
    extra["epoch"] = epoch;
    SaveCheckpoint(options.checkpoint, model, extra);
  };

  // Resuming (TrainOptions::state): the settings that shape the result must be the state's.
  const std::string best_path = options.state + ".best", adam_path = options.state + ".adam";
  nlohmann::json settings = options.ToJson();
  settings.erase("threads");
  settings.erase("epochs");  // a resume may extend the training
  settings["scenes"] = scenes.size();
  settings["train_samples"] = summary.train_samples;
  settings["val_samples"] = summary.val_samples;
  settings["parameters"] = n_params;
  settings["model"] = model.config().ToJson();
  // The best epoch's metric (TrainOptions::selection) and loss.
  auto metric = [&](const EpochStats& e) {
    return options.selection == CheckpointSelection::SceneAuc ? e.val_scene_auc : e.val_auc;
  };
  std::optional<double> best_metric;
  double best_loss = 0.0;
  double seconds_before = 0.0;  // training time of the epochs before a resume
  int first_epoch = 1;
  if (!options.state.empty() && std::filesystem::exists(options.state)) {
    nlohmann::json header;
    const std::unique_ptr<AffordanceModel<float>> current = LoadCheckpoint(options.state, &header);
    const nlohmann::json st = header.contains("extra") ? header["extra"].value("train_state", nlohmann::json()) : nlohmann::json();
    if (!st.is_object() || !st.contains("settings") || !st.contains("epoch") || !st.contains("adam_step"))
      throw std::runtime_error(options.state + ": not a training state (no extra.train_state)");
    for (auto it = settings.begin(); it != settings.end(); ++it)
      if (!st["settings"].contains(it.key()) || st["settings"][it.key()] != it.value())
        throw std::runtime_error(options.state + ": cannot resume with other settings: " + it.key() + " was " +
                                 st["settings"].value(it.key(), nlohmann::json()).dump() + ", now " + it.value().dump() +
                                 " (delete the state files to start over)");
    params = current->parameters();
    best_params = LoadCheckpoint(best_path)->parameters();
    adam.LoadState(adam_path);
    if (adam.step_count() != st["adam_step"].get<std::int64_t>())
      throw std::runtime_error(adam_path + ": Adam step " + std::to_string(adam.step_count()) + " but the state is at step " +
                               st["adam_step"].dump() + " (interrupted while saving; delete the state files to start over)");
    summary = TrainSummary::FromJson(st["summary"]);
    first_epoch = st["epoch"].get<int>() + 1;
    seconds_before = summary.train_seconds;
    if (const EpochStats* b = summary.best()) {
      best_metric = metric(*b);
      best_loss = b->val_loss.value_or(b->train_loss);
    }
    if (options.progress)
      std::fprintf(stderr, "resuming %s after epoch %d of %d\n", options.state.c_str(), first_epoch - 1, options.epochs);
  }
  auto save_state = [&](int epoch, bool best) {
    if (options.state.empty()) return;
    if (best) SaveCheckpoint(best_path, model, nlohmann::json::object());  // the model holds the best here
    adam.SaveState(adam_path);
    nlohmann::json st = {{"epoch", epoch}, {"adam_step", adam.step_count()}, {"settings", settings},
                         {"summary", summary.ToJson()}};
    SaveCheckpoint(options.state, model, {{"train_state", st}});  // last: the commit point
  };

  const auto t_start = Clock::now();
  for (int epoch = first_epoch; epoch <= options.epochs; ++epoch) {
    const auto t_epoch = Clock::now();
    const std::vector<std::vector<BatchPart>> batches = MakeBatches(scenes, train, options.batch_size, options.seed, epoch);
    ProgressBar bar(options.progress, epoch, options.epochs, static_cast<int>(batches.size()));
    double loss_sum = 0.0;
    long loss_samples = 0;
    for (size_t b = 0; b < batches.size(); ++b) {
      const std::vector<BatchPart>& parts = batches[b];
      const size_t n_parts = parts.size();
      if (slot_grad.size() < n_parts) {
        slot_grad.resize(n_parts, VectorX<float>::Zero(n_params));
        slot_robots.resize(n_parts);
        slot_clouds.resize(n_parts);
        slot_labels.resize(n_parts);
        slot_logits.resize(n_parts);
        slot_loss.resize(n_parts);
      }
      long m = 0;
      for (const BatchPart& p : parts) m += static_cast<long>(p.samples.size());
      const float loss_scale = 1.0f / static_cast<float>(m);  // batch loss = mean over its samples
      ParallelFor(static_cast<int>(n_parts), threads, [&](int k, int thread) {
        const BatchPart& part = parts[static_cast<size_t>(k)];
        const TrainScene& s = scenes[static_cast<size_t>(part.scene)];
        std::vector<RobotInput<float>>& robots = slot_robots[static_cast<size_t>(k)];
        std::vector<float>& labels = slot_labels[static_cast<size_t>(k)];
        robots.resize(part.samples.size());
        labels.resize(part.samples.size());
        for (size_t i = 0; i < part.samples.size(); ++i) {  // same-size Eigen assignments: no allocation
          robots[i].q = s.robots[static_cast<size_t>(part.samples[i])].q;
          robots[i].keypoints = s.robots[static_cast<size_t>(part.samples[i])].keypoints;
          labels[i] = s.labels[static_cast<size_t>(part.samples[i])];
        }
        const SceneClouds<float>* clouds = &s.clouds;
        if (options.yaw_augmentation > 0) {
          Stream draw(Key(
              {options.seed, kPurposeYaw, static_cast<uint64_t>(epoch), static_cast<uint64_t>(part.scene)}));
          const double yaw = (2.0 * draw.Unit() - 1.0) * options.yaw_augmentation;
          SceneClouds<float>& turned = slot_clouds[static_cast<size_t>(k)];
          TurnAboutBaseZ(s.clouds, yaw, &turned, robots);
          clouds = &turned;
        }
        VectorX<float>& g = slot_grad[static_cast<size_t>(k)];
        g.setZero();
        slot_loss[static_cast<size_t>(k)] =
            model.ForwardBackward(*clouds, robots, labels, pos_weight, loss_scale, g,
                                  &slot_logits[static_cast<size_t>(k)], *ws[static_cast<size_t>(thread)]);
      });
      // Sum in the batch's scene order (not completion order): identical for any thread count.
      grad = slot_grad[0];
      double batch_loss = slot_loss[0];
      for (size_t k = 1; k < n_parts; ++k) {
        grad += slot_grad[k];
        batch_loss += slot_loss[k];
      }
      if (!std::isfinite(batch_loss) || !grad.allFinite())
        throw std::runtime_error("training diverged: non-finite loss or gradient at epoch " + std::to_string(epoch) +
                                 ", batch " + std::to_string(b + 1) + " (lower the learning rate)");
      adam.Step(params, grad);
      loss_sum += batch_loss;
      loss_samples += m;
      bar.Update(static_cast<int>(b + 1), loss_sum / static_cast<double>(loss_samples));
    }
    bar.Clear();

    EpochStats stats;
    stats.epoch = epoch;
    stats.train_loss = loss_sum / static_cast<double>(std::max(1L, loss_samples));
    if (!val.empty()) {
      try {
        ValidationMetrics(scenes, val, PredictScenes(model, scenes, val, threads), summary.pos_weight, stats);
      } catch (const std::runtime_error& e) {
        throw std::runtime_error("validation at epoch " + std::to_string(epoch) + ": " + e.what());
      }
    }
    stats.seconds = SecondsSince(t_epoch);
    summary.epochs.push_back(stats);

    // Best: the higher validation metric (pooled or within-scene AUC), then the lower validation loss
    // (train loss without a split).
    const double loss = stats.val_loss.value_or(stats.train_loss);
    const std::optional<double> value = metric(stats);
    bool better = summary.best_epoch == 0;
    if (!better) {
      if (value && best_metric)
        better = *value > *best_metric || (*value == *best_metric && loss < best_loss);
      else if (value)
        better = true;  // a defined AUC beats none
      else if (!best_metric)
        better = loss < best_loss;
    }
    summary.train_seconds = seconds_before + SecondsSince(t_start);
    if (better) {
      summary.best_epoch = epoch;
      summary.time_to_best = summary.train_seconds;
      best_metric = value;
      best_loss = loss;
      best_params = params;
      save(epoch);
    }
    save_state(epoch, better);
    if (options.progress) {
      std::fprintf(stderr, "epoch %d/%d: loss %.4f, val loss %s, acc %s, AUC %s, scene AUC %s, top-1 %s/%s, %.1f s%s\n",
                   epoch, options.epochs, stats.train_loss, OptFixed(stats.val_loss, 4).c_str(),
                   OptFixed(stats.val_accuracy, 3).c_str(), OptFixed(stats.val_auc, 3).c_str(),
                   OptFixed(stats.val_scene_auc, 3).c_str(), OptFixed(stats.val_top1, 2).c_str(),
                   OptFixed(stats.val_top1_chance, 2).c_str(), stats.seconds, better ? " (best)" : "");
      std::fflush(stderr);
    }
  }
  summary.train_seconds = seconds_before + SecondsSince(t_start);
  params = best_params;
  save(summary.best_epoch);
  return summary;
}

}  // namespace wts::learning
