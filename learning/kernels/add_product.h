// c = beta c + op(a) op(b) for Eigen operands, op = identity or transpose (beta == 0 ignores c's old values,
// NaN included): the one implementation both sides of the kernel boundary use (learning/dense.cpp for double,
// learning/kernels/sgemm.cpp for float). Each side instantiates it for its own operand types, so nothing
// compiled for one instruction set is shared.
#pragma once

namespace wts::learning {

template <typename A, typename B, typename C, typename Scalar>
inline void ScaleAddProduct(bool trans_a, bool trans_b, const A& a, const B& b, Scalar beta, C& c) {
  if (c.size() == 0) return;
  if (beta == Scalar(0)) {
    c.setZero();
  } else if (beta != Scalar(1)) {
    c *= beta;
  }
  if ((trans_a ? a.rows() : a.cols()) == 0) return;
  if (!trans_a && !trans_b) {
    c.noalias() += a * b;
  } else if (!trans_a) {
    c.noalias() += a * b.transpose();
  } else if (!trans_b) {
    c.noalias() += a.transpose() * b;
  } else {
    c.noalias() += a.transpose() * b.transpose();
  }
}

}  // namespace wts::learning
