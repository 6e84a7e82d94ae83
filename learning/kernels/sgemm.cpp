#include "learning/kernels/sgemm.h"

// Eigen's heap blocks made in here (GEMM packing beyond the stack limit) are freed in here, so they may use
// Eigen's own aligned scheme whatever the rest of the project uses: with a 64-byte packet target, plain
// malloc (EIGEN_MALLOC_ALREADY_ALIGNED=1, set project-wide by the sanitizer build) would give under-aligned
// blocks.
#undef EIGEN_MALLOC_ALREADY_ALIGNED
#define EIGEN_MALLOC_ALREADY_ALIGNED 0
#include <Eigen/Core>

#include "learning/kernels/add_product.h"

#ifndef WTS_SGEMM_TARGET
#define WTS_SGEMM_TARGET ""
#endif

namespace {
using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstView = Eigen::Map<const Matrix, Eigen::Unaligned, Eigen::OuterStride<>>;
using View = Eigen::Map<Matrix, Eigen::Unaligned, Eigen::OuterStride<>>;
}  // namespace

extern "C" __attribute__((visibility("default"))) void wts_sgemm(int trans_a, int trans_b, int m, int n,
                                                                 int k, const float* A, int lda,
                                                                 const float* B, int ldb, float beta,
                                                                 float* C, int ldc) {
  if (m <= 0 || n <= 0) return;
  View c(C, m, n, Eigen::OuterStride<>(ldc));
  if (k < 0) k = 0;
  const ConstView a(A, trans_a ? k : m, trans_a ? m : k, Eigen::OuterStride<>(lda));
  const ConstView b(B, trans_b ? n : k, trans_b ? k : n, Eigen::OuterStride<>(ldb));
  // Eigen's blocked product (GEMM), or its matrix-vector kernel when m or n is 1; both read unaligned
  // packets from these maps and keep their sums in an order set by the sizes only.
  wts::learning::ScaleAddProduct(trans_a != 0, trans_b != 0, a, b, beta, c);
}

extern "C" __attribute__((visibility("default"))) const char* wts_sgemm_target() {
  return WTS_SGEMM_TARGET;
}
