// The conditional VAE of the Generative baseline (cvae.h).
#include "learning/cvae.h"

#include <cmath>
#include <limits>

#include "core/error.h"

namespace wts::learning {

namespace {
constexpr int kMaxLatent = 256;
constexpr double kMaxBeta = 1e6;

std::vector<double> ReadLimits(const nlohmann::json& v, const char* key, int dof) {
  const std::string what = std::string("model config: overrides.") + key;
  if (!v.is_array()) throw InputError(what + " must be an array of " + std::to_string(dof) + " numbers");
  if (static_cast<int>(v.size()) != dof)
    throw InputError(what + " has " + std::to_string(v.size()) +
                     " entries, expected dof = " + std::to_string(dof));
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>()) || std::abs(v[i].get<double>()) > 1e3)
      throw InputError(what + "[" + std::to_string(i) + "] must be a finite number within +-1000, got " +
                       v[i].dump());
    out.push_back(v[i].get<double>());
  }
  return out;
}
}  // namespace

nlohmann::json CvaeSettings::ToJson() const {
  return {{"Z", Z}, {"beta", beta}, {"q_lower", q_lower}, {"q_upper", q_upper}};
}

bool IsCvaeOverride(const std::string& key) {
  return key == "Z" || key == "beta" || key == "q_lower" || key == "q_upper";
}

CvaeSettings ResolveCvaeSettings(const ModelConfig& c) {
  if (c.architecture != "cvae")
    throw InputError("model config: architecture " + c.architecture + " is not cvae");
  if (!c.overrides.is_object()) throw InputError("model config: overrides must be an object");
  CvaeSettings s;
  const nlohmann::json& o = c.overrides;
  if (o.contains("Z")) {
    const nlohmann::json& v = o["Z"];
    if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > kMaxLatent)
      throw InputError("model config: overrides.Z must be an integer in [1, " + std::to_string(kMaxLatent) +
                       "], got " + v.dump());
    s.Z = static_cast<int>(v.get<long long>());
  }
  if (o.contains("beta")) {
    const nlohmann::json& v = o["beta"];
    if (!v.is_number() || !(v.get<double>() >= 0 && v.get<double>() <= kMaxBeta))
      throw InputError("model config: overrides.beta must be a number in [0, 1e6], got " + v.dump());
    s.beta = v.get<double>();
  }
  if (!o.contains("q_lower") || !o.contains("q_upper"))
    throw InputError("model config: a cvae needs overrides.q_lower and overrides.q_upper (the joint limits)");
  s.q_lower = ReadLimits(o["q_lower"], "q_lower", c.dof);
  s.q_upper = ReadLimits(o["q_upper"], "q_upper", c.dof);
  for (int j = 0; j < c.dof; ++j)
    if (!(s.q_lower[static_cast<std::size_t>(j)] < s.q_upper[static_cast<std::size_t>(j)]))
      throw InputError("model config: overrides.q_lower[" + std::to_string(j) + "] must be below q_upper[" +
                       std::to_string(j) + "]");
  return s;
}

// ---- loss terms ----------------------------------------------------------------------------------------

template <typename T>
T GaussianKl(const MatrixRM<T>& mu, const MatrixRM<T>& logvar, T scale, MatrixRM<T>* d_mu,
             MatrixRM<T>* d_logvar) {
  // KL = 1/2 sum (mu^2 + exp(lv) - 1 - lv); dKL/dmu = mu, dKL/dlv = (exp(lv) - 1) / 2
  T kl = 0;
  for (Eigen::Index i = 0; i < mu.size(); ++i) {
    const T m = mu.data()[i], lv = logvar.data()[i];
    kl += T(0.5) * (m * m + std::exp(lv) - T(1) - lv);
  }
  if (d_mu != nullptr) *d_mu = scale * mu;
  if (d_logvar != nullptr) *d_logvar = (scale * T(0.5)) * (logvar.array().exp() - T(1)).matrix();
  return kl;
}

template <typename T>
T SquaredError(const MatrixRM<T>& pred, const MatrixRM<T>& target, T scale, MatrixRM<T>* d_pred) {
  const MatrixRM<T> diff = pred - target;
  if (d_pred != nullptr) *d_pred = (T(2) * scale) * diff;
  return diff.squaredNorm();
}

template <typename T>
void ReparameteriseForward(const MatrixRM<T>& mu, const MatrixRM<T>& logvar, const MatrixRM<T>& eps,
                           MatrixRM<T>& z) {
  z = mu.array() + (T(0.5) * logvar.array()).exp() * eps.array();
}

template <typename T>
void ReparameteriseBackward(const MatrixRM<T>& logvar, const MatrixRM<T>& eps, const MatrixRM<T>& dz,
                            MatrixRM<T>& d_mu, MatrixRM<T>& d_logvar) {
  d_mu += dz;
  d_logvar.array() += dz.array() * eps.array() * (T(0.5) * logvar.array()).exp() * T(0.5);
}

// ---- the model -----------------------------------------------------------------------------------------

template <typename T>
CvaeModel<T>::CvaeModel(const ModelConfig& config, unsigned long long seed)
    : config_(config), settings_(ResolveCvaeSettings(config)), sizes_(ResolveSizes(config)) {
  ValidateConfig(config);
  const int C2 = condition_size(), H = sizes_.G, Z = settings_.Z, D = config.dof;
  encoder_ = RegisterCloudEncoder(store_, sizes_);
  enc_ = RegisterMlp(store_, "enc", {D + C2, H, H, 2 * Z});
  dec_ = RegisterMlp(store_, "dec", {Z + C2, H, H, D});
  store_.Initialize(seed);
  lo_.resize(D);
  hi_.resize(D);
  for (int j = 0; j < D; ++j) {
    lo_[j] = static_cast<T>(settings_.q_lower[static_cast<std::size_t>(j)]);
    hi_[j] = static_cast<T>(settings_.q_upper[static_cast<std::size_t>(j)]);
  }
}

template <typename T>
VectorX<T> CvaeModel<T>::Normalise(const VectorX<T>& q) const {
  return (T(2) * (q - lo_).array() / (hi_ - lo_).array() - T(1)).matrix();
}

template <typename T>
VectorX<T> CvaeModel<T>::Denormalise(const VectorX<T>& q_n) const {
  return (lo_.array() + (q_n.array() + T(1)) * (hi_ - lo_).array() * T(0.5)).matrix();
}

template <typename T>
void CvaeModel<T>::EncodeInto(const SceneClouds<T>& clouds, CvaeWorkspace<T>& w) const {
  const int C = sizes_.C;
  CloudEncoderForward(store_.data(), encoder_, sizes_, clouds, w.encoder, w.pos, w.feat);  // validates
  w.condition.setZero(condition_size());
  // where each cloud is: its mean point in metres, base frame (O(1) there; zeros for an empty cloud)
  const MatrixX3<T>* cl[kNumClouds] = {&clouds.target, &clouds.obstacle};
  for (int c = 0; c < kNumClouds; ++c)
    if (cl[c]->rows() > 0) w.condition.segment(2 * C + 3 * c, 3) = cl[c]->colwise().mean().transpose();
  for (int c = 0; c < kNumClouds; ++c) {
    w.argmax[c].setConstant(C, -1);
    const MatrixRM<T>& f = w.feat[c];  // (M2, C)
    if (f.rows() == 0) continue;
    for (int ch = 0; ch < C; ++ch) {
      Eigen::Index best = 0;
      w.condition[c * C + ch] = f.col(ch).maxCoeff(&best);  // first maximum
      w.argmax[c][ch] = static_cast<int>(best);
    }
  }
}

template <typename T>
VectorX<T> CvaeModel<T>::Encode(const SceneClouds<T>& clouds, CvaeWorkspace<T>& ws) const {
  EncodeInto(clouds, ws);
  return ws.condition;
}

template <typename T>
VectorX<T> CvaeModel<T>::Sample(const VectorX<T>& condition, const VectorX<T>& z, CvaeWorkspace<T>& w) const {
  const int C2 = condition_size(), Z = settings_.Z;
  if (condition.size() != C2)
    throw InputError("cvae sample: condition of " + std::to_string(condition.size()) + " values, expected " +
                     std::to_string(C2));
  if (z.size() != Z)
    throw InputError("cvae sample: latent of " + std::to_string(z.size()) + " values, expected " +
                     std::to_string(Z));
  if (!condition.allFinite() || !z.allFinite()) throw InputError("cvae sample: non-finite input");
  w.dec.input.resize(1, Z + C2);
  w.dec.input.block(0, 0, 1, Z) = z.transpose();
  w.dec.input.block(0, Z, 1, C2) = condition.transpose();
  MlpForward(store_.data(), dec_, w.dec);
  return Denormalise(w.dec.output().row(0).transpose());
}

template <typename T>
CvaeLoss<T> CvaeModel<T>::ForwardBackward(const SceneClouds<T>& clouds, std::span<const VectorX<T>> qs,
                                          const MatrixRM<T>& eps, T loss_scale,
                                          Eigen::Ref<VectorX<T>> grad_accum, CvaeWorkspace<T>& w) const {
  const int C = sizes_.C, C2 = condition_size(), Z = settings_.Z, D = config_.dof;
  const Eigen::Index S = static_cast<Eigen::Index>(qs.size());
  const bool backward = grad_accum.size() > 0;
  if (backward && grad_accum.size() != static_cast<Eigen::Index>(store_.size()))
    throw InternalError("cvae forward/backward: grad_accum has " + std::to_string(grad_accum.size()) +
                        " entries, the model " + std::to_string(store_.size()));
  if (eps.rows() != S || eps.cols() != Z)
    throw InputError("cvae forward/backward: eps is (" + std::to_string(eps.rows()) + ", " +
                     std::to_string(eps.cols()) + "), expected (" + std::to_string(S) + ", " +
                     std::to_string(Z) + ")");
  if (!eps.allFinite()) throw InputError("cvae forward/backward: non-finite eps");
  if (!std::isfinite(loss_scale)) throw InputError("cvae forward/backward: loss_scale is not finite");
  for (Eigen::Index s = 0; s < S; ++s) {
    const VectorX<T>& q = qs[static_cast<std::size_t>(s)];
    if (q.size() != D)
      throw InputError("cvae forward/backward: sample " + std::to_string(s) + " has " +
                       std::to_string(q.size()) + " joint values, expected " + std::to_string(D));
    if (!q.allFinite())
      throw InputError("cvae forward/backward: sample " + std::to_string(s) +
                       " has a non-finite joint value");
  }
  EncodeInto(clouds, w);
  CvaeLoss<T> loss;
  if (S == 0) return loss;
  const T* P = store_.data();

  // encoder: [q_n, c] (S, D + C2), C2 = 2C + 6 -> [mu, logvar] (S, 2Z)
  w.q_n.resize(S, D);
  w.enc.input.resize(S, D + C2);
  for (Eigen::Index s = 0; s < S; ++s) {
    w.q_n.row(s) = Normalise(qs[static_cast<std::size_t>(s)]).transpose();
    w.enc.input.block(s, 0, 1, D) = w.q_n.row(s);
    w.enc.input.block(s, D, 1, C2) = w.condition.transpose();
  }
  MlpForward(P, enc_, w.enc);
  w.mu = w.enc.output().leftCols(Z);
  w.logvar = w.enc.output().rightCols(Z);
  w.eps = eps;
  ReparameteriseForward(w.mu, w.logvar, w.eps, w.z);

  // decoder: [z, c] (S, Z + C2) -> q_n hat (S, D)
  w.dec.input.resize(S, Z + C2);
  w.dec.input.leftCols(Z) = w.z;
  w.dec.input.rightCols(C2) = w.condition.transpose().replicate(S, 1);
  MlpForward(P, dec_, w.dec);

  loss.recon = SquaredError(w.dec.output(), w.q_n, loss_scale, &w.d_qhat);
  loss.kl = GaussianKl(w.mu, w.logvar, static_cast<T>(loss_scale * settings_.beta), &w.d_mu, &w.d_logvar);
  loss.total = loss.recon + static_cast<T>(settings_.beta) * loss.kl;
  if (!backward) return loss;
  T* Gr = grad_accum.data();

  // decoder backward: d [z, c]
  MlpBackward(P, dec_, w.dec, w.d_qhat, Gr, &w.d_dec_in);  // (S, Z + C2)
  ReparameteriseBackward(w.logvar, w.eps, MatrixRM<T>(w.d_dec_in.leftCols(Z)), w.d_mu, w.d_logvar);
  // encoder backward
  w.d_enc_out.resize(S, 2 * Z);
  w.d_enc_out.leftCols(Z) = w.d_mu;
  w.d_enc_out.rightCols(Z) = w.d_logvar;
  MlpBackward(P, enc_, w.enc, w.d_enc_out, Gr, &w.d_enc_in);  // (S, D + C2)
  // d c = sum over samples of both MLPs' condition columns (the mean points are inputs: no gradient)
  const VectorX<T> dc =
      (w.d_dec_in.rightCols(C2).colwise().sum() + w.d_enc_in.rightCols(C2).colwise().sum()).transpose();
  // global max: d feat[c](argmax, ch) += d c(c C + ch)
  for (int c = 0; c < kNumClouds; ++c) {
    w.d_feat[c].setZero(w.feat[c].rows(), C);
    if (w.feat[c].rows() == 0) continue;
    for (int ch = 0; ch < C; ++ch) w.d_feat[c](w.argmax[c][ch], ch) += dc[c * C + ch];
  }
  CloudEncoderBackward(P, encoder_, w.encoder, w.d_feat, Gr);
  return loss;
}

#define WTS_INSTANTIATE(T)                                                                            \
  template T GaussianKl<T>(const MatrixRM<T>&, const MatrixRM<T>&, T, MatrixRM<T>*, MatrixRM<T>*);    \
  template T SquaredError<T>(const MatrixRM<T>&, const MatrixRM<T>&, T, MatrixRM<T>*);                \
  template void ReparameteriseForward<T>(const MatrixRM<T>&, const MatrixRM<T>&, const MatrixRM<T>&,  \
                                         MatrixRM<T>&);                                               \
  template void ReparameteriseBackward<T>(const MatrixRM<T>&, const MatrixRM<T>&, const MatrixRM<T>&, \
                                          MatrixRM<T>&, MatrixRM<T>&);                                \
  template class CvaeModel<T>;
WTS_INSTANTIATE(float)
WTS_INSTANTIATE(double)
#undef WTS_INSTANTIATE

}  // namespace wts::learning
