#include "learning/attention_pooling.h"

#include <cmath>
#include <limits>

namespace wts::learning {

namespace {
constexpr double kSoftmaxEps = 1e-16;
}

template <typename T>
AttentionPoolingParams RegisterAttentionPooling(ParameterStore<T>& store, const std::string& prefix, int C,
                                                int C_out) {
  AttentionPoolingParams p;
  p.C = C_out;
  for (int t = 0; t < kNumNodeTypes; ++t) {
    const std::string name = prefix + "." + kNodeTypeNames[t];
    p.gate[t] = RegisterLinear(store, name + ".gate", C, 1);
    p.theta[t] = RegisterLinear(store, name + ".theta", C, C_out);
  }
  return p;
}

template <typename T>
void AttentionPoolingForward(const T* P, const AttentionPoolingParams& p,
                             const std::array<const MatrixRM<T>*, kNumNodeTypes>& x,
                             AttentionPoolingCache<T>& c) {
  c.r.setZero(p.C);
  for (int t = 0; t < kNumNodeTypes; ++t) {
    const Eigen::Index n = x[t]->rows();
    if (n == 0) continue;
    LinearForward(P, p.gate[t], *x[t], c.g[t]);
    LinearForward(P, p.theta[t], *x[t], c.h[t]);
    const T m = c.g[t].maxCoeff();
    c.a[t] = (c.g[t].array() - m).exp().matrix();
    c.a[t] /= (c.a[t].sum() + static_cast<T>(kSoftmaxEps));
    c.r.noalias() += c.h[t].transpose() * c.a[t].col(0);  // (C, N) (N)
  }
}

template <typename T>
void AttentionPoolingBackward(const T* P, const AttentionPoolingParams& p,
                              const std::array<const MatrixRM<T>*, kNumNodeTypes>& x,
                              AttentionPoolingCache<T>& c, const Eigen::Matrix<T, Eigen::Dynamic, 1>& dr,
                              T* G, const std::array<MatrixRM<T>*, kNumNodeTypes>& dx) {
  for (int t = 0; t < kNumNodeTypes; ++t) {
    const Eigen::Index n = x[t]->rows();
    if (n == 0) {
      if (dx[t] != nullptr) dx[t]->resize(0, x[t]->cols());
      continue;
    }
    MatrixRM<T>& dh = c.dh[t];
    MatrixRM<T>& dg = c.dg[t];
    dh.resize(n, p.C);
    dh.noalias() = c.a[t] * dr.transpose();  // (N, 1) (1, C)
    dg.resize(n, 1);
    dg.noalias() = c.h[t] * dr;  // da_n = h_n . dr
    const T dot = (dg.array() * c.a[t].array()).sum();
    dg = (c.a[t].array() * (dg.array() - dot)).matrix();
    if (dx[t] != nullptr) {
      LinearBackward(P, p.theta[t], *x[t], dh, G, dx[t]);
      LinearBackward(P, p.gate[t], *x[t], dg, G, &c.dx_gate[t]);  // (N, C) through the gate
      *dx[t] += c.dx_gate[t];
    } else {
      LinearBackward(P, p.theta[t], *x[t], dh, G, static_cast<MatrixRM<T>*>(nullptr));
      LinearBackward(P, p.gate[t], *x[t], dg, G, static_cast<MatrixRM<T>*>(nullptr));
    }
  }
}

template <typename T>
T BceWithLogits(T z, T y, T w, T* dl_dz) {
  // softplus(z) = max(z, 0) + log1p(exp(-|z|)); softplus(-z) = softplus(z) - z
  const T sp = std::max(z, T(0)) + std::log1p(std::exp(-std::abs(z)));
  const T sp_neg = sp - z;
  if (dl_dz != nullptr) {
    const T sig = z >= 0 ? T(1) / (T(1) + std::exp(-z)) : std::exp(z) / (T(1) + std::exp(z));
    *dl_dz = (T(1) - y) * sig - w * y * (T(1) - sig);
  }
  return w * y * sp_neg + (T(1) - y) * sp;
}

#define WTS_INSTANTIATE(T)                                                                                 \
  template AttentionPoolingParams RegisterAttentionPooling<T>(ParameterStore<T>&, const std::string&, int, \
                                                              int);                                        \
  template void AttentionPoolingForward<T>(const T*, const AttentionPoolingParams&,                        \
                                           const std::array<const MatrixRM<T>*, kNumNodeTypes>&,           \
                                           AttentionPoolingCache<T>&);                                     \
  template void AttentionPoolingBackward<T>(                                                               \
      const T*, const AttentionPoolingParams&, const std::array<const MatrixRM<T>*, kNumNodeTypes>&,       \
      AttentionPoolingCache<T>&, const Eigen::Matrix<T, Eigen::Dynamic, 1>&, T*,                           \
      const std::array<MatrixRM<T>*, kNumNodeTypes>&);                                                     \
  template T BceWithLogits<T>(T, T, T, T*);
WTS_INSTANTIATE(float)
WTS_INSTANTIATE(double)
#undef WTS_INSTANTIATE

}  // namespace wts::learning
