// Adam with decoupled weight decay (AdamW, Loshchilov & Hutter: p <- p - lr * wd * p, applied before the
// Adam update and NOT added to the gradient), optional global gradient-norm clipping, one loop with bias
// correction and an explicit step count; m and v are flat buffers in the parameter layout.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

namespace wts::learning {

struct AdamOptions {
  double lr = 1e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0;  // decoupled (AdamW-style), 0 = off
  double clip_grad_norm =
      0;  // > 0: scale g by clip / (|g|_2 + 1e-6) when |g|_2 > clip (torch's rule); 0 = off
  bool IsValid(std::string* why) const;
};

template <typename T>
class Adam {
 public:
  using Vector = Eigen::Matrix<T, Eigen::Dynamic, 1>;
  Adam(std::size_t num_parameters, const AdamOptions& options);  // throws InputError on bad options

  // One update of `params` with gradient `grads` (both (P)); `grads` is read only (clipping is applied
  // on the fly). Returns the gradient's L2 norm before clipping. Throws on a non-finite gradient.
  //   t += 1;  c = clip factor;  p -= lr wd p;  m = b1 m + (1-b1) c g;  v = b2 v + (1-b2) (c g)^2
  //   p -= lr (m / (1 - b1^t)) / (sqrt(v / (1 - b2^t)) + eps)
  double Step(Eigen::Ref<Vector> params, const Eigen::Ref<const Vector>& grads);

  std::int64_t step_count() const { return step_; }
  const Vector& m() const { return m_; }
  const Vector& v() const { return v_; }
  const AdamOptions& options() const { return options_; }
  void set_lr(double lr) { options_.lr = lr; }
  // Resuming: restores the step count and both moments (sizes must match).
  void Restore(std::int64_t step, const Vector& m, const Vector& v);
  // State file: one JSON header line {"format": "wts-adam-1", "step", "size"} then m and v as float64.
  void SaveState(const std::string& path) const;
  void LoadState(const std::string& path);  // throws IoError/InputError naming the file

 private:
  AdamOptions options_;
  std::int64_t step_ = 0;
  Vector m_, v_;  // (P)
};

}  // namespace wts::learning
