// Linear, activations and MLP as explicit forward/backward pairs over the flat buffers (parameters
// and gradients in the ParameterStore layout; explicit backward passes, no autodiff).
// Forward writes what backward needs into a caller-owned cache (reused between calls: no allocation once
// the shapes have been seen); backward ACCUMULATES parameter gradients into `grads` (same layout as the
// parameters; nullptr = not needed) and ASSIGNS the input gradient (nullptr = not needed).
#pragma once

#include <string>
#include <vector>

#include "learning/parameter_store.h"
#include "learning/tensor.h"

namespace wts::learning {

enum class Activation { kNone, kReLU, kLeakyReLU, kGELU };

struct ActivationSpec {
  Activation kind = Activation::kReLU;
  double slope = 0.01;  // LeakyReLU negative slope
};

// y = act(x) elementwise, in place on (N, C).
template <typename T>
void ActivationForward(const ActivationSpec& act, const MatrixRM<T>& x, MatrixRM<T>& y);
// dx = dy * act'(x) elementwise (x = the pre-activation); dy and dx may alias.
template <typename T>
void ActivationBackward(const ActivationSpec& act, const MatrixRM<T>& x, const MatrixRM<T>& dy,
                        MatrixRM<T>& dx);

struct LinearParams {
  TensorRef weight;  // (out, in)
  TensorRef bias;    // (out)
  int in = 0;
  int out = 0;
};
template <typename T>
LinearParams RegisterLinear(ParameterStore<T>& store, const std::string& prefix, int in, int out);

// y = x W^T + b: x (N, in) -> y (N, out).
template <typename T>
void LinearForward(const T* params, const LinearParams& p, const MatrixRM<T>& x, MatrixRM<T>& y);
// dW += dy^T x, db += sum_n dy_n, dx = dy W (when dx != nullptr).
template <typename T>
void LinearBackward(const T* params, const LinearParams& p, const MatrixRM<T>& x, const MatrixRM<T>& dy,
                    T* grads, MatrixRM<T>* dx);

// MLP(c0, ..., ck): Linear, act, ..., Linear (plain last). Names <prefix>.<i>.weight|bias.
struct MlpParams {
  std::vector<LinearParams> layers;
  ActivationSpec act;
  int in() const { return layers.front().in; }
  int out() const { return layers.back().out; }
};
template <typename T>
MlpParams RegisterMlp(ParameterStore<T>& store, const std::string& prefix, const std::vector<int>& widths,
                      ActivationSpec act = {});

template <typename T>
struct MlpCache {
  MatrixRM<T> input;                // (N, c0): the caller writes the input here, then calls MlpForward
  std::vector<MatrixRM<T>> pre;     // pre[i] (N, c_{i+1}): layer i's output before the activation
  std::vector<MatrixRM<T>> post;    // post[i] (N, c_{i+1}): after the activation (i < k-1)
  std::vector<MatrixRM<T>> d_pre;   // d_pre[i] (N, c_{i+1}): backward scratch, one per layer (fixed shapes)
  std::vector<MatrixRM<T>> d_post;  // d_post[i] (N, c_{i+1})
  const MatrixRM<T>& output() const { return pre.back(); }  // (N, ck)
};

template <typename T>
void MlpForward(const T* params, const MlpParams& p, MlpCache<T>& cache);
// dy (N, ck) -> parameter gradients (accumulated) and dx (N, c0) (assigned, when not nullptr).
template <typename T>
void MlpBackward(const T* params, const MlpParams& p, MlpCache<T>& cache, const MatrixRM<T>& dy, T* grads,
                 MatrixRM<T>* dx);

}  // namespace wts::learning
