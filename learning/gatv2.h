// GATv2 (one head, edge features e_ij = pos_j - pos_i, bipartite, no self loops added) and HeteroGATv2
// (to_hetero over target/obstacle/robot, 9 fully connected relations), docs/network.md "GATv2".
//
// One relation src -> dst is split into three stages so that a caller can cache the parts that do not
// change (the graph model caches everything that does not depend on the robot):
//   source side       XL = x_s W_l^T + b_l (Ns, C),   B = XL + pos_s W_e^T (Ns, C)
//   destination side  A = x_d W_r^T + b_r - pos_d W_e^T (Nd, C)
//   attention         z_ij = A_i + B_j = xR_i + xL_j + W_e (pos_j - pos_i)          (Nd, Ns, C)
//                     s_ij = att . LeakyReLU_0.2(z_ij),  alpha = softmax_j(s) (max-subtracted, + 1e-16)
//                     out_i += sum_j alpha_ij XL_j + bias
// With position messages (NetworkSizes::position_messages; not in PyG's GATv2Conv, whose edge features only
// steer the attention), each message also carries the edge's relative position:
//                     out_i += sum_j alpha_ij W_m (pos_j - pos_i)        (W_m = lin_msg.weight, (C, 3))
// so that a destination learns how far its attended sources are, not only which ones it attends to
// (docs/network.md "Position messages").
#pragma once

#include <array>
#include <string>

#include "learning/mlp.h"

namespace wts::learning {

inline constexpr int kNumNodeTypes = 3;  // target, obstacle, robot (this order everywhere)
inline constexpr std::array<const char*, kNumNodeTypes> kNodeTypeNames = {"target", "obstacle", "robot"};

struct GatParams {
  TensorRef lin_l_weight;     // (C, c_src)
  TensorRef lin_l_bias;       // (C)
  TensorRef lin_r_weight;     // (C, c_dst)
  TensorRef lin_r_bias;       // (C)
  TensorRef lin_edge_weight;  // (C, 3)
  TensorRef att;              // (C)
  TensorRef bias;             // (C)
  TensorRef lin_msg_weight;   // (C, 3), registered only with position messages
  int c_src = 0, c_dst = 0, C = 0;
  bool position_messages = false;
};
template <typename T>
GatParams RegisterGat(ParameterStore<T>& store, const std::string& prefix, int c_src, int c_dst, int C,
                      bool position_messages = false);

// x (Ns, c_src), pos (Ns, 3) -> XL, B (Ns, C).
template <typename T>
void GatSourceForward(const T* params, const GatParams& p, const MatrixRM<T>& x, const MatrixN3<T>& pos,
                      MatrixRM<T>& XL, MatrixRM<T>& B);
// x (Nd, c_dst), pos (Nd, 3) -> A (Nd, C).
template <typename T>
void GatDestinationForward(const T* params, const GatParams& p, const MatrixRM<T>& x, const MatrixN3<T>& pos,
                           MatrixRM<T>& A);
// alpha (Nd, Ns) written; out (Nd, C) += alpha XL + bias (+ the position messages, which need pos_src (Ns, 3)
// and pos_dst (Nd, 3); without position messages both may be nullptr).
template <typename T>
void GatAttentionForward(const T* params, const GatParams& p, const MatrixRM<T>& A, const MatrixRM<T>& B,
                         const MatrixRM<T>& XL, MatrixRM<T>& alpha, MatrixRM<T>& out,
                         const MatrixN3<T>* pos_src = nullptr, const MatrixN3<T>* pos_dst = nullptr);

template <typename T>
struct GatScratch {
  MatrixRM<T> d_alpha;                        // (Nd, Ns)
  MatrixRM<T> tmp;                            // (N, C)
  Eigen::Matrix<T, Eigen::Dynamic, 1> d_att;  // (C)
};
// d_out (Nd, C) -> dA (Nd, C), dB (Ns, C), dXL (Ns, C) ASSIGNED (dXL = the message path only); att and
// bias gradients accumulated into grads when not nullptr. Rules:
//   d alpha = d_out XL^T;  d XL = alpha^T d_out;  d s_ij = alpha_ij (d alpha_ij - sum_k alpha_ik d alpha_ik)
//   (the max is a constant, as in PyG's softmax);  d z_ijc = d s_ij att_c lrelu'(z_ijc);
//   dA_i = sum_j d z_ij,  dB_j = sum_i d z_ij,  d att += sum_ij d s_ij lrelu(z_ij),  d bias += sum_i d out_i.
// Position messages, with m_i = sum_j alpha_ij (pos_j - pos_i) and dm_i = W_m^T d out_i: d W_m += d out_i
// m_i^T, d alpha_ij += dm_i . (pos_j - pos_i), and d pos_src_j += alpha_ij dm_i, d pos_dst_i -= (sum_j
// alpha_ij) dm_i ACCUMULATED into dpos_src / dpos_dst where not nullptr (the attention path's position
// gradients go through dA and dB as before).
template <typename T>
void GatAttentionBackward(const T* params, const GatParams& p, const MatrixRM<T>& A, const MatrixRM<T>& B,
                          const MatrixRM<T>& XL, const MatrixRM<T>& alpha, const MatrixRM<T>& d_out, T* grads,
                          MatrixRM<T>& dA, MatrixRM<T>& dB, MatrixRM<T>& dXL, GatScratch<T>& scratch,
                          const MatrixN3<T>* pos_src = nullptr, const MatrixN3<T>* pos_dst = nullptr,
                          MatrixN3<T>* dpos_src = nullptr, MatrixN3<T>* dpos_dst = nullptr);
// Source side backward: d XL_total = dXL + dB; dW_l += d XL_total^T x, db_l += sum; dW_e += dB^T pos;
// dx += d XL_total W_l, dpos += dB W_e (ACCUMULATED; each nullptr = not needed).
template <typename T>
void GatSourceBackward(const T* params, const GatParams& p, const MatrixRM<T>& x, const MatrixN3<T>& pos,
                       const MatrixRM<T>& dXL, const MatrixRM<T>& dB, T* grads, MatrixRM<T>* dx,
                       MatrixN3<T>* dpos, GatScratch<T>& scratch);
// Destination side backward: dW_r += dA^T x, db_r += sum dA, dW_e -= dA^T pos; dx += dA W_r, dpos -= dA W_e.
template <typename T>
void GatDestinationBackward(const T* params, const GatParams& p, const MatrixRM<T>& x, const MatrixN3<T>& pos,
                            const MatrixRM<T>& dA, T* grads, MatrixRM<T>* dx, MatrixN3<T>* dpos);

// ---- HeteroGATv2 (to_hetero): rel[s][d] is the GATv2 of relation s -> d, prefix <layer>.<s>__<d> -------
struct HeteroGatParams {
  std::array<std::array<GatParams, kNumNodeTypes>, kNumNodeTypes> rel;
  int C = 0;
};
template <typename T>
HeteroGatParams RegisterHeteroGat(ParameterStore<T>& store, const std::string& prefix,
                                  const std::array<int, kNumNodeTypes>& in_dims, int C,
                                  bool position_messages = false);

template <typename T>
struct GatRelationCache {
  MatrixRM<T> XL, B, A, alpha;  // (Ns, C), (Ns, C), (Nd, C), (Nd, Ns)
  MatrixRM<T> dXL, dB, dA;      // backward
  GatScratch<T> scratch;        // per relation, so that its shapes never change between calls
};

template <typename T>
struct HeteroGatCache {
  std::array<std::array<GatRelationCache<T>, kNumNodeTypes>, kNumNodeTypes> rel;
  std::array<MatrixRM<T>, kNumNodeTypes> out;  // (N_t, C); empty for a type without nodes
};

template <typename T>
struct HeteroGraphInput {
  std::array<const MatrixRM<T>*, kNumNodeTypes> x{};    // (N_t, c_t) node features
  std::array<const MatrixN3<T>*, kNumNodeTypes> pos{};  // (N_t, 3) node positions
};

// out_d = sum over s (with N_s > 0, N_d > 0) of GATv2_{s->d}(x_s, x_d) (biases sum).
template <typename T>
void HeteroGatForward(const T* params, const HeteroGatParams& p, const HeteroGraphInput<T>& in,
                      HeteroGatCache<T>& cache);
// d_out[t] (N_t, C) -> parameter gradients (accumulated), dx[t], dpos[t] ACCUMULATED where not nullptr.
template <typename T>
void HeteroGatBackward(const T* params, const HeteroGatParams& p, const HeteroGraphInput<T>& in,
                       HeteroGatCache<T>& cache, const std::array<MatrixRM<T>, kNumNodeTypes>& d_out,
                       T* grads, const std::array<MatrixRM<T>*, kNumNodeTypes>& dx,
                       const std::array<MatrixN3<T>*, kNumNodeTypes>& dpos);

}  // namespace wts::learning
