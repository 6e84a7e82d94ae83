// The Generative baseline of the paper (Table 2): a conditional VAE that generates start configurations q
// conditioned on the segmented point cloud (docs/network.md "Generative baseline (CVAE)").
//
// Condition c = [f_target, f_obstacle, m_target, m_obstacle] (2C + 6): the cloud encoder of the pointnet
// ablations (SA1 + SA2 per cloud, learning/network_config.h, then a global max over the SA2 features; zeros
// for an empty obstacle cloud) and each cloud's mean point (3, in metres whatever pos_scale: base-frame
// coordinates are O(1) there; zeros for an empty cloud).
// The set abstractions see relative positions only, so f alone cannot say where the target is, which is
// what joint angles depend on most (docs/network.md "Generative baseline (CVAE)").
// q is normalised by the joint limits stored in the config, q_n = 2 (q - lo) / (hi - lo) - 1, so that the
// reconstruction is unit-free.
//   encoder  `enc` = MLP(dof + 2C + 6, H, H, 2Z) on [q_n, c]  -> [mu (Z), log sigma^2 (Z)]
//   sample   z = mu + exp(logvar / 2) * eps, eps ~ N(0, I) given by the caller (deterministic given eps)
//   decoder  `dec` = MLP(Z + 2C + 6, H, H, dof) on [z, c]     -> q_n hat
//   loss per sample = sum_j (q_n hat_j - q_n_j)^2 + beta * KL(N(mu, sigma^2) || N(0, I)),
//            KL = 1/2 sum_k (mu_k^2 + exp(logvar_k) - 1 - logvar_k).
// H = G of the preset; Z (default 8), beta (default 0.1) and the joint limits q_lower, q_upper (required) are
// overrides of the model config ({"Z": 8, "beta": 0.1, "q_lower": [...], "q_upper": [...]}).
//
// Not an AffordanceModel: its own small interface (Encode -> condition, ForwardBackward for training, Sample
// for deployment). Model / data split as the other models: const methods, all scratch in a CvaeWorkspace.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "learning/mlp.h"
#include "learning/model.h"
#include "learning/network_config.h"

namespace wts::learning {

// The CVAE-only settings of a config's overrides.
struct CvaeSettings {
  int Z = 8;          // latent size
  double beta = 0.1;  // KL weight (docs/network.md "Generative baseline (CVAE)": 1 collapsed the posterior)
  std::vector<double> q_lower, q_upper;  // (dof) joint limits used to normalise q, lower < upper
  nlohmann::json ToJson() const;
};
// Whether an override key is one of CvaeSettings' (Z, beta, q_lower, q_upper).
bool IsCvaeOverride(const std::string& key);
// The settings of a "cvae" config (InputError naming the override otherwise: Z in [1, 256], beta in
// [0, 1e6], q_lower / q_upper arrays of dof finite numbers with lower < upper).
CvaeSettings ResolveCvaeSettings(const ModelConfig& config);

// ---- the loss terms (exposed for the gradient checks) --------------------------------------------------
// KL(N(mu, exp(logvar)) || N(0, I)) of each row of mu, logvar (S, Z), summed over rows; d_mu, d_logvar
// (S, Z) ASSIGNED to scale * dKL/d., when not null.
template <typename T>
T GaussianKl(const MatrixRM<T>& mu, const MatrixRM<T>& logvar, T scale, MatrixRM<T>* d_mu,
             MatrixRM<T>* d_logvar);
// sum of (pred - target)^2 over all entries; d_pred (S, D) ASSIGNED to scale * 2 (pred - target).
template <typename T>
T SquaredError(const MatrixRM<T>& pred, const MatrixRM<T>& target, T scale, MatrixRM<T>* d_pred);
// z = mu + exp(logvar / 2) * eps (S, Z).
template <typename T>
void ReparameteriseForward(const MatrixRM<T>& mu, const MatrixRM<T>& logvar, const MatrixRM<T>& eps,
                           MatrixRM<T>& z);
// dz -> d_mu += dz, d_logvar += dz * eps * exp(logvar / 2) / 2 (ACCUMULATED).
template <typename T>
void ReparameteriseBackward(const MatrixRM<T>& logvar, const MatrixRM<T>& eps, const MatrixRM<T>& dz,
                            MatrixRM<T>& d_mu, MatrixRM<T>& d_logvar);

// Per-thread scratch (shapes kept between calls).
template <typename T>
struct CvaeWorkspace {
  CloudEncoderCache<T> encoder;
  std::array<MatrixN3<T>, kNumClouds> pos;
  std::array<MatrixRM<T>, kNumClouds> feat;
  std::array<IndexVector, kNumClouds> argmax;  // (C) winning node per channel (-1: empty cloud)
  VectorX<T> condition;                        // (2C + 6)
  MlpCache<T> enc, dec;                        // inputs (S, dof + 2C + 6), (S, Z + 2C + 6)
  MatrixRM<T> q_n, mu, logvar, eps, z;         // (S, dof), (S, Z) x 4
  MatrixRM<T> d_qhat, d_mu, d_logvar, d_enc_out, d_enc_in, d_dec_in;
  std::array<MatrixRM<T>, kNumClouds> d_feat;
};

// What one ForwardBackward computed (sums over the scene's samples, unscaled).
template <typename T>
struct CvaeLoss {
  T total = 0;  // recon + beta * kl
  T recon = 0;  // sum of squared errors of the normalised q
  T kl = 0;
};

template <typename T>
class CvaeModel {
 public:
  // Fresh parameters (Glorot, deterministic in seed). Throws InputError for a config that is not a valid
  // "cvae" config.
  CvaeModel(const ModelConfig& config, unsigned long long seed);
  CvaeModel(const CvaeModel&) = delete;
  CvaeModel& operator=(const CvaeModel&) = delete;

  const ModelConfig& config() const { return config_; }
  const CvaeSettings& settings() const { return settings_; }
  const NetworkSizes& sizes() const { return sizes_; }
  int latent() const { return settings_.Z; }
  int condition_size() const { return 2 * sizes_.C + 3 * kNumClouds; }
  const ParameterStore<T>& store() const { return store_; }
  Eigen::Map<VectorX<T>> parameters() {
    return Eigen::Map<VectorX<T>>(store_.data(), static_cast<Eigen::Index>(store_.size()));
  }
  Eigen::Map<const VectorX<T>> parameters() const {
    return Eigen::Map<const VectorX<T>>(store_.data(), static_cast<Eigen::Index>(store_.size()));
  }
  std::vector<std::string> parameter_names() const { return store_.names(); }
  std::unique_ptr<CvaeWorkspace<T>> MakeWorkspace() const { return std::make_unique<CvaeWorkspace<T>>(); }

  // q_n = 2 (q - lo) / (hi - lo) - 1 and back.
  VectorX<T> Normalise(const VectorX<T>& q) const;
  VectorX<T> Denormalise(const VectorX<T>& q_n) const;

  // The condition c (2C + 6) of a scene (clouds in the robot base frame, metres). InputError for bad clouds.
  VectorX<T> Encode(const SceneClouds<T>& clouds, CvaeWorkspace<T>& ws) const;
  // q (dof, joint units) decoded from latent z (Z) under condition c (2C + 6). InputError for wrong sizes.
  VectorX<T> Sample(const VectorX<T>& condition, const VectorX<T>& z, CvaeWorkspace<T>& ws) const;

  // Training on one scene and its S configurations qs (each dof, joint units) with eps (S, Z): forward
  // through everything, L = loss_scale * sum_s loss_s, backward; ADDS dL/dparameters into grad_accum (size
  // = parameters().size(), or 0 for no gradient). Returns the unscaled sums. After the call ws.mu, ws.logvar
  // (S, Z) and ws.dec.output() (S, dof, normalised q hat) hold the forward's values.
  CvaeLoss<T> ForwardBackward(const SceneClouds<T>& clouds, std::span<const VectorX<T>> qs,
                              const MatrixRM<T>& eps, T loss_scale, Eigen::Ref<VectorX<T>> grad_accum,
                              CvaeWorkspace<T>& ws) const;

 private:
  void EncodeInto(const SceneClouds<T>& clouds, CvaeWorkspace<T>& ws) const;

  ModelConfig config_;
  CvaeSettings settings_;
  NetworkSizes sizes_;
  ParameterStore<T> store_;
  CloudEncoderParams encoder_;
  MlpParams enc_, dec_;
  VectorX<T> lo_, hi_;  // (dof)
};

// Checkpoint: the format of SaveCheckpoint (JSON header line with format, config, parameter table, dtype and
// `extra`, then the float32 parameters), written atomically. IoError when it cannot be written.
void SaveCvae(const std::string& path, const CvaeModel<float>& model, const nlohmann::json& extra);
// IoError naming the file when it cannot be opened; InputError for a truncated / corrupt file, a header
// that disagrees with the architecture, or a checkpoint of another architecture ("<path>: is a <arch>
// model, not a cvae: use it with --method ours").
std::unique_ptr<CvaeModel<float>> LoadCvae(const std::string& path, nlohmann::json* header = nullptr);

}  // namespace wts::learning
