#include "learning/lstm.h"

#include <cmath>

#include "core/error.h"
#include "learning/dense.h"

namespace wts::learning {

namespace {
template <typename T>
T Sigmoid(T z) {
  // stable for any z: exp of a non-positive argument only
  if (z >= 0) return T(1) / (T(1) + std::exp(-z));
  const T e = std::exp(z);
  return e / (T(1) + e);
}

// z (4H) -> [sigmoid(i), sigmoid(f), tanh(g), sigmoid(o)] in place.
template <typename T>
void ActivateGates(T* z, int H) {
  for (int k = 0; k < 2 * H; ++k) z[k] = Sigmoid(z[k]);
  for (int k = 2 * H; k < 3 * H; ++k) z[k] = std::tanh(z[k]);
  for (int k = 3 * H; k < 4 * H; ++k) z[k] = Sigmoid(z[k]);
}
}  // namespace

template <typename T>
LstmParams RegisterLstm(ParameterStore<T>& store, const std::string& prefix, int in, int hidden) {
  LstmParams p;
  p.in = in;
  p.hidden = hidden;
  p.weight_ih = store.AddMatrix(prefix + ".weight_ih", 4 * hidden, in, ParameterInit::kGlorot);
  p.weight_hh = store.AddMatrix(prefix + ".weight_hh", 4 * hidden, hidden, ParameterInit::kGlorot);
  p.bias_ih = store.AddVector(prefix + ".bias_ih", 4 * hidden, ParameterInit::kZeros);
  p.bias_hh = store.AddVector(prefix + ".bias_hh", 4 * hidden, ParameterInit::kZeros);
  return p;
}

template <typename T>
void LstmForward(const T* params, const LstmParams& p, LstmCache<T>& c) {
  const int H = p.hidden;
  const Eigen::Index steps = c.input.rows();
  if (c.input.cols() != p.in)
    throw InternalError("lstm: input has " + std::to_string(c.input.cols()) + " columns, expected " +
                        std::to_string(p.in));
  if ((c.h0.size() != 0 && c.h0.size() != H) || (c.c0.size() != 0 && c.c0.size() != H))
    throw InternalError("lstm: initial state of " + std::to_string(c.h0.size()) + " / " +
                        std::to_string(c.c0.size()) + " values, expected " + std::to_string(H));
  c.gates.resize(steps, 4 * H);
  c.h.resize(steps, H);
  c.c.resize(steps, H);
  c.tanh_c.resize(steps, H);
  c.h_prev.resize(steps, H);
  if (steps == 0) return;
  // input products of every step at once: (T, In) W_ih^T, plus both biases
  Gemm<T>(false, true, c.input, p.weight_ih.Of(params), T(0), c.gates);
  c.gates.rowwise() += (p.bias_ih.Vec(params) + p.bias_hh.Vec(params)).transpose();
  const auto Whh = p.weight_hh.Of(params);  // (4H, H)
  for (Eigen::Index t = 0; t < steps; ++t) {
    if (t == 0) {
      if (c.h0.size() == H)
        c.h_prev.row(0) = c.h0.transpose();
      else
        c.h_prev.row(0).setZero();
    } else {
      c.h_prev.row(t) = c.h.row(t - 1);
    }
    c.gates.row(t).noalias() += c.h_prev.row(t) * Whh.transpose();
    T* z = &c.gates(t, 0);
    ActivateGates(z, H);
    for (int k = 0; k < H; ++k) {
      const T cp = t > 0 ? c.c(t - 1, k) : (c.c0.size() == H ? c.c0[k] : T(0));
      const T ct = z[H + k] * cp + z[k] * z[2 * H + k];
      const T tc = std::tanh(ct);
      c.c(t, k) = ct;
      c.tanh_c(t, k) = tc;
      c.h(t, k) = z[3 * H + k] * tc;
    }
  }
}

template <typename T>
void LstmBackward(const T* params, const LstmParams& p, LstmCache<T>& c, const MatrixRM<T>& dh_out, T* grads,
                  MatrixRM<T>* dx, Eigen::Matrix<T, Eigen::Dynamic, 1>* dh0,
                  Eigen::Matrix<T, Eigen::Dynamic, 1>* dc0) {
  const int H = p.hidden;
  const Eigen::Index steps = c.input.rows();
  if (dh_out.rows() != steps || dh_out.cols() != H)
    throw InternalError("lstm backward: dh is (" + std::to_string(dh_out.rows()) + ", " +
                        std::to_string(dh_out.cols()) + "), expected (" + std::to_string(steps) + ", " +
                        std::to_string(H) + ")");
  c.d_gates.resize(steps, 4 * H);
  c.dh.setZero(H);  // dL/dh_t through the recurrence (from step t + 1)
  c.dc.setZero(H);  // dL/dc_t through the recurrence
  const auto Whh = p.weight_hh.Of(params);
  for (Eigen::Index t = steps - 1; t >= 0; --t) {
    c.dh += dh_out.row(t).transpose();
    const T* z = &c.gates(t, 0);
    T* dz = &c.d_gates(t, 0);
    for (int k = 0; k < H; ++k) {
      const T i = z[k], f = z[H + k], g = z[2 * H + k], o = z[3 * H + k];
      const T tc = c.tanh_c(t, k);
      const T cp = t > 0 ? c.c(t - 1, k) : (c.c0.size() == H ? c.c0[k] : T(0));
      const T dh = c.dh[k];
      const T dct = c.dc[k] + dh * o * (T(1) - tc * tc);  // h = o tanh(c)
      dz[k] = dct * g * i * (T(1) - i);
      dz[H + k] = dct * cp * f * (T(1) - f);
      dz[2 * H + k] = dct * i * (T(1) - g * g);
      dz[3 * H + k] = dh * tc * o * (T(1) - o);
      c.dc[k] = dct * f;  // to c_{t-1}
    }
    c.dh.noalias() = (c.d_gates.row(t) * Whh).transpose();  // to h_{t-1}
  }
  if (grads != nullptr && steps > 0) {
    auto dWih = p.weight_ih.Of(grads);
    Gemm<T>(true, false, c.d_gates, c.input, T(1), dWih);  // (4H, T) (T, In)
    auto dWhh = p.weight_hh.Of(grads);
    Gemm<T>(true, false, c.d_gates, c.h_prev, T(1), dWhh);  // (4H, T) (T, H)
    // both biases enter z alike
    p.bias_ih.Vec(grads) += c.d_gates.colwise().sum().transpose();
    p.bias_hh.Vec(grads) += c.d_gates.colwise().sum().transpose();
  }
  if (dx != nullptr) {
    dx->resize(steps, p.in);
    if (steps > 0) Gemm<T>(false, false, c.d_gates, p.weight_ih.Of(params), T(0), *dx);  // (T, 4H) (4H, In)
  }
  if (dh0 != nullptr) *dh0 = c.dh;
  if (dc0 != nullptr) *dc0 = c.dc;
}

#define WTS_INSTANTIATE(T)                                                                          \
  template LstmParams RegisterLstm<T>(ParameterStore<T>&, const std::string&, int, int);            \
  template void LstmForward<T>(const T*, const LstmParams&, LstmCache<T>&);                         \
  template void LstmBackward<T>(const T*, const LstmParams&, LstmCache<T>&, const MatrixRM<T>&, T*, \
                                MatrixRM<T>*, Eigen::Matrix<T, Eigen::Dynamic, 1>*,                 \
                                Eigen::Matrix<T, Eigen::Dynamic, 1>*);
WTS_INSTANTIATE(float)
WTS_INSTANTIATE(double)
#undef WTS_INSTANTIATE

}  // namespace wts::learning
