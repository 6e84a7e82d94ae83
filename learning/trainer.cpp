// The training loop (trainer.h).
#include "learning/trainer.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string>

#include "core/error.h"
#include "core/mpi.h"
#include "core/parallel_for.h"
#include "learning/adam.h"
#include "learning/batching.h"
#include "learning/metrics.h"
#include "learning/training_state.h"

namespace wts::learning {
namespace {

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

bool AllFinite(const MatrixX3<float>& m) {
  return m.allFinite();
}

// Validates the scenes against the model's input sizes (one line naming the scene and what is wrong).
void CheckScenes(const AffordanceModel<float>& model, const std::vector<TrainScene>& scenes) {
  const ModelConfig& config = model.config();
  for (const TrainScene& s : scenes) {
    auto fail = [&](const std::string& what) { throw InputError(s.name + ": " + what); };
    if (s.clouds.target.rows() < 1) fail("empty target cloud");
    if (!AllFinite(s.clouds.target)) fail("non-finite value in the target cloud");
    if (!AllFinite(s.clouds.obstacle)) fail("non-finite value in the obstacle cloud");
    if (s.robots.size() != s.labels.size())
      fail(std::to_string(s.robots.size()) + " robot inputs but " + std::to_string(s.labels.size()) +
           " labels");
    if (!s.extra.empty() && s.extra.size() != s.labels.size())
      fail(std::to_string(s.extra.size()) + " extra flags but " + std::to_string(s.labels.size()) +
           " labels");
    for (size_t i = 0; i < s.robots.size(); ++i) {
      const RobotInput<float>& r = s.robots[i];
      const std::string which = "sample " + std::to_string(i) + ": ";
      if (r.q.size() != config.dof)
        fail(which + "expected " + std::to_string(config.dof) + " joint values, got " +
             std::to_string(r.q.size()));
      if (r.keypoints.rows() != config.num_keypoints)
        fail(which + "expected " + std::to_string(config.num_keypoints) + " key points, got " +
             std::to_string(r.keypoints.rows()));
      if (!r.q.allFinite() || !r.keypoints.allFinite()) fail(which + "non-finite joint value or key point");
      if (s.labels[i] != 0.0f && s.labels[i] != 1.0f)
        fail(which + "label " + std::to_string(s.labels[i]) + " is not 0 or 1");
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
    std::fprintf(stderr, "\r\033[Kepoch %d/%d [%s] %d/%d batches, loss %.4f", epoch_, epochs_, bar.c_str(),
                 done, total_, loss);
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

// The split (SplitByScene) into `train` and `val`, and the summary's counts, pos_weight and majority
// accuracy.
TrainSummary SplitScenes(const std::vector<TrainScene>& scenes, const TrainOptions& options,
                         std::vector<int>* train, std::vector<int>* val) {
  TrainSummary summary;
  const std::vector<bool> is_val =
      SplitByScene(static_cast<int>(scenes.size()), options.validation_fraction, options.seed);
  for (size_t i = 0; i < scenes.size(); ++i) (is_val[i] ? *val : *train).push_back(static_cast<int>(i));
  for (int i : *train)
    for (float y : scenes[static_cast<size_t>(i)].labels) {
      ++summary.train_samples;
      summary.train_positives += y == 1.0f;
    }
  for (int i : *val)
    for (float y : scenes[static_cast<size_t>(i)].labels) {
      ++summary.val_samples;
      summary.val_positives += y == 1.0f;
    }
  summary.train_scenes = static_cast<int>(train->size());
  summary.val_scenes = static_cast<int>(val->size());
  if (summary.train_samples == 0) throw InputError("the training split has no samples");
  if (!val->empty() && summary.val_samples == 0) throw InputError("the validation split has no samples");
  const long train_negatives = summary.train_samples - summary.train_positives;
  if (options.pos_weight > 0.0) {
    summary.pos_weight = options.pos_weight;
  } else {
    if (summary.train_positives == 0 || train_negatives == 0)
      throw InputError(
          "the training split has " + std::to_string(summary.train_positives) + " positives and " +
          std::to_string(train_negatives) +
          " negatives: the default pos_weight (negatives / positives) needs both; set pos_weight");
    summary.pos_weight = static_cast<double>(train_negatives) / static_cast<double>(summary.train_positives);
  }
  const long n = val->empty() ? summary.train_samples : summary.val_samples;
  const long p = val->empty() ? summary.train_positives : summary.val_positives;
  summary.majority_accuracy = static_cast<double>(std::max(p, n - p)) / static_cast<double>(n);
  return summary;
}

// One epoch of training: a workspace per thread and per-scene-slot buffers of a batch, grown to the largest
// batch and reused across batches and epochs.
class EpochTrainer {
 public:
  EpochTrainer(AffordanceModel<float>& model, const std::vector<TrainScene>& scenes,
               const TrainOptions& options, double pos_weight)
      : model_(model),
        scenes_(scenes),
        options_(options),
        pos_weight_(static_cast<float>(pos_weight)),
        n_params_(model.parameters().size()),
        grad_(n_params_) {
    ws_.resize(static_cast<size_t>(options.threads));
    for (auto& w : ws_) w = model.MakeWorkspace();
  }

  // Trains `epoch` over the scenes of `train` (one Adam step per batch); returns the mean training loss.
  double Run(int epoch, const std::vector<int>& train, Adam<float>& adam) {
    Eigen::Map<VectorX<float>> params = model_.parameters();
    const std::vector<std::vector<BatchPart>> batches =
        MakeBatches(scenes_, train, options_.batch_size, options_.seed, epoch);
    ProgressBar bar(options_.progress && mpi::Rank() == 0, epoch, options_.epochs,
                    static_cast<int>(batches.size()));
    double loss_sum = 0.0;
    long loss_samples = 0;
    for (size_t b = 0; b < batches.size(); ++b) {
      const std::vector<BatchPart>& parts = batches[b];
      long m = 0;
      for (const BatchPart& p : parts) m += static_cast<long>(p.samples.size());
      const double batch_loss = BatchGradient(parts, epoch, 1.0f / static_cast<float>(m));
      if (!std::isfinite(batch_loss) || !grad_.allFinite())
        throw InputError("training diverged: non-finite loss or gradient at epoch " + std::to_string(epoch) +
                         ", batch " + std::to_string(b + 1) + " (lower the learning rate)");
      adam.Step(params, grad_);
      loss_sum += batch_loss;
      loss_samples += m;
      bar.Update(static_cast<int>(b + 1), loss_sum / static_cast<double>(loss_samples));
    }
    bar.Clear();
    return loss_sum / static_cast<double>(std::max(1L, loss_samples));
  }

 private:
  // grad_ = the batch's gradient (loss scaled by loss_scale: the mean over its samples); returns its loss.
  double BatchGradient(const std::vector<BatchPart>& parts, int epoch, float loss_scale) {
    const size_t n_parts = parts.size();
    if (slot_grad_.size() < n_parts) {
      slot_grad_.resize(n_parts, VectorX<float>::Zero(n_params_));
      slot_robots_.resize(n_parts);
      slot_clouds_.resize(n_parts);
      slot_labels_.resize(n_parts);
      slot_logits_.resize(n_parts);
      slot_loss_.resize(n_parts);
    }
    // Under mpirun, rank r computes the parts k with k % N == r (its i-th into slot i), and every rank then
    // holds every part's gradient from the gather; alone, the process computes them all.
    const int rank = mpi::Rank(), ranks = mpi::Size();
    const int mine = (static_cast<int>(n_parts) - rank + ranks - 1) / ranks;
    wts::ParallelFor(mine, options_.threads, [&](int i, int thread) {
      const size_t k = static_cast<size_t>(rank + i * ranks);
      PartGradient(parts[k], epoch, loss_scale, static_cast<size_t>(i), thread);
    });
    if (ranks == 1) {
      // Sum in the batch's scene order (not completion order): identical for any thread count.
      grad_ = slot_grad_[0];
      double batch_loss = slot_loss_[0];
      for (size_t k = 1; k < n_parts; ++k) {
        grad_ += slot_grad_[k];
        batch_loss += slot_loss_[k];
      }
      return batch_loss;
    }
    // The same sum, in the same order, of the gathered parts: identical for any number of ranks.
    std::vector<float> local(static_cast<size_t>(mine) * (static_cast<size_t>(n_params_) + 2));
    for (int i = 0; i < mine; ++i) {
      float* at = local.data() + static_cast<size_t>(i) * (static_cast<size_t>(n_params_) + 2);
      std::copy(slot_grad_[static_cast<size_t>(i)].data(),
                slot_grad_[static_cast<size_t>(i)].data() + n_params_, at);
      std::memcpy(at + n_params_, &slot_loss_[static_cast<size_t>(i)],
                  sizeof(double));  // the loss, bit for bit
    }
    std::vector<size_t> offsets;
    const auto t_wait = Clock::now();
    mpi::Barrier();  // (only to tell the wait for the slowest rank from the transfer in the report)
    const auto t_gather = Clock::now();
    const std::vector<float> all = mpi::AllGather(local, &offsets);
    wait_seconds_ += std::chrono::duration<double>(t_gather - t_wait).count();
    gather_seconds_ += SecondsSince(t_gather);
    ++gathers_;
    auto part = [&](size_t k) {  // part k: rank k % N's (k / N)-th
      return all.data() + offsets[k % static_cast<size_t>(ranks)] +
             (k / static_cast<size_t>(ranks)) * (static_cast<size_t>(n_params_) + 2);
    };
    auto loss_of = [&](size_t k) {
      double loss;
      std::memcpy(&loss, part(k) + n_params_, sizeof(double));
      return loss;
    };
    grad_ = Eigen::Map<const VectorX<float>>(part(0), n_params_);
    double batch_loss = loss_of(0);
    for (size_t k = 1; k < n_parts; ++k) {
      grad_ += Eigen::Map<const VectorX<float>>(part(k), n_params_);
      batch_loss += loss_of(k);
    }
    return batch_loss;
  }

  // One scene of a batch into slot k, on `thread`'s workspace (turned first under the yaw augmentation).
  void PartGradient(const BatchPart& part, int epoch, float loss_scale, size_t k, int thread) {
    const TrainScene& s = scenes_[static_cast<size_t>(part.scene)];
    std::vector<RobotInput<float>>& robots = slot_robots_[k];
    std::vector<float>& labels = slot_labels_[k];
    robots.resize(part.samples.size());
    labels.resize(part.samples.size());
    for (size_t i = 0; i < part.samples.size(); ++i) {  // same-size Eigen assignments: no allocation
      robots[i].q = s.robots[static_cast<size_t>(part.samples[i])].q;
      robots[i].keypoints = s.robots[static_cast<size_t>(part.samples[i])].keypoints;
      labels[i] = s.labels[static_cast<size_t>(part.samples[i])];
    }
    const SceneClouds<float>* clouds = &s.clouds;
    if (options_.yaw_augmentation > 0) {
      const double yaw = YawAugmentationAngle(options_.seed, epoch, part.scene, options_.yaw_augmentation);
      SceneClouds<float>& turned = slot_clouds_[k];
      TurnAboutBaseZ(s.clouds, yaw, &turned, robots);
      clouds = &turned;
    }
    VectorX<float>& g = slot_grad_[k];
    g.setZero();
    slot_loss_[k] = model_.ForwardBackward(*clouds, robots, labels, pos_weight_, loss_scale, g,
                                           &slot_logits_[k], *ws_[static_cast<size_t>(thread)]);
  }

  AffordanceModel<float>& model_;
  const std::vector<TrainScene>& scenes_;
  const TrainOptions& options_;
  const float pos_weight_;
  const Eigen::Index n_params_;
  std::vector<std::unique_ptr<Workspace<float>>> ws_;  // one per thread
  std::vector<VectorX<float>> slot_grad_;              // (n_params) each
  std::vector<std::vector<RobotInput<float>>> slot_robots_;
  std::vector<SceneClouds<float>> slot_clouds_;  // a turned copy of the part's scene (yaw augmentation)
  std::vector<std::vector<float>> slot_labels_, slot_logits_;
  std::vector<double> slot_loss_;
  VectorX<float> grad_;  // (n_params) the batch gradient

 public:
  // Under mpirun: the time waiting for the slowest rank before each gather, and in the gathers themselves.
  double wait_seconds_ = 0.0, gather_seconds_ = 0.0;
  long gathers_ = 0;
};

// The best epoch so far by TrainOptions::selection: the higher validation metric (pooled or within-scene
// AUC), then the lower validation loss (train loss without a split); a defined metric beats none.
class BestEpoch {
 public:
  explicit BestEpoch(CheckpointSelection selection) : selection_(selection) {}
  // Continues from a resumed summary's best epoch (none for a fresh summary).
  void Restore(const TrainSummary& summary) {
    if (const EpochStats* b = summary.best()) {
      SetMetric(Metric(*b));
      loss_ = b->val_loss.value_or(b->train_loss);
    }
  }
  // Whether `stats` beats the best so far (`first`: there is none), and if so, takes it as the best.
  bool Offer(const EpochStats& stats, bool first) {
    const double loss = stats.val_loss.value_or(stats.train_loss);
    const std::optional<double> value = Metric(stats);
    bool better = first;
    if (!better) {
      if (value && has_metric_)
        better = *value > metric_ || (*value == metric_ && loss < loss_);
      else if (value)
        better = true;  // a defined AUC beats none
      else if (!has_metric_)
        better = loss < loss_;
    }
    if (better) {
      SetMetric(value);
      loss_ = loss;
    }
    return better;
  }

 private:
  std::optional<double> Metric(const EpochStats& e) const {
    return selection_ == CheckpointSelection::SceneAuc ? e.val_scene_auc : e.val_auc;
  }
  CheckpointSelection selection_;
  void SetMetric(std::optional<double> m) {
    has_metric_ = m.has_value();
    metric_ = m.value_or(0.0);
  }
  bool has_metric_ = false;  // (not an optional: GCC 12 warned its payload may be used uninitialised)
  double metric_ = 0.0;
  double loss_ = 0.0;
};

// PredictScenes; under mpirun each rank predicts the scenes at positions v % N == rank of `which` and every
// rank gets all of them from the gather (each scene's logits depend only on the model and the scene).
std::vector<std::vector<float>> Predict(const AffordanceModel<float>& model,
                                        const std::vector<TrainScene>& scenes, const std::vector<int>& which,
                                        int threads) {
  const size_t rank = static_cast<size_t>(mpi::Rank()), ranks = static_cast<size_t>(mpi::Size());
  if (ranks == 1) return PredictScenes(model, scenes, which, threads);
  std::vector<int> mine;
  for (size_t v = rank; v < which.size(); v += ranks) mine.push_back(which[v]);
  std::vector<float> local;
  for (const std::vector<float>& logits : PredictScenes(model, scenes, mine, threads))
    local.insert(local.end(), logits.begin(), logits.end());
  std::vector<size_t> offsets;
  const std::vector<float> all = mpi::AllGather(local, &offsets);
  std::vector<std::vector<float>> out(which.size());
  std::vector<size_t> at(offsets.begin(), offsets.end() - 1);  // each rank's next logit
  for (size_t v = 0; v < which.size(); ++v) {
    const size_t n = scenes[static_cast<size_t>(which[v])].robots.size();
    size_t& from = at[v % ranks];
    out[v].assign(all.begin() + static_cast<std::ptrdiff_t>(from),
                  all.begin() + static_cast<std::ptrdiff_t>(from + n));
    from += n;
  }
  return out;
}

// The validation metrics of the epoch's model over the scenes of `val` into `stats` (nothing without a
// split).
void Validate(const AffordanceModel<float>& model, const std::vector<TrainScene>& scenes,
              const std::vector<int>& val, const TrainOptions& options, double pos_weight,
              EpochStats& stats) {
  if (val.empty()) return;
  try {
    ValidationMetrics(scenes, val, Predict(model, scenes, val, options.threads), pos_weight, stats);
  } catch (const InputError& e) {
    throw InputError("validation at epoch " + std::to_string(stats.epoch) + ": " + e.what());
  }
}

// The best checkpoint (TrainOptions::checkpoint; nothing without one): the model's parameters, header extra =
// checkpoint_extra + the settings, the summary and `epoch`.
void SaveBest(const AffordanceModel<float>& model, const TrainOptions& options, const TrainSummary& summary,
              int epoch) {
  if (options.checkpoint.empty() || mpi::Rank() != 0) return;  // under mpirun, rank 0 writes
  nlohmann::json extra =
      options.checkpoint_extra.is_object() ? options.checkpoint_extra : nlohmann::json::object();
  extra["training"] = options.ToJson();
  extra["summary"] = summary.ToJson();
  extra["epoch"] = epoch;
  SaveCheckpoint(options.checkpoint, model, extra);
}

}  // namespace

TrainSummary Train(AffordanceModel<float>& model, const std::vector<TrainScene>& scenes,
                   const TrainOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("train options: " + why);
  if (scenes.empty()) throw InputError("no training scenes");
  CheckScenes(model, scenes);
  std::vector<int> train, val;
  TrainSummary summary = SplitScenes(scenes, options, &train, &val);

  Eigen::Map<VectorX<float>> params = model.parameters();
  Adam<float> adam(static_cast<size_t>(params.size()), options.adam);
  EpochTrainer trainer(model, scenes, options, summary.pos_weight);
  VectorX<float> best_params = params;  // (n_params)
  const TrainingState state(options, ResumeSettings(options, model, scenes.size(), summary));
  const ResumePoint start = state.Resume(model, best_params, adam, summary);
  BestEpoch best(options.selection);
  best.Restore(summary);

  const auto t_start = Clock::now();
  for (int epoch = start.first_epoch; epoch <= options.epochs; ++epoch) {
    const auto t_epoch = Clock::now();
    EpochStats stats;
    stats.epoch = epoch;
    stats.train_loss = trainer.Run(epoch, train, adam);
    Validate(model, scenes, val, options, summary.pos_weight, stats);
    stats.seconds = SecondsSince(t_epoch);
    summary.epochs.push_back(stats);
    const bool better = best.Offer(stats, summary.best_epoch == 0);
    summary.train_seconds = start.seconds_before + SecondsSince(t_start);
    if (better) {
      summary.best_epoch = epoch;
      summary.time_to_best = summary.train_seconds;
      best_params = params;
      SaveBest(model, options, summary, epoch);
    }
    if (mpi::Rank() == 0) state.Save(epoch, better, model, adam, summary);  // every rank resumes from it
    if (options.progress && mpi::Rank() == 0) {
      std::fprintf(stderr, "%s%s\n", EpochReport(stats, options.epochs).c_str(), better ? " (best)" : "");
      std::fflush(stderr);
    }
  }
  summary.train_seconds = start.seconds_before + SecondsSince(t_start);
  if (mpi::Distributed() && options.progress && mpi::Rank() == 0 && trainer.gathers_ > 0) {
    const double steps = static_cast<double>(trainer.gathers_);
    std::fprintf(
        stderr,
        "%d processes, %ld steps: %.2f ms a step waiting for the slowest rank, %.2f ms in the gather of "
        "the scenes' gradients (%zu parameters each)\n",
        mpi::Size(), trainer.gathers_, 1000.0 * trainer.wait_seconds_ / steps,
        1000.0 * trainer.gather_seconds_ / steps, static_cast<size_t>(model.parameters().size()));
    std::fflush(stderr);
  }
  params = best_params;
  SaveBest(model, options, summary, summary.best_epoch);
  return summary;
}

}  // namespace wts::learning
