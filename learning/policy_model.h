// The behaviour-cloning policy of the skills (paper, Appendix A; docs/network.md "Policy network"): the
// target object's segmented cloud in the end-effector frame -> the relative end-effector transform to the
// next step a_eef = T_t^{-1} T_{t+1} and a gripper logit. Per step t, on the cloud P_t (N_t, 3), metres:
//   p = pos_scale P_t (radii r1, r2 stay in metres and are scaled with it)
//   SA1 (M1 = min(m1, N_t), r1, K1, MLP(3, sa1...))             -> centroids c1, features f1
//   SA2 (M2 = min(m2, M1), r2, K2, MLP(3 + sa1.back(), sa2...)) -> c2, f2
//   global PointNet layer: MLP `global` (3 + sa2.back(), global...) on [c2, f2], max over the M2 rows -> x_t
//   LSTM cell `lstm` (F -> H, learning/lstm.h) on x_t, state carried from step t - 1 (zeros at the start)
//   heads on h_t: t = translation_unit * Linear `head_translation` (H -> 3), metres;
//                 x = rotation_unit * Linear `head_rotation` (H -> 6) + (1, 0, 0, 0, 1, 0),
//                 R = Rotation6dToMatrix(x) (learning/rotation6d.h: columns [b1 b2 b3]); the offset makes a
//                 zero head the identity;
//                 z = Linear `head_gripper` (H -> 1), the gripper logit (sigmoid(z) > 1/2: close).
// The units (default 1 cm and 0.1, about 0.1 rad) put a step's motion at a head output of order 1, so that
// Adam's updates of about lr per weight move the action by a small fraction of a step (docs/network.md
// "Policy network", "Output units").
// Every MLP has a plain last layer (docs/network.md "Building blocks"); the set abstractions are
// learning/set_abstraction.h's. Names in registration order: sa1.mlp.*, sa2.mlp.*, global.*, lstm.*,
// head_translation.*, head_rotation.*, head_gripper.*. Gradients reach every parameter, not the clouds.
//
// Model / data split as the affordance models: const methods, all scratch in a PolicyWorkspace (one per
// thread, shapes kept between calls).
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "learning/lstm.h"
#include "learning/mlp.h"
#include "learning/policy_loss.h"
#include "learning/set_abstraction.h"

namespace wts::learning {

template <typename T>
using PolicyVector = Eigen::Matrix<T, Eigen::Dynamic, 1>;

// The architecture. Defaults: the paper's network at 1 921 098 parameters (docs/network.md).
struct PolicyConfig {
  double pos_scale = 10.0;  // input unit, per metre (decimetres: docs/network.md "Input unit")
  int m1 = 512;             // SA1 centroids (at most; M1 = min(m1, N))
  double r1 = 0.02;         // SA1 ball radius, metres
  int k1 = 32;              // SA1 neighbours
  std::vector<int> sa1 = {64, 64, 128};
  int m2 = 128;
  double r2 = 0.05;
  int k2 = 32;
  std::vector<int> sa2 = {128, 128, 256};
  std::vector<int> global = {768, 1024, 512};  // widths of `global`; the last is F, the LSTM's input
  int hidden = 128;                            // H
  double translation_unit = 0.01;  // metres per unit of head_translation's output: t = unit * head
  double rotation_unit = 0.1;      // x = rotation_unit * head_rotation + (1, 0, 0, 0, 1, 0)

  int feature_size() const { return global.back(); }
  // The parameter count, computed from the sizes (before anything is allocated).
  long long ParameterCount() const;
  // Throws InputError naming the field: pos_scale in (0, 1000], m1, m2 in [1, 65536], k1, k2 in [1, 1024],
  // r1, r2 in (0, 1] m, sa1 / sa2 / global lists of 1 to 8 widths in [1, 4096], hidden in [1, 4096],
  // translation_unit, rotation_unit in (0, 10].
  void Validate() const;
  nlohmann::json ToJson() const;
  // Every key optional (defaults above); an unknown key or a bad value is an InputError naming it.
  static PolicyConfig FromJson(const nlohmann::json& j);
};

// What the policy outputs at one step.
template <typename T>
struct PolicyOutput {
  Vector3<T> translation = Vector3<T>::Zero();   // t of a_eef, metres (translation_unit times the head's)
  Vector6<T> rot6d = Vector6<T>::Zero();         // x (rotation_unit times the head's, plus the offset)
  Matrix3<T> rotation = Matrix3<T>::Identity();  // R of a_eef = Rotation6dToMatrix(x)
  T gripper_logit = 0;
};

// The LSTM state carried between Act calls (and into a sequence). Empty = the start of an episode (zeros).
template <typename T>
struct PolicyState {
  PolicyVector<T> h, c;  // (H) each
  void Reset() {
    h.resize(0);
    c.resize(0);
  }
};

// Sums over the steps of a sequence (unscaled).
template <typename T>
struct PolicySequenceLoss {
  T pose = 0;   // sum_t Loss_pose
  T bce = 0;    // sum_t BCE
  T total = 0;  // sum_t (alpha pose + beta bce)
  int steps = 0;
};

// Per-thread scratch.
template <typename T>
struct PolicyStepCache {
  MatrixN3<T> pos;  // the cloud times pos_scale
  SetAbstractionCache<T> sa1, sa2;
  MlpCache<T> global;  // input (M2, 3 + C2) = [c2, f2]
  IndexVector argmax;  // (F) the winning row of the max
  MatrixRM<T> d_global_out, d_global_in, d_f2, d_f1;
};
template <typename T>
struct PolicyWorkspace {
  std::vector<PolicyStepCache<T>> steps;  // grows to the longest sequence seen
  LstmCache<T> lstm;                      // input (T, F): the per-step features
  MatrixRM<T> out_t, out_r, out_g;        // (T, 3), (T, 6), (T, 1): the heads (before the units)
  MatrixRM<T> d_out_t, d_out_r, d_out_g, d_h, d_h_part, d_x;
  MatrixN3<T> gripper_points;  // X_g cast to T
};

template <typename T>
class PolicyNetwork {
 public:
  // Fresh parameters (Glorot weights, zero biases; deterministic in seed). Throws InputError for a bad
  // config.
  PolicyNetwork(const PolicyConfig& config, unsigned long long seed);
  PolicyNetwork(const PolicyNetwork&) = delete;
  PolicyNetwork& operator=(const PolicyNetwork&) = delete;

  const PolicyConfig& config() const { return config_; }
  const ParameterStore<T>& store() const { return store_; }
  Eigen::Map<PolicyVector<T>> parameters() {
    return Eigen::Map<PolicyVector<T>>(store_.data(), static_cast<Eigen::Index>(store_.size()));
  }
  Eigen::Map<const PolicyVector<T>> parameters() const {
    return Eigen::Map<const PolicyVector<T>>(store_.data(), static_cast<Eigen::Index>(store_.size()));
  }
  std::vector<std::string> parameter_names() const { return store_.names(); }
  std::unique_ptr<PolicyWorkspace<T>> MakeWorkspace() const { return std::make_unique<PolicyWorkspace<T>>(); }

  // The outputs of T = clouds.size() steps (each cloud (N_t, 3), N_t >= 1, end-effector frame, metres).
  // `state`: in, the state before the first step (nullptr or empty = zeros); out, the state after the last.
  // Throws InputError naming the step and row of a bad cloud, or a state of the wrong size.
  std::vector<PolicyOutput<T>> Forward(std::span<const MatrixN3<T>> clouds, PolicyWorkspace<T>& ws,
                                       PolicyState<T>* state = nullptr) const;

  // Training on one sequence: forward from `initial` (nullptr or empty = zeros; the state after the last step
  // goes to `final_state` when not null: where a next window of truncated BPTT starts), the loss
  // L = loss_scale * sum_t Loss_BC(step t) (learning/policy_loss.h), back through time; ADDS dL/dparameters
  // into grad_accum (size = parameters().size(), or 0 for the loss alone). Returns the unscaled sums; the
  // step outputs go to `outputs` when not null. Throws InputError naming the bad value (clouds, targets,
  // options, loss_scale); InternalError for a grad_accum of another size.
  PolicySequenceLoss<T> ForwardBackward(std::span<const MatrixN3<T>> clouds,
                                        std::span<const PolicyTarget<T>> targets,
                                        const PolicyLossOptions& options, T loss_scale,
                                        Eigen::Ref<PolicyVector<T>> grad_accum, PolicyWorkspace<T>& ws,
                                        std::vector<PolicyOutput<T>>* outputs = nullptr,
                                        const PolicyState<T>* initial = nullptr,
                                        PolicyState<T>* final_state = nullptr) const;

  // Deployment, one observation -> one action: the step of Forward from `state`, which it advances (reset
  // it at the start of an episode). Equals Forward over the episode's clouds step by step.
  PolicyOutput<T> Act(const MatrixN3<T>& cloud, PolicyState<T>& state, PolicyWorkspace<T>& ws) const;

 private:
  // SA1, SA2 and the global layer on one cloud into ws.lstm.input row `row`.
  void EncodeStep(const MatrixN3<T>& cloud, PolicyStepCache<T>& c, MatrixRM<T>& features, Eigen::Index row,
                  std::size_t step) const;
  void Heads(PolicyWorkspace<T>& ws, std::vector<PolicyOutput<T>>& out) const;
  void SetInitialState(const PolicyState<T>* state, LstmCache<T>& lstm, const char* what) const;

  PolicyConfig config_;
  ParameterStore<T> store_;
  SetAbstractionParams sa1_, sa2_;
  MlpParams global_;
  LstmParams lstm_;
  LinearParams head_t_, head_r_, head_g_;
};

// The policy checkpoint (.wtsp): one JSON header line
//   {"format": "wts-policy-1", "config": PolicyConfig::ToJson(), "parameters": [{"name", "shape"}, ...],
//    "num_values": P, "dtype": "float32-le", "extra": {...}}
// then the P parameters as little-endian float32 in registration order, nothing after. Written atomically
// (core/file_io.h). Throws InputError for non-finite parameters, IoError when it cannot be written.
void SavePolicy(const std::string& path, const PolicyNetwork<float>& model, const nlohmann::json& extra);
// Throws IoError naming the file when it cannot be opened; InputError naming the file for anything else
// that is wrong (not a policy checkpoint, e.g. an affordance checkpoint; a bad config; a parameter table
// that disagrees with the config's architecture by name or shape; num_values against the table and the
// file's length, checked before anything is allocated; truncation; trailing bytes; non-finite values).
std::unique_ptr<PolicyNetwork<float>> LoadPolicy(const std::string& path, nlohmann::json* header = nullptr);

}  // namespace wts::learning
