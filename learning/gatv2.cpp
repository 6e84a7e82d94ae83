#include "learning/gatv2.h"

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>

#include "core/error.h"
#include "learning/dense.h"

namespace wts::learning {

namespace {
constexpr double kNegativeSlope = 0.2;  // GATv2's LeakyReLU
constexpr double kSoftmaxEps = 1e-16;   // PyG softmax denominator guard

template <typename T>
using RowArray = Eigen::Map<const Eigen::Array<T, 1, Eigen::Dynamic>>;

// The (N_dst x N_src x C) edge loops: plain loops over contiguous rows that the compiler vectorises
// (-fopenmp-simd for the reductions), cloned for AVX2 with a run-time dispatch (learning/ is built for the
// compiler's default target, cmake/WtsArch.cmake; the default clone runs anywhere). Flags that already enable
// AVX2 compile them once.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__AVX2__)
#define WTS_EDGE_KERNEL __attribute__((target_clones("avx2", "default")))
#else
#define WTS_EDGE_KERNEL
#endif

// s[j] = sum_c att_c lrelu(a_c + B_jc), j < Ns;  a (C), B (Ns, C) row-major.
template <typename T>
WTS_EDGE_KERNEL void ScoreRow(const T* __restrict a, const T* __restrict B, const T* __restrict att, int C,
                              int Ns, T slope, T* __restrict s) {
  for (int j = 0; j < Ns; ++j) {
    const T* __restrict b = B + static_cast<std::ptrdiff_t>(j) * C;
    T acc = 0;
#pragma omp simd reduction(+ : acc)
    for (int c = 0; c < C; ++c) {
      const T z = a[c] + b[c];
      acc += att[c] * std::max(z, slope * z);  // lrelu, slope < 1
    }
    s[j] = acc;
  }
}

// For one destination row i: g_jc = ds_j att_c lrelu'(a_c + B_jc); dA_i += sum_j g_j, dB_j += g_j,
// d_att += sum_j ds_j lrelu(a + B_j) (when d_att != nullptr).
template <typename T>
WTS_EDGE_KERNEL void BackwardRow(const T* __restrict a, const T* __restrict B, const T* __restrict att,
                                 const T* __restrict ds, int C, int Ns, T slope, T* __restrict dA,
                                 T* __restrict dB, T* __restrict d_att) {
  for (int j = 0; j < Ns; ++j) {
    const T* __restrict b = B + static_cast<std::ptrdiff_t>(j) * C;
    T* __restrict db = dB + static_cast<std::ptrdiff_t>(j) * C;
    const T d = ds[j];
    if (d_att != nullptr) {
#pragma omp simd
      for (int c = 0; c < C; ++c) {
        const T z = a[c] + b[c];
        const T g = d * att[c] * (slope + (T(1) - slope) * static_cast<T>(z > T(0)));  // lrelu'
        dA[c] += g;
        db[c] += g;
        d_att[c] += d * std::max(z, slope * z);
      }
    } else {
#pragma omp simd
      for (int c = 0; c < C; ++c) {
        const T z = a[c] + b[c];
        const T g = d * att[c] * (slope + (T(1) - slope) * static_cast<T>(z > T(0)));
        dA[c] += g;
        db[c] += g;
      }
    }
  }
}
}  // namespace

template <typename T>
GatParams RegisterGat(ParameterStore<T>& store, const std::string& prefix, int c_src, int c_dst, int C,
                      bool position_messages) {
  GatParams p;
  p.c_src = c_src;
  p.c_dst = c_dst;
  p.C = C;
  p.lin_l_weight = store.AddMatrix(prefix + ".lin_l.weight", C, c_src, ParameterInit::kGlorot);
  p.lin_l_bias = store.AddVector(prefix + ".lin_l.bias", C, ParameterInit::kZeros);
  p.lin_r_weight = store.AddMatrix(prefix + ".lin_r.weight", C, c_dst, ParameterInit::kGlorot);
  p.lin_r_bias = store.AddVector(prefix + ".lin_r.bias", C, ParameterInit::kZeros);
  p.lin_edge_weight = store.AddMatrix(prefix + ".lin_edge.weight", C, 3, ParameterInit::kGlorot);
  p.att = store.AddVector(prefix + ".att", C, ParameterInit::kGlorot);
  p.bias = store.AddVector(prefix + ".bias", C, ParameterInit::kZeros);
  p.position_messages = position_messages;
  // zeros: at initialisation the network is the plain GATv2 and learns how much position to pass on
  if (position_messages)
    p.lin_msg_weight = store.AddMatrix(prefix + ".lin_msg.weight", C, 3, ParameterInit::kZeros);
  return p;
}

namespace {
template <typename T>
void CheckMessagePositions(const GatParams& p, const MatrixN3<T>* pos_src, const MatrixN3<T>* pos_dst,
                           Eigen::Index Ns, Eigen::Index Nd) {
  if (pos_src == nullptr || pos_dst == nullptr || pos_src->rows() != Ns || pos_dst->rows() != Nd) {
    throw InternalError("gatv2: position messages need the source and destination positions (" +
                        std::to_string(p.c_src) + " -> " + std::to_string(p.c_dst) + ")");
  }
}

// m = sum_j alpha_ij (pos_j - pos_i) for one destination row i.
template <typename T>
Eigen::Matrix<T, 3, 1> MessageOffset(const MatrixRM<T>& alpha, const MatrixN3<T>& pos_src,
                                     const MatrixN3<T>& pos_dst, Eigen::Index i, T* alpha_sum) {
  Eigen::Matrix<T, 3, 1> m = Eigen::Matrix<T, 3, 1>::Zero();
  T sum = 0;
  for (Eigen::Index j = 0; j < alpha.cols(); ++j) {
    const T a = alpha(i, j);
    m += a * pos_src.row(j).transpose();
    sum += a;
  }
  m -= sum * pos_dst.row(i).transpose();
  *alpha_sum = sum;
  return m;
}
}  // namespace

template <typename T>
void GatSourceForward(const T* P, const GatParams& p, const MatrixRM<T>& x, const MatrixN3<T>& pos,
                      MatrixRM<T>& XL, MatrixRM<T>& B) {
  const auto Wl = p.lin_l_weight.Of(P);     // (C, c_src)
  const auto We = p.lin_edge_weight.Of(P);  // (C, 3)
  XL.resize(x.rows(), p.C);
  Gemm<T>(false, true, x, Wl, T(0), XL);  // x Wl^T
  XL.rowwise() += p.lin_l_bias.Vec(P).transpose();
  B.resize(x.rows(), p.C);
  B = XL;
  B.noalias() += pos * We.transpose();
}

template <typename T>
void GatDestinationForward(const T* P, const GatParams& p, const MatrixRM<T>& x, const MatrixN3<T>& pos,
                           MatrixRM<T>& A) {
  const auto Wr = p.lin_r_weight.Of(P);
  const auto We = p.lin_edge_weight.Of(P);
  A.resize(x.rows(), p.C);
  Gemm<T>(false, true, x, Wr, T(0), A);  // x Wr^T
  A.rowwise() += p.lin_r_bias.Vec(P).transpose();
  A.noalias() -= pos * We.transpose();
}

template <typename T>
void GatAttentionForward(const T* P, const GatParams& p, const MatrixRM<T>& A, const MatrixRM<T>& B,
                         const MatrixRM<T>& XL, MatrixRM<T>& alpha, MatrixRM<T>& out,
                         const MatrixN3<T>* pos_src, const MatrixN3<T>* pos_dst) {
  const Eigen::Index Nd = A.rows(), Ns = B.rows(), C = p.C;
  const RowArray<T> att(p.att.Vec(P).data(), C);
  const T slope = static_cast<T>(kNegativeSlope);
  alpha.resize(Nd, Ns);
  for (Eigen::Index i = 0; i < Nd; ++i) {
    T* s = alpha.row(i).data();
    ScoreRow(A.row(i).data(), B.data(), att.data(), static_cast<int>(C), static_cast<int>(Ns), slope, s);
    T m = -std::numeric_limits<T>::infinity();
    for (Eigen::Index j = 0; j < Ns; ++j) m = std::max(m, s[j]);
    T sum = 0;
    for (Eigen::Index j = 0; j < Ns; ++j) {
      s[j] = std::exp(s[j] - m);
      sum += s[j];
    }
    const T inv = T(1) / (sum + static_cast<T>(kSoftmaxEps));
    for (Eigen::Index j = 0; j < Ns; ++j) s[j] *= inv;
  }
  Gemm<T>(false, false, alpha, XL, T(1), out);  // += (Nd, Ns) (Ns, C)
  out.rowwise() += p.bias.Vec(P).transpose();
  if (p.position_messages) {
    CheckMessagePositions(p, pos_src, pos_dst, Ns, Nd);
    const auto Wm = p.lin_msg_weight.Of(P);  // (C, 3)
    for (Eigen::Index i = 0; i < Nd; ++i) {
      T sum;
      const Eigen::Matrix<T, 3, 1> m = MessageOffset(alpha, *pos_src, *pos_dst, i, &sum);
      out.row(i).noalias() += m.transpose() * Wm.transpose();  // (1, 3) (3, C): in place, no temporary
    }
  }
}

template <typename T>
void GatAttentionBackward(const T* P, const GatParams& p, const MatrixRM<T>& A, const MatrixRM<T>& B,
                          const MatrixRM<T>& XL, const MatrixRM<T>& alpha, const MatrixRM<T>& d_out, T* G,
                          MatrixRM<T>& dA, MatrixRM<T>& dB, MatrixRM<T>& dXL, GatScratch<T>& sc,
                          const MatrixN3<T>* pos_src, const MatrixN3<T>* pos_dst, MatrixN3<T>* dpos_src,
                          MatrixN3<T>* dpos_dst) {
  const Eigen::Index Nd = A.rows(), Ns = B.rows(), C = p.C;
  const T slope = static_cast<T>(kNegativeSlope);
  const RowArray<T> att(p.att.Vec(P).data(), C);
  if (G != nullptr) p.bias.Vec(G) += d_out.colwise().sum().transpose();
  dXL.resize(Ns, C);
  Gemm<T>(true, false, alpha, d_out, T(0), dXL);  // (Ns, Nd) (Nd, C)
  sc.d_alpha.resize(Nd, Ns);
  Gemm<T>(false, true, d_out, XL, T(0), sc.d_alpha);  // (Nd, C) (C, Ns)
  if (p.position_messages) {
    CheckMessagePositions(p, pos_src, pos_dst, Ns, Nd);
    const auto Wm = p.lin_msg_weight.Of(P);  // (C, 3)
    for (Eigen::Index i = 0; i < Nd; ++i) {
      T sum;
      const Eigen::Matrix<T, 3, 1> m = MessageOffset(alpha, *pos_src, *pos_dst, i, &sum);
      const Eigen::Matrix<T, 3, 1> dm = Wm.transpose() * d_out.row(i).transpose();
      if (G != nullptr) p.lin_msg_weight.Of(G).noalias() += d_out.row(i).transpose() * m.transpose();
      const Eigen::Matrix<T, 1, 3> pi = pos_dst->row(i);
      for (Eigen::Index j = 0; j < Ns; ++j) sc.d_alpha(i, j) += (pos_src->row(j) - pi).dot(dm.transpose());
      if (dpos_src != nullptr) dpos_src->noalias() += alpha.row(i).transpose() * dm.transpose();
      if (dpos_dst != nullptr) dpos_dst->row(i) -= sum * dm.transpose();
    }
  }
  // softmax backward, in place: d_alpha -> d s
  for (Eigen::Index i = 0; i < Nd; ++i) {
    auto da = sc.d_alpha.row(i);
    const T dot = da.dot(alpha.row(i));
    da = (alpha.row(i).array() * (da.array() - dot)).matrix();
  }
  dA.setZero(Nd, C);
  dB.setZero(Ns, C);
  const bool want_att = G != nullptr;
  if (want_att) sc.d_att.setZero(C);
  for (Eigen::Index i = 0; i < Nd; ++i) {
    BackwardRow(A.row(i).data(), B.data(), att.data(), sc.d_alpha.row(i).data(), static_cast<int>(C),
                static_cast<int>(Ns), slope, dA.row(i).data(), dB.data(),
                want_att ? sc.d_att.data() : nullptr);
  }
  if (want_att) p.att.Vec(G) += sc.d_att;
}

template <typename T>
void GatSourceBackward(const T* P, const GatParams& p, const MatrixRM<T>& x, const MatrixN3<T>& pos,
                       const MatrixRM<T>& dXL, const MatrixRM<T>& dB, T* G, MatrixRM<T>* dx,
                       MatrixN3<T>* dpos, GatScratch<T>& sc) {
  sc.tmp.resize(dXL.rows(), dXL.cols());
  sc.tmp = dXL + dB;  // d XL_total (Ns, C): B = XL + pos W_e^T
  if (G != nullptr) {
    Gemm<T>(true, false, sc.tmp, x, T(1), p.lin_l_weight.Of(G));  // += tmp^T x
    p.lin_l_bias.Vec(G) += sc.tmp.colwise().sum().transpose();
    p.lin_edge_weight.Of(G).noalias() += dB.transpose() * pos;
  }
  if (dx != nullptr) Gemm<T>(false, false, sc.tmp, p.lin_l_weight.Of(P), T(1), *dx);
  if (dpos != nullptr) dpos->noalias() += dB * p.lin_edge_weight.Of(P);
}

template <typename T>
void GatDestinationBackward(const T* P, const GatParams& p, const MatrixRM<T>& x, const MatrixN3<T>& pos,
                            const MatrixRM<T>& dA, T* G, MatrixRM<T>* dx, MatrixN3<T>* dpos) {
  if (G != nullptr) {
    Gemm<T>(true, false, dA, x, T(1), p.lin_r_weight.Of(G));  // += dA^T x
    p.lin_r_bias.Vec(G) += dA.colwise().sum().transpose();
    p.lin_edge_weight.Of(G).noalias() -= dA.transpose() * pos;
  }
  if (dx != nullptr) Gemm<T>(false, false, dA, p.lin_r_weight.Of(P), T(1), *dx);
  if (dpos != nullptr) dpos->noalias() -= dA * p.lin_edge_weight.Of(P);
}

template <typename T>
HeteroGatParams RegisterHeteroGat(ParameterStore<T>& store, const std::string& prefix,
                                  const std::array<int, kNumNodeTypes>& in_dims, int C,
                                  bool position_messages) {
  HeteroGatParams p;
  p.C = C;
  for (int s = 0; s < kNumNodeTypes; ++s) {
    for (int d = 0; d < kNumNodeTypes; ++d) {
      const std::string name = prefix + "." + kNodeTypeNames[s] + "__" + kNodeTypeNames[d];
      p.rel[s][d] = RegisterGat(store, name, in_dims[s], in_dims[d], C, position_messages);
    }
  }
  return p;
}

template <typename T>
void HeteroGatForward(const T* P, const HeteroGatParams& p, const HeteroGraphInput<T>& in,
                      HeteroGatCache<T>& c) {
  for (int d = 0; d < kNumNodeTypes; ++d) c.out[d].setZero(in.x[d]->rows(), p.C);
  for (int s = 0; s < kNumNodeTypes; ++s) {
    if (in.x[s]->rows() == 0) continue;
    for (int d = 0; d < kNumNodeTypes; ++d) {
      if (in.x[d]->rows() == 0) continue;
      GatRelationCache<T>& r = c.rel[s][d];
      const GatParams& g = p.rel[s][d];
      GatSourceForward(P, g, *in.x[s], *in.pos[s], r.XL, r.B);
      GatDestinationForward(P, g, *in.x[d], *in.pos[d], r.A);
      GatAttentionForward(P, g, r.A, r.B, r.XL, r.alpha, c.out[d], in.pos[s], in.pos[d]);
    }
  }
}

template <typename T>
void HeteroGatBackward(const T* P, const HeteroGatParams& p, const HeteroGraphInput<T>& in,
                       HeteroGatCache<T>& c, const std::array<MatrixRM<T>, kNumNodeTypes>& d_out, T* G,
                       const std::array<MatrixRM<T>*, kNumNodeTypes>& dx,
                       const std::array<MatrixN3<T>*, kNumNodeTypes>& dpos) {
  for (int s = 0; s < kNumNodeTypes; ++s) {
    if (in.x[s]->rows() == 0) continue;
    for (int d = 0; d < kNumNodeTypes; ++d) {
      if (in.x[d]->rows() == 0) continue;
      GatRelationCache<T>& r = c.rel[s][d];
      const GatParams& g = p.rel[s][d];
      GatAttentionBackward(P, g, r.A, r.B, r.XL, r.alpha, d_out[d], G, r.dA, r.dB, r.dXL, r.scratch,
                           in.pos[s], in.pos[d], dpos[s], dpos[d]);
      GatSourceBackward(P, g, *in.x[s], *in.pos[s], r.dXL, r.dB, G, dx[s], dpos[s], r.scratch);
      GatDestinationBackward(P, g, *in.x[d], *in.pos[d], r.dA, G, dx[d], dpos[d]);
    }
  }
}

#define WTS_INSTANTIATE(T)                                                                                   \
  template GatParams RegisterGat<T>(ParameterStore<T>&, const std::string&, int, int, int, bool);            \
  template void GatSourceForward<T>(const T*, const GatParams&, const MatrixRM<T>&, const MatrixN3<T>&,      \
                                    MatrixRM<T>&, MatrixRM<T>&);                                             \
  template void GatDestinationForward<T>(const T*, const GatParams&, const MatrixRM<T>&, const MatrixN3<T>&, \
                                         MatrixRM<T>&);                                                      \
  template void GatAttentionForward<T>(const T*, const GatParams&, const MatrixRM<T>&, const MatrixRM<T>&,   \
                                       const MatrixRM<T>&, MatrixRM<T>&, MatrixRM<T>&, const MatrixN3<T>*,   \
                                       const MatrixN3<T>*);                                                  \
  template void GatAttentionBackward<T>(const T*, const GatParams&, const MatrixRM<T>&, const MatrixRM<T>&,  \
                                        const MatrixRM<T>&, const MatrixRM<T>&, const MatrixRM<T>&, T*,      \
                                        MatrixRM<T>&, MatrixRM<T>&, MatrixRM<T>&, GatScratch<T>&,            \
                                        const MatrixN3<T>*, const MatrixN3<T>*, MatrixN3<T>*, MatrixN3<T>*); \
  template void GatSourceBackward<T>(const T*, const GatParams&, const MatrixRM<T>&, const MatrixN3<T>&,     \
                                     const MatrixRM<T>&, const MatrixRM<T>&, T*, MatrixRM<T>*, MatrixN3<T>*, \
                                     GatScratch<T>&);                                                        \
  template void GatDestinationBackward<T>(const T*, const GatParams&, const MatrixRM<T>&,                    \
                                          const MatrixN3<T>&, const MatrixRM<T>&, T*, MatrixRM<T>*,          \
                                          MatrixN3<T>*);                                                     \
  template HeteroGatParams RegisterHeteroGat<T>(ParameterStore<T>&, const std::string&,                      \
                                                const std::array<int, kNumNodeTypes>&, int, bool);           \
  template void HeteroGatForward<T>(const T*, const HeteroGatParams&, const HeteroGraphInput<T>&,            \
                                    HeteroGatCache<T>&);                                                     \
  template void HeteroGatBackward<T>(const T*, const HeteroGatParams&, const HeteroGraphInput<T>&,           \
                                     HeteroGatCache<T>&, const std::array<MatrixRM<T>, kNumNodeTypes>&, T*,  \
                                     const std::array<MatrixRM<T>*, kNumNodeTypes>&,                         \
                                     const std::array<MatrixN3<T>*, kNumNodeTypes>&);
WTS_INSTANTIATE(float)
WTS_INSTANTIATE(double)
#undef WTS_INSTANTIATE

}  // namespace wts::learning
