// C = beta C + op(A) op(B) for the network's hot products (linear maps of the set abstractions, GATv2 and
// their backward passes). float goes to the kernel library (learning/kernels/sgemm.h: built for the
// machine's instruction set); double (gradient checks, tests) stays on Eigen here.
#pragma once

#include "learning/tensor.h"

namespace wts::learning {

// op(A) = A or A^T (trans_a), op(B) likewise; C must already have its size (rows of op(A), cols of op(B)).
// beta == 0 overwrites C. Throws InternalError when the sizes do not match (a programming error).
template <typename T>
void Gemm(bool trans_a, bool trans_b, const Eigen::Ref<const MatrixRM<T>>& A,
          const Eigen::Ref<const MatrixRM<T>>& B, T beta, Eigen::Ref<MatrixRM<T>> C);

}  // namespace wts::learning
