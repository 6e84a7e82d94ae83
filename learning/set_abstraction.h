// PointNet++ set abstraction (docs/network.md "SetAbstraction"): farthest point sampling from index 0, ball
// query (first K in index order with |p_j - c_i| < r, padded with the first found), shared MLP on
// [p_j - c_i, f_j], max pool. Gradients reach the MLP weights and the input features, not the positions.
#pragma once

#include <string>
#include <vector>

#include "learning/mlp.h"

namespace wts::learning {

// M indices of `pos` (N, 3) by farthest point sampling: start at 0, squared distances, ties to the lowest
// index. Requires 1 <= M <= N.
template <typename T>
void FarthestPointSampling(const MatrixN3<T>& pos, int M, IndexVector& out, std::vector<T>& scratch);

// For each centroid (M, 3): the first K indices j of pos (N, 3) with |p_j - c|^2 < r^2, padded by repeating
// the first found. (M, K). A centroid with no neighbour is an error (cannot happen when it is in pos).
template <typename T>
void BallQuery(const MatrixN3<T>& pos, const MatrixN3<T>& centroids, T radius, int K, IndexMatrix& out);

struct SetAbstractionParams {
  MlpParams mlp;     // (3 + C_in) -> ... -> C_out
  int feat_dim = 0;  // C_in, 0 = positions only
  int K = 0;
  double radius = 0;
};
// MLP names <prefix>.mlp.<i>.*; widths exclude the input (3 + feat_dim is prepended).
template <typename T>
SetAbstractionParams RegisterSetAbstraction(ParameterStore<T>& store, const std::string& prefix, int feat_dim,
                                            const std::vector<int>& widths, double radius, int K);

template <typename T>
struct SetAbstractionCache {
  IndexVector centroid_index;  // (M)
  MatrixN3<T> centroid_pos;    // (M, 3)
  IndexMatrix group;           // (M, K) neighbour indices
  MlpCache<T> mlp;             // input (M*K, 3 + C_in), row i*K + k = [p_j - c_i, f_j], j = group(i, k)
  IndexMatrix argmax;          // (M, C_out): which k won the max
  MatrixRM<T> out;             // (M, C_out)
  MatrixRM<T> d_hidden;        // (M*K, C_out) backward scratch
  MatrixRM<T> d_input;         // (M*K, 3 + C_in) backward scratch
  std::vector<T> fps_scratch;  // (N)
};

// pos (N, 3), feat (N, C_in) (ignored when feat_dim == 0), M centroids.
template <typename T>
void SetAbstractionForward(const T* params, const SetAbstractionParams& p, const MatrixN3<T>& pos,
                           const MatrixRM<T>* feat, int M, SetAbstractionCache<T>& cache);
// d_out (M, C_out) -> parameter gradients (accumulated), d_feat (N, C_in) ACCUMULATED when not nullptr.
// Max pool: d h_{i,argmax} = d out_i (one winner per channel).
template <typename T>
void SetAbstractionBackward(const T* params, const SetAbstractionParams& p, SetAbstractionCache<T>& cache,
                            const MatrixRM<T>& d_out, T* grads, MatrixRM<T>* d_feat);

}  // namespace wts::learning
