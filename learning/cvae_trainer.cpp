// The CVAE training loop (cvae_trainer.h).
#include "learning/cvae_trainer.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "core/error.h"
#include "core/mpi.h"
#include "core/parallel_for.h"
#include "core/rng.h"
#include "learning/adam.h"
#include "learning/batching.h"

namespace wts::learning {
namespace {

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr uint64_t kPurposeTrainEps = 0xC7AE01u;  // eps of a training sample (seed, epoch, scene)
constexpr uint64_t kPurposeValEps = 0xC7AE02u;    // eps of a validation sample (seed, scene)

nlohmann::json Optional(const std::optional<double>& x) {
  return x ? nlohmann::json(*x) : nlohmann::json(nullptr);
}

// eps (S, Z) of one scene: counter-based normals of `key`, sample-major.
void FillEps(uint64_t key, int samples, int Z, MatrixRM<float>& eps) {
  eps.resize(samples, Z);
  for (int s = 0; s < samples; ++s)
    for (int k = 0; k < Z; ++k)
      eps(s, k) = static_cast<float>(
          HashNormal(key, static_cast<uint64_t>(s) * static_cast<uint64_t>(Z) + static_cast<uint64_t>(k)));
}

// The positives of each scene, as a scene whose every sample is a positive (labels 1); scenes without one
// are counted in `skipped`.
std::vector<TrainScene> Positives(const CvaeModel<float>& model, const std::vector<TrainScene>& scenes,
                                  int* skipped) {
  std::vector<TrainScene> out;
  for (const TrainScene& s : scenes) {
    auto fail = [&](const std::string& what) { throw InputError(s.name + ": " + what); };
    if (s.robots.size() != s.labels.size())
      fail(std::to_string(s.robots.size()) + " robot inputs but " + std::to_string(s.labels.size()) +
           " labels");
    TrainScene p;
    p.name = s.name;
    for (std::size_t i = 0; i < s.robots.size(); ++i) {
      if (s.labels[i] != 1.0f) continue;
      const VectorX<float>& q = s.robots[i].q;
      if (q.size() != model.config().dof)
        fail("sample " + std::to_string(i) + ": expected " + std::to_string(model.config().dof) +
             " joint values, got " + std::to_string(q.size()));
      if (!q.allFinite()) fail("sample " + std::to_string(i) + ": non-finite joint value");
      RobotInput<float> r;
      r.q = q;
      p.robots.push_back(std::move(r));
      p.labels.push_back(1.0f);
    }
    if (p.robots.empty()) {
      ++*skipped;
      continue;
    }
    if (s.clouds.target.rows() < 1) fail("empty target cloud");
    if (!s.clouds.target.allFinite()) fail("non-finite value in the target cloud");
    if (!s.clouds.obstacle.allFinite()) fail("non-finite value in the obstacle cloud");
    p.clouds = s.clouds;
    out.push_back(std::move(p));
  }
  return out;
}

struct Sums {
  double total = 0, recon = 0, kl = 0;
  long samples = 0;
};

class CvaeEpochTrainer {
 public:
  CvaeEpochTrainer(CvaeModel<float>& model, const std::vector<TrainScene>& scenes,
                   const TrainOptions& options)
      : model_(model),
        scenes_(scenes),
        options_(options),
        n_params_(model.parameters().size()),
        grad_(n_params_) {
    for (int t = 0; t < options.threads; ++t) ws_.push_back(model.MakeWorkspace());
  }

  Sums Run(int epoch, const std::vector<int>& train, Adam<float>& adam) {
    Eigen::Map<VectorX<float>> params = model_.parameters();
    const std::vector<std::vector<BatchPart>> batches =
        MakeBatches(scenes_, train, options_.batch_size, options_.seed, epoch);
    Sums sums;
    for (std::size_t b = 0; b < batches.size(); ++b) {
      const std::vector<BatchPart>& parts = batches[b];
      long m = 0;
      for (const BatchPart& p : parts) m += static_cast<long>(p.samples.size());
      Grow(parts.size());
      const float scale = 1.0f / static_cast<float>(m);
      ParallelFor(static_cast<int>(parts.size()), options_.threads, [&](int k, int thread) {
        const BatchPart& part = parts[static_cast<std::size_t>(k)];
        const TrainScene& s = scenes_[static_cast<std::size_t>(part.scene)];
        std::vector<VectorX<float>>& qs = slot_q_[static_cast<std::size_t>(k)];
        qs.resize(part.samples.size());
        for (std::size_t i = 0; i < part.samples.size(); ++i)
          qs[i] = s.robots[static_cast<std::size_t>(part.samples[i])].q;
        // eps keyed by the sample's index in its scene, not by its place in the batch
        MatrixRM<float>& eps = slot_eps_[static_cast<std::size_t>(k)];
        const uint64_t key = StreamKey({options_.seed, kPurposeTrainEps, static_cast<uint64_t>(epoch),
                                        static_cast<uint64_t>(part.scene)});
        const int Z = model_.latent();
        eps.resize(static_cast<Eigen::Index>(part.samples.size()), Z);
        for (std::size_t i = 0; i < part.samples.size(); ++i)
          for (int z = 0; z < Z; ++z)
            eps(static_cast<Eigen::Index>(i), z) = static_cast<float>(
                HashNormal(key, static_cast<uint64_t>(part.samples[i]) * static_cast<uint64_t>(Z) +
                                    static_cast<uint64_t>(z)));
        VectorX<float>& g = slot_grad_[static_cast<std::size_t>(k)];
        g.setZero();
        slot_loss_[static_cast<std::size_t>(k)] =
            model_.ForwardBackward(s.clouds, qs, eps, scale, g, *ws_[static_cast<std::size_t>(thread)]);
      });
      grad_ = slot_grad_[0];  // summed in the batch's scene order: the same for any thread count
      for (std::size_t k = 1; k < parts.size(); ++k) grad_ += slot_grad_[k];
      double batch_loss = 0;
      for (std::size_t k = 0; k < parts.size(); ++k) {
        batch_loss += slot_loss_[k].total;
        sums.recon += slot_loss_[k].recon;
        sums.kl += slot_loss_[k].kl;
      }
      if (!std::isfinite(batch_loss) || !grad_.allFinite())
        throw InputError("cvae training diverged: non-finite loss or gradient at epoch " +
                         std::to_string(epoch) + ", batch " + std::to_string(b + 1) +
                         " (lower the learning rate)");
      adam.Step(params, grad_);
      sums.total += batch_loss;
      sums.samples += m;
    }
    return sums;
  }

  // The loss of the scenes of `val` with their fixed eps (no gradient).
  Sums Validate(const std::vector<int>& val) {
    Grow(val.size());
    ParallelFor(static_cast<int>(val.size()), options_.threads, [&](int k, int thread) {
      const int scene = val[static_cast<std::size_t>(k)];
      const TrainScene& s = scenes_[static_cast<std::size_t>(scene)];
      std::vector<VectorX<float>>& qs = slot_q_[static_cast<std::size_t>(k)];
      qs.resize(s.robots.size());
      for (std::size_t i = 0; i < s.robots.size(); ++i) qs[i] = s.robots[i].q;
      FillEps(StreamKey({options_.seed, kPurposeValEps, static_cast<uint64_t>(scene)}),
              static_cast<int>(qs.size()), model_.latent(), slot_eps_[static_cast<std::size_t>(k)]);
      VectorX<float> no_gradient;  // empty: forward only
      slot_loss_[static_cast<std::size_t>(k)] =
          model_.ForwardBackward(s.clouds, qs, slot_eps_[static_cast<std::size_t>(k)], 1.0f, no_gradient,
                                 *ws_[static_cast<std::size_t>(thread)]);
    });
    Sums sums;
    for (std::size_t k = 0; k < val.size(); ++k) {
      sums.total += slot_loss_[k].total;
      sums.recon += slot_loss_[k].recon;
      sums.kl += slot_loss_[k].kl;
      sums.samples += static_cast<long>(scenes_[static_cast<std::size_t>(val[k])].robots.size());
    }
    return sums;
  }

 private:
  void Grow(std::size_t n) {
    if (slot_grad_.size() >= n) return;
    slot_grad_.resize(n, VectorX<float>::Zero(n_params_));
    slot_q_.resize(n);
    slot_eps_.resize(n);
    slot_loss_.resize(n);
  }

  CvaeModel<float>& model_;
  const std::vector<TrainScene>& scenes_;
  const TrainOptions& options_;
  const Eigen::Index n_params_;
  std::vector<std::unique_ptr<CvaeWorkspace<float>>> ws_;  // one per thread
  std::vector<VectorX<float>> slot_grad_;                  // (n_params) each
  std::vector<std::vector<VectorX<float>>> slot_q_;
  std::vector<MatrixRM<float>> slot_eps_;
  std::vector<CvaeLoss<float>> slot_loss_;
  VectorX<float> grad_;
};

void SaveBest(const CvaeModel<float>& model, const TrainOptions& options, const CvaeTrainSummary& summary,
              int epoch) {
  if (options.checkpoint.empty()) return;
  nlohmann::json extra =
      options.checkpoint_extra.is_object() ? options.checkpoint_extra : nlohmann::json::object();
  extra["training"] = options.ToJson();
  extra["summary"] = summary.ToJson();
  extra["epoch"] = epoch;
  SaveCvae(options.checkpoint, model, extra);
}

}  // namespace

nlohmann::json CvaeEpochStats::ToJson() const {
  return {{"epoch", epoch},
          {"train_loss", train_loss},
          {"train_recon", train_recon},
          {"train_kl", train_kl},
          {"val_loss", Optional(val_loss)},
          {"val_recon", Optional(val_recon)},
          {"val_kl", Optional(val_kl)},
          {"seconds", seconds}};
}

const CvaeEpochStats* CvaeTrainSummary::best() const {
  for (const CvaeEpochStats& e : epochs)
    if (e.epoch == best_epoch) return &e;
  return nullptr;
}

nlohmann::json CvaeTrainSummary::ToJson() const {
  nlohmann::json e = nlohmann::json::array();
  for (const CvaeEpochStats& s : epochs) e.push_back(s.ToJson());
  const CvaeEpochStats* b = best();
  return {{"scenes", scenes},
          {"skipped_scenes", skipped_scenes},
          {"samples", samples},
          {"train_scenes", train_scenes},
          {"val_scenes", val_scenes},
          {"train_samples", train_samples},
          {"val_samples", val_samples},
          {"best_epoch", best_epoch},
          {"val_loss", b ? Optional(b->val_loss) : nlohmann::json(nullptr)},
          {"train_loss", b ? nlohmann::json(b->train_loss) : nlohmann::json(nullptr)},
          {"train_seconds", train_seconds},
          {"time_to_best", time_to_best},
          {"epochs", e}};
}

CvaeTrainSummary TrainCvae(CvaeModel<float>& model, const std::vector<TrainScene>& all,
                           const TrainOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("train options: " + why);
  if (options.yaw_augmentation > 0) throw InputError("cvae training: yaw augmentation is not supported");
  if (!options.state.empty())
    throw InputError("cvae training: resuming (a training state) is not supported; train from the start");
  if (mpi::Distributed()) throw InputError("cvae training: not under mpirun (one process only)");
  CvaeTrainSummary summary;
  const std::vector<TrainScene> scenes = Positives(model, all, &summary.skipped_scenes);
  if (scenes.empty()) throw InputError("cvae training: no scene has a successful sample (label 1)");
  summary.scenes = static_cast<int>(scenes.size());
  const std::vector<bool> is_val = SplitByScene(summary.scenes, options.validation_fraction, options.seed);
  std::vector<int> train, val;
  for (int i = 0; i < summary.scenes; ++i) {
    const long n = static_cast<long>(scenes[static_cast<std::size_t>(i)].robots.size());
    summary.samples += n;
    if (is_val[static_cast<std::size_t>(i)]) {
      val.push_back(i);
      summary.val_samples += n;
    } else {
      train.push_back(i);
      summary.train_samples += n;
    }
  }
  summary.train_scenes = static_cast<int>(train.size());
  summary.val_scenes = static_cast<int>(val.size());

  Eigen::Map<VectorX<float>> params = model.parameters();
  Adam<float> adam(static_cast<std::size_t>(params.size()), options.adam);
  CvaeEpochTrainer trainer(model, scenes, options);
  VectorX<float> best_params = params;
  double best_loss = 0;
  const auto t_start = Clock::now();
  for (int epoch = 1; epoch <= options.epochs; ++epoch) {
    const auto t_epoch = Clock::now();
    CvaeEpochStats stats;
    stats.epoch = epoch;
    const Sums t = trainer.Run(epoch, train, adam);
    const double nt = static_cast<double>(std::max(1L, t.samples));
    stats.train_loss = t.total / nt;
    stats.train_recon = t.recon / nt;
    stats.train_kl = t.kl / nt;
    if (!val.empty()) {
      const Sums v = trainer.Validate(val);
      const double nv = static_cast<double>(std::max(1L, v.samples));
      stats.val_loss = v.total / nv;
      stats.val_recon = v.recon / nv;
      stats.val_kl = v.kl / nv;
    }
    stats.seconds = SecondsSince(t_epoch);
    summary.epochs.push_back(stats);
    const double loss = stats.val_loss.value_or(stats.train_loss);
    const bool better = summary.best_epoch == 0 || loss < best_loss;
    summary.train_seconds = SecondsSince(t_start);
    if (better) {
      summary.best_epoch = epoch;
      summary.time_to_best = summary.train_seconds;
      best_loss = loss;
      best_params = params;
      SaveBest(model, options, summary, epoch);
    }
    if (options.progress) {
      std::fprintf(stderr, "epoch %d/%d: loss %.4f (recon %.4f, kl %.4f)", epoch, options.epochs,
                   stats.train_loss, stats.train_recon, stats.train_kl);
      if (stats.val_loss)
        std::fprintf(stderr, ", val loss %.4f (recon %.4f, kl %.4f)", *stats.val_loss, *stats.val_recon,
                     *stats.val_kl);
      std::fprintf(stderr, ", %.1f s%s\n", stats.seconds, better ? " (best)" : "");
      std::fflush(stderr);
    }
  }
  summary.train_seconds = SecondsSince(t_start);
  params = best_params;
  SaveBest(model, options, summary, summary.best_epoch);
  return summary;
}

}  // namespace wts::learning
