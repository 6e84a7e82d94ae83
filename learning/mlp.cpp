#include "learning/mlp.h"

#include <cmath>
#include <numbers>

#include "learning/dense.h"

namespace wts::learning {

template <typename T>
void ActivationForward(const ActivationSpec& act, const MatrixRM<T>& x, MatrixRM<T>& y) {
  y.resize(x.rows(), x.cols());
  switch (act.kind) {
    case Activation::kNone:
      y = x;
      break;
    case Activation::kReLU:
      y = x.cwiseMax(T(0));
      break;
    case Activation::kLeakyReLU: {
      const T s = static_cast<T>(act.slope);
      y = (x.array() > T(0)).select(x.array(), s * x.array());
      break;
    }
    case Activation::kGELU: {
      // exact GELU (torch's default): x * Phi(x), Phi(x) = (1 + erf(x / sqrt 2)) / 2
      const T inv_sqrt2 = static_cast<T>(1.0 / std::numbers::sqrt2);
      const T* xp = x.data();
      T* yp = y.data();
      for (Eigen::Index i = 0; i < x.size(); ++i)
        yp[i] = xp[i] * T(0.5) * (T(1) + std::erf(xp[i] * inv_sqrt2));
      break;
    }
  }
}

template <typename T>
void ActivationBackward(const ActivationSpec& act, const MatrixRM<T>& x, const MatrixRM<T>& dy,
                        MatrixRM<T>& dx) {
  dx.resize(x.rows(), x.cols());
  switch (act.kind) {
    case Activation::kNone:
      if (&dx != &dy) dx = dy;
      break;
    case Activation::kReLU:  // d relu(x)/dx = [x > 0]
      dx = (x.array() > T(0)).select(dy.array(), T(0));
      break;
    case Activation::kLeakyReLU: {  // = 1 (x > 0), slope otherwise
      const T s = static_cast<T>(act.slope);
      dx = (x.array() > T(0)).select(dy.array(), s * dy.array());
      break;
    }
    case Activation::kGELU: {
      // d/dx [x Phi(x)] = Phi(x) + x phi(x), phi(x) = exp(-x^2/2) / sqrt(2 pi)
      const T inv_sqrt2 = static_cast<T>(1.0 / std::numbers::sqrt2);
      const T inv_sqrt2pi = static_cast<T>(1.0 / std::sqrt(2.0 * std::numbers::pi));
      const T* xp = x.data();
      const T* gp = dy.data();
      T* dp = dx.data();
      for (Eigen::Index i = 0; i < x.size(); ++i) {
        const T v = xp[i];
        const T d = T(0.5) * (T(1) + std::erf(v * inv_sqrt2)) + v * inv_sqrt2pi * std::exp(T(-0.5) * v * v);
        dp[i] = gp[i] * d;
      }
      break;
    }
  }
}

template <typename T>
LinearParams RegisterLinear(ParameterStore<T>& store, const std::string& prefix, int in, int out) {
  LinearParams p;
  p.in = in;
  p.out = out;
  p.weight = store.AddMatrix(prefix + ".weight", out, in, ParameterInit::kGlorot);
  p.bias = store.AddVector(prefix + ".bias", out, ParameterInit::kZeros);
  return p;
}

template <typename T>
void LinearForward(const T* params, const LinearParams& p, const MatrixRM<T>& x, MatrixRM<T>& y) {
  const auto W = p.weight.Of(params);  // (out, in)
  const auto b = p.bias.Vec(params);   // (out)
  y.resize(x.rows(), p.out);
  Gemm<T>(false, true, x, W, T(0), y);  // x W^T
  y.rowwise() += b.transpose();
}

template <typename T>
void LinearBackward(const T* params, const LinearParams& p, const MatrixRM<T>& x, const MatrixRM<T>& dy,
                    T* grads, MatrixRM<T>* dx) {
  if (grads != nullptr) {
    auto dW = p.weight.Of(grads);  // (out, in) += dy^T (out, N) x (N, in)
    Gemm<T>(true, false, dy, x, T(1), dW);
    p.bias.Vec(grads) += dy.colwise().sum().transpose();
  }
  if (dx != nullptr) {
    dx->resize(x.rows(), p.in);
    Gemm<T>(false, false, dy, p.weight.Of(params), T(0), *dx);  // (N, out) (out, in)
  }
}

template <typename T>
MlpParams RegisterMlp(ParameterStore<T>& store, const std::string& prefix, const std::vector<int>& widths,
                      ActivationSpec act) {
  MlpParams p;
  p.act = act;
  for (std::size_t i = 0; i + 1 < widths.size(); ++i) {
    p.layers.push_back(RegisterLinear(store, prefix + "." + std::to_string(i), widths[i], widths[i + 1]));
  }
  return p;
}

template <typename T>
void MlpForward(const T* params, const MlpParams& p, MlpCache<T>& c) {
  const std::size_t k = p.layers.size();
  c.pre.resize(k);
  c.post.resize(k);
  for (std::size_t i = 0; i < k; ++i) {
    const MatrixRM<T>& x = i == 0 ? c.input : c.post[i - 1];
    LinearForward(params, p.layers[i], x, c.pre[i]);
    if (i + 1 < k) ActivationForward(p.act, c.pre[i], c.post[i]);
  }
}

template <typename T>
void MlpBackward(const T* params, const MlpParams& p, MlpCache<T>& c, const MatrixRM<T>& dy, T* grads,
                 MatrixRM<T>* dx) {
  const std::size_t k = p.layers.size();
  c.d_pre.resize(k);
  c.d_post.resize(k);
  for (std::size_t ii = k; ii-- > 0;) {
    const MatrixRM<T>& x = ii == 0 ? c.input : c.post[ii - 1];
    const MatrixRM<T>& d_out = ii + 1 == k ? dy : c.d_pre[ii];  // d pre[ii]
    if (ii == 0) {
      LinearBackward(params, p.layers[ii], x, d_out, grads, dx);
    } else {
      LinearBackward(params, p.layers[ii], x, d_out, grads, &c.d_post[ii - 1]);
      ActivationBackward(p.act, c.pre[ii - 1], c.d_post[ii - 1],
                         c.d_pre[ii - 1]);  // d pre = d post act'(pre)
    }
  }
}

#define WTS_INSTANTIATE(T)                                                                                   \
  template void ActivationForward<T>(const ActivationSpec&, const MatrixRM<T>&, MatrixRM<T>&);               \
  template void ActivationBackward<T>(const ActivationSpec&, const MatrixRM<T>&, const MatrixRM<T>&,         \
                                      MatrixRM<T>&);                                                         \
  template LinearParams RegisterLinear<T>(ParameterStore<T>&, const std::string&, int, int);                 \
  template void LinearForward<T>(const T*, const LinearParams&, const MatrixRM<T>&, MatrixRM<T>&);           \
  template void LinearBackward<T>(const T*, const LinearParams&, const MatrixRM<T>&, const MatrixRM<T>&, T*, \
                                  MatrixRM<T>*);                                                             \
  template MlpParams RegisterMlp<T>(ParameterStore<T>&, const std::string&, const std::vector<int>&,         \
                                    ActivationSpec);                                                         \
  template void MlpForward<T>(const T*, const MlpParams&, MlpCache<T>&);                                     \
  template void MlpBackward<T>(const T*, const MlpParams&, MlpCache<T>&, const MatrixRM<T>&, T*,             \
                               MatrixRM<T>*);
WTS_INSTANTIATE(float)
WTS_INSTANTIATE(double)
#undef WTS_INSTANTIATE

}  // namespace wts::learning
