#include "learning/set_abstraction.h"

#include <limits>

#include "core/error.h"

namespace wts::learning {

template <typename T>
void FarthestPointSampling(const MatrixN3<T>& pos, int M, IndexVector& out, std::vector<T>& d) {
  const int N = static_cast<int>(pos.rows());
  if (M < 1 || M > N) {
    throw InternalError("farthest point sampling: M = " + std::to_string(M) +
                        " with N = " + std::to_string(N) + " points");
  }
  out.resize(M);
  d.assign(N, std::numeric_limits<T>::infinity());  // min squared distance to the chosen set
  int last = 0;
  out[0] = 0;
  for (int m = 1; m < M; ++m) {
    const T lx = pos(last, 0), ly = pos(last, 1), lz = pos(last, 2);
    int best = 0;
    T best_d = -1;
    for (int k = 0; k < N; ++k) {
      const T dx = pos(k, 0) - lx, dy = pos(k, 1) - ly, dz = pos(k, 2) - lz;
      const T dk = dx * dx + dy * dy + dz * dz;
      if (dk < d[k]) d[k] = dk;
      if (d[k] > best_d) {  // strict: ties go to the lowest index
        best_d = d[k];
        best = k;
      }
    }
    out[m] = best;
    last = best;
  }
}

template <typename T>
void BallQuery(const MatrixN3<T>& pos, const MatrixN3<T>& centroids, T radius, int K, IndexMatrix& out) {
  const int N = static_cast<int>(pos.rows());
  const int M = static_cast<int>(centroids.rows());
  const T r2 = radius * radius;
  out.resize(M, K);
  for (int i = 0; i < M; ++i) {
    const T cx = centroids(i, 0), cy = centroids(i, 1), cz = centroids(i, 2);
    int found = 0;
    for (int j = 0; j < N && found < K; ++j) {
      const T dx = pos(j, 0) - cx, dy = pos(j, 1) - cy, dz = pos(j, 2) - cz;
      if (dx * dx + dy * dy + dz * dz < r2) out(i, found++) = j;
    }
    if (found == 0) throw InternalError("ball query: centroid " + std::to_string(i) + " has no neighbour");
    for (int k = found; k < K; ++k) out(i, k) = out(i, 0);
  }
}

template <typename T>
SetAbstractionParams RegisterSetAbstraction(ParameterStore<T>& store, const std::string& prefix, int feat_dim,
                                            const std::vector<int>& widths, double radius, int K) {
  SetAbstractionParams p;
  std::vector<int> w;
  w.push_back(3 + feat_dim);
  w.insert(w.end(), widths.begin(), widths.end());
  p.mlp = RegisterMlp(store, prefix + ".mlp", w);
  p.feat_dim = feat_dim;
  p.K = K;
  p.radius = radius;
  return p;
}

template <typename T>
void SetAbstractionForward(const T* params, const SetAbstractionParams& p, const MatrixN3<T>& pos,
                           const MatrixRM<T>* feat, int M, SetAbstractionCache<T>& c) {
  const int K = p.K;
  const int cin = p.feat_dim;
  if (cin > 0 && (feat == nullptr || feat->rows() != pos.rows() || feat->cols() != cin)) {
    throw InternalError("set abstraction: features must be (" + std::to_string(pos.rows()) + ", " +
                        std::to_string(cin) + ")");
  }
  FarthestPointSampling(pos, M, c.centroid_index, c.fps_scratch);
  c.centroid_pos.resize(M, 3);
  for (int i = 0; i < M; ++i) c.centroid_pos.row(i) = pos.row(c.centroid_index[i]);
  BallQuery(pos, c.centroid_pos, static_cast<T>(p.radius), K, c.group);

  MatrixRM<T>& X = c.mlp.input;  // (M*K, 3 + C_in)
  X.resize(static_cast<Eigen::Index>(M) * K, 3 + cin);
  for (int i = 0; i < M; ++i) {
    for (int k = 0; k < K; ++k) {
      const int j = c.group(i, k);
      const Eigen::Index row = static_cast<Eigen::Index>(i) * K + k;
      X.template block<1, 3>(row, 0) = pos.row(j) - c.centroid_pos.row(i);
      if (cin > 0) X.block(row, 3, 1, cin) = feat->row(j);
    }
  }
  MlpForward(params, p.mlp, c.mlp);
  const MatrixRM<T>& H = c.mlp.output();  // (M*K, C_out)
  const int cout = p.mlp.out();
  c.out.resize(M, cout);
  c.argmax.resize(M, cout);
  for (int i = 0; i < M; ++i) {
    const Eigen::Index base = static_cast<Eigen::Index>(i) * K;
    T* o = &c.out(i, 0);
    int* a = &c.argmax(i, 0);
    const T* h0 = &H(base, 0);
    for (int ch = 0; ch < cout; ++ch) {
      o[ch] = h0[ch];
      a[ch] = 0;
    }
    for (int k = 1; k < K; ++k) {
      const T* h = &H(base + k, 0);
      for (int ch = 0; ch < cout; ++ch) {
        if (h[ch] > o[ch]) {
          o[ch] = h[ch];
          a[ch] = k;
        }
      }
    }
  }
}

template <typename T>
void SetAbstractionBackward(const T* params, const SetAbstractionParams& p, SetAbstractionCache<T>& c,
                            const MatrixRM<T>& d_out, T* grads, MatrixRM<T>* d_feat) {
  const int M = static_cast<int>(c.out.rows());
  const int K = p.K;
  const int cout = p.mlp.out();
  const int cin = p.feat_dim;
  c.d_hidden.setZero(static_cast<Eigen::Index>(M) * K, cout);
  for (int i = 0; i < M; ++i) {
    for (int ch = 0; ch < cout; ++ch) {
      c.d_hidden(static_cast<Eigen::Index>(i) * K + c.argmax(i, ch), ch) += d_out(i, ch);
    }
  }
  const bool need_input = d_feat != nullptr && cin > 0;
  MlpBackward(params, p.mlp, c.mlp, c.d_hidden, grads, need_input ? &c.d_input : nullptr);
  if (!need_input) return;
  // x_row = [p_j - c_i, f_j] -> d f_j += d x_row[3:]
  for (int i = 0; i < M; ++i) {
    for (int k = 0; k < K; ++k) {
      const Eigen::Index row = static_cast<Eigen::Index>(i) * K + k;
      d_feat->row(c.group(i, k)) += c.d_input.block(row, 3, 1, cin);
    }
  }
}

#define WTS_INSTANTIATE(T)                                                                                \
  template void FarthestPointSampling<T>(const MatrixN3<T>&, int, IndexVector&, std::vector<T>&);         \
  template void BallQuery<T>(const MatrixN3<T>&, const MatrixN3<T>&, T, int, IndexMatrix&);               \
  template SetAbstractionParams RegisterSetAbstraction<T>(ParameterStore<T>&, const std::string&, int,    \
                                                          const std::vector<int>&, double, int);          \
  template void SetAbstractionForward<T>(const T*, const SetAbstractionParams&, const MatrixN3<T>&,       \
                                         const MatrixRM<T>*, int, SetAbstractionCache<T>&);               \
  template void SetAbstractionBackward<T>(const T*, const SetAbstractionParams&, SetAbstractionCache<T>&, \
                                          const MatrixRM<T>&, T*, MatrixRM<T>*);
WTS_INSTANTIATE(float)
WTS_INSTANTIATE(double)
#undef WTS_INSTANTIATE

}  // namespace wts::learning
