// AttentionPooling (PyG AttentionalAggregation copied per node type, outputs summed), docs/network.md:
//   for type t: g = x W_g^T + b_g (N, 1), h = x W_theta^T + b_theta (N, C),
//   a = softmax_n(g) (max-subtracted, + 1e-16),  r_t = sum_n a_n h_n;   r = sum_t r_t  (C).
#pragma once

#include <array>
#include <string>

#include "learning/gatv2.h"

namespace wts::learning {

struct AttentionPoolingParams {
  std::array<LinearParams, kNumNodeTypes> gate;   // C -> 1, names pool.<type>.gate.*
  std::array<LinearParams, kNumNodeTypes> theta;  // C -> C_out, names pool.<type>.theta.*
  int C = 0;
};
template <typename T>
AttentionPoolingParams RegisterAttentionPooling(ParameterStore<T>& store, const std::string& prefix, int C,
                                                int C_out);

template <typename T>
struct AttentionPoolingCache {
  std::array<MatrixRM<T>, kNumNodeTypes> g;                // (N_t, 1) gate logits
  std::array<MatrixRM<T>, kNumNodeTypes> a;                // (N_t, 1) softmax weights
  std::array<MatrixRM<T>, kNumNodeTypes> h;                // (N_t, C_out)
  std::array<MatrixRM<T>, kNumNodeTypes> dh, dg, dx_gate;  // backward scratch, per type (fixed shapes)
  Eigen::Matrix<T, Eigen::Dynamic, 1> r;                   // (C_out)
};

// x[t] (N_t, C) (a type may have no nodes: it contributes nothing) -> cache.r.
template <typename T>
void AttentionPoolingForward(const T* params, const AttentionPoolingParams& p,
                             const std::array<const MatrixRM<T>*, kNumNodeTypes>& x,
                             AttentionPoolingCache<T>& c);
// d r (C_out) -> parameter gradients (accumulated) and dx[t] ASSIGNED (N_t, C) where not nullptr. Rules:
//   dh_n = a_n dr;  da_n = h_n . dr;  dg_n = a_n (da_n - sum_k a_k da_k)  (the max is a constant).
template <typename T>
void AttentionPoolingBackward(const T* params, const AttentionPoolingParams& p,
                              const std::array<const MatrixRM<T>*, kNumNodeTypes>& x,
                              AttentionPoolingCache<T>& c, const Eigen::Matrix<T, Eigen::Dynamic, 1>& dr,
                              T* grads, const std::array<MatrixRM<T>*, kNumNodeTypes>& dx);

// Binary cross-entropy with logits and a positive-class weight w, stable for any z:
//   l = w y softplus(-z) + (1 - y) softplus(z),  dl/dz = (1 - y) sigmoid(z) - w y sigmoid(-z).
template <typename T>
T BceWithLogits(T z, T y, T pos_weight, T* dl_dz);

}  // namespace wts::learning
