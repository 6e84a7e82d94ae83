// Gemm (learning/dense.h): float through the kernel library, double through Eigen, against a plain triple
// loop; beta; results independent of where the arrays sit in memory; size errors.
#include "learning/dense.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/error.h"
#include "learning/kernels/sgemm.h"

namespace wts::learning {
namespace {

template <typename T>
MatrixRM<T> Random(int rows, int cols, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  MatrixRM<T> m(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) m(i, j) = static_cast<T>(u(rng));
  return m;
}

// op(A) op(B) in long double, element by element.
template <typename T>
MatrixRM<double> Reference(bool ta, bool tb, const MatrixRM<T>& A, const MatrixRM<T>& B) {
  const int m = static_cast<int>(ta ? A.cols() : A.rows()), k = static_cast<int>(ta ? A.rows() : A.cols());
  const int n = static_cast<int>(tb ? B.rows() : B.cols());
  MatrixRM<double> C(m, n);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) {
      long double s = 0;
      for (int l = 0; l < k; ++l)
        s += static_cast<long double>(ta ? A(l, i) : A(i, l)) * (tb ? B(j, l) : B(l, j));
      C(i, j) = static_cast<double>(s);
    }
  return C;
}

template <typename T>
void CheckAllForms(double tol) {
  std::mt19937 rng(7);
  const int shapes[][3] = {{1, 1, 1},  {1, 256, 256}, {8, 256, 256}, {19, 256, 35}, {64, 3, 256},
                           {7, 13, 1}, {33, 1, 17},   {5, 64, 0},    {0, 4, 3}};
  for (const auto& s : shapes) {
    const int m = s[0], n = s[1], k = s[2];
    for (int form = 0; form < 4; ++form) {
      const bool ta = form & 1, tb = form & 2;
      const MatrixRM<T> A = ta ? Random<T>(k, m, rng) : Random<T>(m, k, rng);
      const MatrixRM<T> B = tb ? Random<T>(n, k, rng) : Random<T>(k, n, rng);
      const MatrixRM<T> C0 = Random<T>(m, n, rng);
      const MatrixRM<double> ref = Reference<T>(ta, tb, A, B);
      MatrixRM<T> C = C0;
      Gemm<T>(ta, tb, A, B, T(1), C);  // accumulate
      MatrixRM<T> D(m, n);
      D.setConstant(std::numeric_limits<T>::quiet_NaN());
      Gemm<T>(ta, tb, A, B, T(0), D);  // overwrite, NaN ignored
      MatrixRM<T> E = C0;
      Gemm<T>(ta, tb, A, B, T(0.5), E);
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < n; ++j) {
          const double scale = 1.0 + std::sqrt(static_cast<double>(k));
          EXPECT_NEAR(C(i, j), C0(i, j) + ref(i, j), tol * scale)
              << m << "x" << n << "x" << k << " form " << form;
          EXPECT_NEAR(D(i, j), ref(i, j), tol * scale) << m << "x" << n << "x" << k << " form " << form;
          EXPECT_NEAR(E(i, j), 0.5 * C0(i, j) + ref(i, j), tol * scale) << m << "x" << n << "x" << k;
        }
    }
  }
}

TEST(Gemm, FloatMatchesAPlainLoopInEveryForm) {
  CheckAllForms<float>(2e-6);
}
TEST(Gemm, DoubleMatchesAPlainLoopInEveryForm) {
  CheckAllForms<double>(1e-14);
}

TEST(Gemm, RowsWithPaddingAreViewsNotCopies) {
  // A block of a wider matrix (outer stride > cols) as A, B and C.
  std::mt19937 rng(3);
  const MatrixRM<float> big_a = Random<float>(10, 40, rng), big_b = Random<float>(40, 50, rng);
  MatrixRM<float> big_c = MatrixRM<float>::Zero(12, 60);
  Gemm<float>(false, false, big_a.block(1, 2, 6, 30), big_b.block(3, 4, 30, 20), 0.0f,
              big_c.block(2, 5, 6, 20));
  const MatrixRM<float> a = big_a.block(1, 2, 6, 30), b = big_b.block(3, 4, 30, 20);
  const MatrixRM<double> ref = Reference<float>(false, false, a, b);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 20; ++j) EXPECT_NEAR(big_c(2 + i, 5 + j), ref(i, j), 1e-5);
  EXPECT_EQ(big_c.block(0, 0, 2, 60).cwiseAbs().maxCoeff(), 0.0f);  // nothing outside the block written
  EXPECT_EQ(big_c.block(2, 0, 6, 5).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_EQ(big_c.block(2, 25, 6, 35).cwiseAbs().maxCoeff(), 0.0f);
}

// The same operands at every float offset within 64 bytes give the same bits: training is deterministic
// whatever buffers each thread's workspace happens to get.
TEST(Gemm, ResultDoesNotDependOnAlignment) {
  std::mt19937 rng(11);
  const int shapes[][3] = {{1, 256, 256}, {8, 256, 256}, {19, 256, 256}, {64, 128, 3}, {33, 1, 256}};
  for (const auto& s : shapes) {
    const int m = s[0], n = s[1], k = s[2];
    for (int form = 0; form < 4; ++form) {
      const bool ta = form & 1, tb = form & 2;
      const MatrixRM<float> A = ta ? Random<float>(k, m, rng) : Random<float>(m, k, rng);
      const MatrixRM<float> B = tb ? Random<float>(n, k, rng) : Random<float>(k, n, rng);
      std::vector<float> first;
      for (int offset = 0; offset < 16; ++offset) {
        std::vector<float> a(A.size() + 16), b(B.size() + 16), c(static_cast<size_t>(m) * n + 16, 0.0f);
        std::copy(A.data(), A.data() + A.size(), a.begin() + offset);
        std::copy(B.data(), B.data() + B.size(), b.begin() + (15 - offset));
        wts_sgemm(ta, tb, m, n, k, a.data() + offset, static_cast<int>(A.cols()), b.data() + (15 - offset),
                  static_cast<int>(B.cols()), 0.0f, c.data() + (offset * 7) % 16, n);
        std::vector<float> got(c.begin() + (offset * 7) % 16, c.begin() + (offset * 7) % 16 + m * n);
        if (offset == 0) {
          first = got;
        } else {
          EXPECT_EQ(got, first) << m << "x" << n << "x" << k << " form " << form << " offset " << offset;
        }
      }
    }
  }
}

TEST(Gemm, MismatchedSizesThrow) {
  MatrixRM<float> A(3, 4), B(5, 6), C(3, 6);
  A.setZero();
  B.setZero();
  EXPECT_THROW(Gemm<float>(false, false, A, B, 0.0f, C), wts::InternalError);  // k 4 vs 5
  MatrixRM<double> Ad(3, 5), Bd(5, 6), Cd(3, 7);
  Ad.setZero();
  Bd.setZero();
  EXPECT_THROW(Gemm<double>(false, false, Ad, Bd, 0.0, Cd), wts::InternalError);  // n 6 vs 7
}

}  // namespace
}  // namespace wts::learning
