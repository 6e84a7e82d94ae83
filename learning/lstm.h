// LSTM cell with torch.nn.LSTMCell's parameters, gate order and equations, run over a sequence of T steps
// (forward) and back through time (BPTT). For step t with input x_t (In) and state (h, c) (H each):
//   z = W_ih x_t + b_ih + W_hh h + b_hh     (4H), rows [i; f; g; o] of the weights (torch's order)
//   i = sigmoid(z_i), f = sigmoid(z_f), g = tanh(z_g), o = sigmoid(z_o)
//   c' = f * c + i * g,  h' = o * tanh(c')
// Names <prefix>.weight_ih (4H, In), .weight_hh (4H, H), .bias_ih (4H), .bias_hh (4H): torch's, so a
// state_dict maps one to one. The input products of all T steps are one GEMM each way; only the recurrent
// product is per step. Caches are the caller's and keep their shapes (no allocation after warm-up).
#pragma once

#include <string>

#include "learning/parameter_store.h"
#include "learning/tensor.h"

namespace wts::learning {

struct LstmParams {
  TensorRef weight_ih;  // (4H, In)
  TensorRef weight_hh;  // (4H, H)
  TensorRef bias_ih;    // (4H)
  TensorRef bias_hh;    // (4H)
  int in = 0;
  int hidden = 0;
};
// Glorot weights, zero biases (the store's rules; torch's own init is uniform(+-1/sqrt(H)) everywhere).
template <typename T>
LstmParams RegisterLstm(ParameterStore<T>& store, const std::string& prefix, int in, int hidden);

template <typename T>
struct LstmCache {
  MatrixRM<T> input;                           // (T, In): the caller writes the inputs here, one step per row
  Eigen::Matrix<T, Eigen::Dynamic, 1> h0;      // (H) initial state; empty = zeros
  Eigen::Matrix<T, Eigen::Dynamic, 1> c0;      // (H)
  MatrixRM<T> gates;                           // (T, 4H) [i, f, g, o] after their activations
  MatrixRM<T> h, c;                            // (T, H) the state after each step
  MatrixRM<T> tanh_c;                          // (T, H) tanh(c_t)
  MatrixRM<T> h_prev;                          // (T, H) the state each step started from (row 0 = h0)
  MatrixRM<T> d_gates;                         // (T, 4H) backward scratch: dL/dz
  Eigen::Matrix<T, Eigen::Dynamic, 1> dh, dc;  // (H) backward scratch
};

// Runs the T = cache.input.rows() steps from (h0, c0). Throws InternalError when input has not In columns
// or h0 / c0 are neither empty nor (H) (a programming error).
template <typename T>
void LstmForward(const T* params, const LstmParams& p, LstmCache<T>& cache);

// dh_out (T, H): dL/dh_t from outside the recurrence (the heads of every step). ACCUMULATES the parameter
// gradients into `grads`; ASSIGNS dx (T, In), dh0 and dc0 (H) where not nullptr.
template <typename T>
void LstmBackward(const T* params, const LstmParams& p, LstmCache<T>& cache, const MatrixRM<T>& dh_out,
                  T* grads, MatrixRM<T>* dx, Eigen::Matrix<T, Eigen::Dynamic, 1>* dh0,
                  Eigen::Matrix<T, Eigen::Dynamic, 1>* dc0);

}  // namespace wts::learning
