// Training the behaviour-cloning policy (see policy_trainer.h).
#include "learning/policy_trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <span>

#include "core/error.h"
#include "core/parallel_for.h"
#include "core/rng.h"

namespace wts::learning {
namespace {

constexpr uint64_t kPurposeSplit = 0x9011u, kPurposeShuffle = 0x9012u;

nlohmann::json Optional(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

std::vector<int> Permutation(int n, uint64_t key) {
  std::vector<int> p(static_cast<size_t>(n));
  std::iota(p.begin(), p.end(), 0);
  Rng rng(key);
  for (int i = n - 1; i > 0; --i)
    std::swap(p[static_cast<size_t>(i)], p[static_cast<size_t>(rng.UniformInt(0, i))]);
  return p;
}

struct Sums {
  double total = 0, pose = 0, bce = 0;
  long steps = 0, gripper_correct = 0;
  long fires_early = 0, misses_last = 0;  // sequences
};

class PolicyEpochTrainer {
 public:
  PolicyEpochTrainer(PolicyNetwork<float>& model, const std::vector<PolicySequence>& data,
                     const PolicyTrainOptions& options)
      : model_(model),
        data_(data),
        options_(options),
        n_params_(model.parameters().size()),
        grad_(n_params_) {
    for (int t = 0; t < options.threads; ++t) ws_.push_back(model.MakeWorkspace());
  }

  // One sequence's loss (sums over its steps), its gradient (scaled) added into g when g is not empty.
  Sums Sequence(const PolicySequence& s, float scale, Eigen::Ref<PolicyVector<float>> g,
                PolicyWorkspace<float>& ws, bool count_gripper) {
    Sums sums;
    const size_t T = s.clouds.size();
    const size_t w = options_.window > 0 ? static_cast<size_t>(options_.window) : T;
    PolicyState<float> state, next;
    std::vector<PolicyOutput<float>> outputs;
    bool early = false;
    for (size_t a = 0; a < T; a += w) {
      const size_t n = std::min(w, T - a);
      const std::span<const MatrixN3<float>> clouds(s.clouds.data() + a, n);
      const std::span<const PolicyTarget<float>> targets(s.targets.data() + a, n);
      const PolicySequenceLoss<float> l = model_.ForwardBackward(
          clouds, targets, options_.loss, scale, g, ws, count_gripper ? &outputs : nullptr, &state, &next);
      sums.total += l.total, sums.pose += l.pose, sums.bce += l.bce, sums.steps += l.steps;
      if (count_gripper)
        for (size_t k = 0; k < n; ++k) {
          const bool fires = outputs[k].gripper_logit > 0;
          sums.gripper_correct += fires == (targets[k].gripper > 0.5f);
          if (a + k + 1 < T)
            early = early || fires;
          else
            sums.misses_last += !fires;
        }
      state = next;  // where the next window starts (the gradient stops there)
    }
    sums.fires_early = early;
    return sums;
  }

  Sums Run(int epoch, const std::vector<int>& train, Adam<float>& adam) {
    Eigen::Map<PolicyVector<float>> params = model_.parameters();
    const std::vector<int> order =
        Permutation(static_cast<int>(train.size()),
                    StreamKey({options_.seed, kPurposeShuffle, static_cast<uint64_t>(epoch)}));
    Sums sums;
    const size_t B = static_cast<size_t>(options_.batch_size);
    for (size_t b0 = 0; b0 < order.size(); b0 += B) {
      const size_t nb = std::min(B, order.size() - b0);
      long steps = 0;
      for (size_t k = 0; k < nb; ++k)
        steps += static_cast<long>(
            data_[static_cast<size_t>(train[static_cast<size_t>(order[b0 + k])])].clouds.size());
      Grow(nb);
      const float scale = 1.0f / static_cast<float>(steps);
      ParallelFor(static_cast<int>(nb), options_.threads, [&](int k, int thread) {
        const PolicySequence& s =
            data_[static_cast<size_t>(train[static_cast<size_t>(order[b0 + static_cast<size_t>(k)])])];
        PolicyVector<float>& g = slot_grad_[static_cast<size_t>(k)];
        g.setZero();
        slot_sums_[static_cast<size_t>(k)] = Sequence(s, scale, g, *ws_[static_cast<size_t>(thread)], false);
      });
      grad_ = slot_grad_[0];  // summed in the batch's order: the same for any thread count
      for (size_t k = 1; k < nb; ++k) grad_ += slot_grad_[k];
      double batch = 0;
      for (size_t k = 0; k < nb; ++k) {
        batch += slot_sums_[k].total;
        sums.pose += slot_sums_[k].pose;
        sums.bce += slot_sums_[k].bce;
      }
      if (!std::isfinite(batch) || !grad_.allFinite())
        throw InputError("policy training diverged: non-finite loss or gradient at epoch " +
                         std::to_string(epoch) + " (lower the learning rate)");
      adam.Step(params, grad_);
      sums.total += batch;
      sums.steps += steps;
    }
    return sums;
  }

  Sums Validate(const std::vector<int>& val) {
    Grow(val.size());
    ParallelFor(static_cast<int>(val.size()), options_.threads, [&](int k, int thread) {
      PolicyVector<float> none;  // forward only
      slot_sums_[static_cast<size_t>(k)] = Sequence(data_[static_cast<size_t>(val[static_cast<size_t>(k)])],
                                                    1.0f, none, *ws_[static_cast<size_t>(thread)], true);
    });
    Sums sums;
    for (size_t k = 0; k < val.size(); ++k) {
      const Sums& s = slot_sums_[k];
      sums.total += s.total, sums.pose += s.pose, sums.bce += s.bce, sums.steps += s.steps;
      sums.gripper_correct += s.gripper_correct;
      sums.fires_early += s.fires_early, sums.misses_last += s.misses_last;
    }
    return sums;
  }

 private:
  void Grow(size_t n) {
    if (slot_grad_.size() >= n) return;
    slot_grad_.resize(n, PolicyVector<float>::Zero(n_params_));
    slot_sums_.resize(n);
  }
  PolicyNetwork<float>& model_;
  const std::vector<PolicySequence>& data_;
  const PolicyTrainOptions& options_;
  const Eigen::Index n_params_;
  std::vector<std::unique_ptr<PolicyWorkspace<float>>> ws_;
  std::vector<PolicyVector<float>> slot_grad_;
  std::vector<Sums> slot_sums_;
  PolicyVector<float> grad_;
};

void CheckData(const std::vector<PolicySequence>& data) {
  if (data.empty()) throw InputError("policy training: no sequences");
  for (size_t i = 0; i < data.size(); ++i) {
    const PolicySequence& s = data[i];
    const std::string where = "policy training: sequence " + std::to_string(i);
    if (s.clouds.empty()) throw InputError(where + ": no steps");
    if (s.clouds.size() != s.targets.size())
      throw InputError(where + ": " + std::to_string(s.clouds.size()) + " clouds, " +
                       std::to_string(s.targets.size()) + " targets");
    for (size_t t = 0; t < s.clouds.size(); ++t) {
      if (s.clouds[t].rows() < 1) throw InputError(where + ", step " + std::to_string(t) + ": empty cloud");
      ValidateTarget(s.targets[t], where + ", step " + std::to_string(t));
    }
  }
}

}  // namespace

bool PolicyTrainOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (epochs < 1) return fail("epochs must be >= 1");
  if (batch_size < 1) return fail("batch_size must be >= 1");
  if (window < 0) return fail("window must be >= 0");
  if (!(validation_fraction >= 0 && validation_fraction < 1))
    return fail("validation_fraction must be in [0, 1)");
  if (threads < 1) return fail("threads must be >= 1");
  std::string k;
  if (!adam.IsValid(&k)) return fail("adam: " + k);
  try {
    loss.Validate();
  } catch (const InputError& e) {
    return fail(std::string("loss: ") + e.what());
  }
  return true;
}

nlohmann::json PolicyTrainOptions::ToJson() const {
  return {{"epochs", epochs},
          {"batch_size", batch_size},
          {"window", window},
          {"seed", seed},
          {"validation_fraction", validation_fraction},
          {"lr", adam.lr},
          {"alpha", loss.alpha},
          {"beta", loss.beta},
          {"pos_weight", loss.pos_weight},
          {"gripper_points", loss.gripper_points.rows()}};
}

nlohmann::json PolicyEpochStats::ToJson() const {
  return {{"epoch", epoch},
          {"train_loss", train_loss},
          {"train_pose", train_pose},
          {"train_bce", train_bce},
          {"val_loss", Optional(val_loss)},
          {"val_pose", Optional(val_pose)},
          {"val_bce", Optional(val_bce)},
          {"val_gripper_accuracy", Optional(val_gripper_accuracy)},
          {"val_fires_early", Optional(val_fires_early)},
          {"val_misses_last", Optional(val_misses_last)},
          {"seconds", seconds}};
}

const PolicyEpochStats* PolicyTrainSummary::best() const {
  for (const PolicyEpochStats& e : epochs)
    if (e.epoch == best_epoch) return &e;
  return nullptr;
}

nlohmann::json PolicyTrainSummary::ToJson() const {
  nlohmann::json e = nlohmann::json::array();
  for (const PolicyEpochStats& s : epochs) e.push_back(s.ToJson());
  return {{"sequences", sequences},   {"train_sequences", train_sequences}, {"val_sequences", val_sequences},
          {"steps", steps},           {"train_steps", train_steps},         {"val_steps", val_steps},
          {"best_epoch", best_epoch}, {"train_seconds", train_seconds},     {"epochs", e}};
}

PolicyTrainSummary TrainPolicy(PolicyNetwork<float>& model, const std::vector<PolicySequence>& data,
                               const PolicyTrainOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("policy training options: " + why);
  CheckData(data);
  const auto t0 = std::chrono::steady_clock::now();
  PolicyTrainSummary summary;
  const int n = static_cast<int>(data.size());
  summary.sequences = n;
  int n_val = static_cast<int>(std::lround(options.validation_fraction * n));
  if (options.validation_fraction > 0 && n >= 2)
    n_val = std::clamp(n_val, 1, n - 1);
  else
    n_val = 0;
  const std::vector<int> perm = Permutation(n, StreamKey({options.seed, kPurposeSplit}));
  std::vector<int> val(perm.begin(), perm.begin() + n_val), train(perm.begin() + n_val, perm.end());
  std::sort(val.begin(), val.end());
  std::sort(train.begin(), train.end());
  summary.train_sequences = static_cast<int>(train.size());
  summary.val_sequences = n_val;
  for (int i : train) summary.train_steps += static_cast<long>(data[static_cast<size_t>(i)].clouds.size());
  for (int i : val) summary.val_steps += static_cast<long>(data[static_cast<size_t>(i)].clouds.size());
  summary.steps = summary.train_steps + summary.val_steps;

  Adam<float> adam(static_cast<size_t>(model.parameters().size()), options.adam);
  PolicyEpochTrainer trainer(model, data, options);
  PolicyVector<float> best = model.parameters();
  double best_loss = std::numeric_limits<double>::infinity();
  for (int epoch = 1; epoch <= options.epochs; ++epoch) {
    const auto te = std::chrono::steady_clock::now();
    const Sums tr = trainer.Run(epoch, train, adam);
    PolicyEpochStats st;
    st.epoch = epoch;
    const double steps = static_cast<double>(std::max(tr.steps, 1L));
    st.train_loss = tr.total / steps, st.train_pose = tr.pose / steps, st.train_bce = tr.bce / steps;
    if (!val.empty()) {
      const Sums v = trainer.Validate(val);
      const double vs = static_cast<double>(std::max(v.steps, 1L));
      st.val_loss = v.total / vs, st.val_pose = v.pose / vs, st.val_bce = v.bce / vs;
      st.val_gripper_accuracy = static_cast<double>(v.gripper_correct) / vs;
      st.val_fires_early = static_cast<double>(v.fires_early) / static_cast<double>(val.size());
      st.val_misses_last = static_cast<double>(v.misses_last) / static_cast<double>(val.size());
    }
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - te).count();
    summary.epochs.push_back(st);
    const double loss = st.val_loss ? *st.val_loss : st.train_loss;
    if (options.progress)
      std::fprintf(stderr, "policy epoch %d/%d: train %.5f (pose %.5f, bce %.4f)%s in %.1f s\n", epoch,
                   options.epochs, st.train_loss, st.train_pose, st.train_bce,
                   st.val_loss
                       ? (", val " + std::to_string(*st.val_loss) + " (pose " + std::to_string(*st.val_pose) +
                          ", gripper fires early " + std::to_string(*st.val_fires_early) +
                          ", misses the end " + std::to_string(*st.val_misses_last) + ")")
                             .c_str()
                       : "",
                   st.seconds);
    if (loss < best_loss) {
      best_loss = loss;
      best = model.parameters();
      summary.best_epoch = epoch;
      summary.train_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!options.checkpoint.empty()) {
        nlohmann::json extra =
            options.checkpoint_extra.is_object() ? options.checkpoint_extra : nlohmann::json::object();
        extra["training"] = options.ToJson();
        extra["summary"] = summary.ToJson();
        extra["epoch"] = epoch;
        SavePolicy(options.checkpoint, model, extra);
      }
    }
  }
  model.parameters() = best;
  summary.train_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

}  // namespace wts::learning
