#include "learning/dense.h"

#include <string>

#include "core/error.h"
#include "learning/kernels/add_product.h"
#include "learning/kernels/sgemm.h"

namespace wts::learning {
namespace {
void CheckSizes(bool trans_a, bool trans_b, Eigen::Index ar, Eigen::Index ac, Eigen::Index br,
                Eigen::Index bc, Eigen::Index cr, Eigen::Index cc) {
  const Eigen::Index m = trans_a ? ac : ar, ka = trans_a ? ar : ac;
  const Eigen::Index kb = trans_b ? bc : br, n = trans_b ? br : bc;
  if (m != cr || n != cc || ka != kb)
    throw InternalError("Gemm: op(A) " + std::to_string(m) + "x" + std::to_string(ka) + ", op(B) " +
                        std::to_string(kb) + "x" + std::to_string(n) + ", C " + std::to_string(cr) + "x" +
                        std::to_string(cc));
}
}  // namespace

template <>
void Gemm<float>(bool trans_a, bool trans_b, const Eigen::Ref<const MatrixRM<float>>& A,
                 const Eigen::Ref<const MatrixRM<float>>& B, float beta, Eigen::Ref<MatrixRM<float>> C) {
  CheckSizes(trans_a, trans_b, A.rows(), A.cols(), B.rows(), B.cols(), C.rows(), C.cols());
  const int k = static_cast<int>(trans_a ? A.rows() : A.cols());
  wts_sgemm(trans_a ? 1 : 0, trans_b ? 1 : 0, static_cast<int>(C.rows()), static_cast<int>(C.cols()), k,
            A.data(), static_cast<int>(A.outerStride()), B.data(), static_cast<int>(B.outerStride()), beta,
            C.data(), static_cast<int>(C.outerStride()));
}

template <>
void Gemm<double>(bool trans_a, bool trans_b, const Eigen::Ref<const MatrixRM<double>>& A,
                  const Eigen::Ref<const MatrixRM<double>>& B, double beta, Eigen::Ref<MatrixRM<double>> C) {
  CheckSizes(trans_a, trans_b, A.rows(), A.cols(), B.rows(), B.cols(), C.rows(), C.cols());
  ScaleAddProduct(trans_a, trans_b, A, B, beta, C);
}

}  // namespace wts::learning
