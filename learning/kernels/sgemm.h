// The network's dense float products, built in their own shared library for the instruction set chosen by
// cmake/WtsArch.cmake (AVX-512 or AVX2 + FMA where the build machine has them); the rest of the project is
// built for the compiler's default target. Only plain pointers cross this boundary: the library's Eigen code
// (its own template instances, hidden inside it) never meets the project's, so the two may differ in
// instruction set and heap alignment without sharing an object. docs/learning.md "Performance notes".
#pragma once

extern "C" {
// C = beta C + op(A) op(B), all row-major with leading dimensions lda, ldb, ldc (elements between rows):
// op(A) is (m x k): A itself (trans_a == 0, A is m x k) or A^T (A is k x m); op(B) is (k x n) likewise.
// beta == 0 ignores C's old values (NaN included). The result does not depend on the arrays' alignment and
// the summation order is fixed by (m, n, k): the same call gives the same bits on any thread.
void wts_sgemm(int trans_a, int trans_b, int m, int n, int k, const float* A, int lda, const float* B,
               int ldb, float beta, float* C, int ldc);
// The -march flag the library was built with ("" for the compiler's default), for benchmark reports.
const char* wts_sgemm_target();
}
