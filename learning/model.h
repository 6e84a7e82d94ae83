// The affordance model interface: p(success | target cloud, obstacle cloud, robot) as a logit.
//
// This header is the contract between the models (learning/graph_model.*, learning/pointnet_model.*) and
// their users (training in learning/trainer.*, scoring and deployment in experiments/ and optimize/).
// learning/ knows no robot: the robot enters as joint angles q and key point positions K computed by the
// caller (geometry's forward kinematics); d logit / d K is chained to q one floor up (optimize/).
// The exact architectures and parameter names are in docs/network.md.
//
// Model / data split: a model holds only its parameters (a flat ParameterStore) and is used
// through const methods; everything a forward/backward pass writes lives in a Workspace, one per thread.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace wts::learning {

template <typename T>
using MatrixX3 = Eigen::Matrix<T, Eigen::Dynamic, 3, Eigen::RowMajor>;  // (N, 3), one point per row
template <typename T>
using VectorX = Eigen::Matrix<T, Eigen::Dynamic, 1>;

// What the model sees of a scene: the segmented clouds, in the robot base frame.
template <typename T>
struct SceneClouds {
  MatrixX3<T> target;    // (N_t, 3), N_t >= 1
  MatrixX3<T> obstacle;  // (N_o, 3), N_o >= 0 (an open table has no obstacle points besides the table,
                         //  which the caller may or may not include; an empty type sends no messages)
};

// What the model sees of the robot at one configuration.
template <typename T>
struct RobotInput {
  VectorX<T> q;           // (dof) joint angles, used by pointnet-joint
  MatrixX3<T> keypoints;  // (R_all, 3) every key point of the robot, in the robot base frame, in the model's
                          //  key point order; graph-eef picks its subset (ModelConfig::robot_nodes)
};

// Gradient of the logit with respect to the robot input (for deployment optimisation).
template <typename T>
struct RobotGradient {
  VectorX<T> dlogit_dq;           // (dof), zero for models that do not read q
  MatrixX3<T> dlogit_dkeypoints;  // (R_all, 3), zero for models that do not read key points
};

// Everything that defines an architecture; stored in checkpoint headers, read from YAML/JSON model settings.
struct ModelConfig {
  std::string architecture = "graph";  // graph | graph-eef | pointnet-joint | pointnet-cartesian
  std::string preset = "small";        // small | paper (docs/network.md); fields below override it when set
  int dof = 7;                         // length of q
  int num_keypoints = 8;               // R_all
  std::vector<int> robot_nodes;        // key point indices that become robot nodes (empty = all; graph-eef
                                       //  sets the gripper's)
  nlohmann::json overrides =
      nlohmann::json::object();  // e.g. {"G": 64, "max2": 16}: per-field preset overrides
  nlohmann::json ToJson() const;
  static ModelConfig FromJson(const nlohmann::json& j);  // throws InputError naming the bad field
  static ModelConfig FromYamlFile(const std::string& path);
};

// Per-scene cache computed once by Encode (set abstraction nodes and robot-independent message terms).
template <typename T>
class SceneEncoding {
 public:
  virtual ~SceneEncoding() = default;
};

// Scratch buffers for one thread; reused across calls so hot paths do not allocate after warm-up.
template <typename T>
class Workspace {
 public:
  virtual ~Workspace() = default;
};

template <typename T>
class AffordanceModel {
 public:
  virtual ~AffordanceModel() = default;
  AffordanceModel(const AffordanceModel&) = delete;
  AffordanceModel& operator=(const AffordanceModel&) = delete;

  virtual const ModelConfig& config() const = 0;
  // The flat parameter vector (names and offsets: parameter_names()/parameter_offsets()).
  virtual Eigen::Map<VectorX<T>> parameters() = 0;
  virtual Eigen::Map<const VectorX<T>> parameters() const = 0;
  virtual std::vector<std::string> parameter_names() const = 0;
  virtual std::unique_ptr<Workspace<T>> MakeWorkspace() const = 0;

  // Deployment: encode once per scene, then score many configurations.
  virtual std::unique_ptr<SceneEncoding<T>> Encode(const SceneClouds<T>& clouds, Workspace<T>& ws) const = 0;
  // Returns the logit; fills grad (when not null) with d logit / d q and d logit / d keypoints.
  virtual T Score(const SceneEncoding<T>& encoding, const RobotInput<T>& robot, RobotGradient<T>* grad,
                  Workspace<T>& ws) const = 0;

  // Training on one scene and its S samples: forward through everything (Encode included), loss
  // L = loss_scale * sum_s BCEWithLogits(logit_s, label_s, pos_weight), backward; ADDS dL/dparameters into
  // grad_accum (size = parameters().size()). Returns sum_s BCE (unscaled) and writes the S logits.
  virtual T ForwardBackward(const SceneClouds<T>& clouds, std::span<const RobotInput<T>> robots,
                            std::span<const T> labels, T pos_weight, T loss_scale,
                            Eigen::Ref<VectorX<T>> grad_accum, std::vector<T>* logits,
                            Workspace<T>& ws) const = 0;

 protected:
  AffordanceModel() = default;
};

// Builds a model with freshly initialised parameters (Glorot, deterministic in seed).
template <typename T>
std::unique_ptr<AffordanceModel<T>> MakeModel(const ModelConfig& config, unsigned long long seed);

// Checkpoint: a JSON header line (format, architecture config, parameter names/shapes, plus `extra`: training
// settings, dataset fingerprint, metrics) followed by the flat float32 parameter array. Written atomically
// (core/file_io.h). Throws IoError when the file cannot be written.
void SaveCheckpoint(const std::string& path, const AffordanceModel<float>& model,
                    const nlohmann::json& extra);
// Throws IoError naming the file when it cannot be opened, InputError for a truncated/corrupt file or a
// header/architecture mismatch.
std::unique_ptr<AffordanceModel<float>> LoadCheckpoint(const std::string& path,
                                                       nlohmann::json* header = nullptr);

}  // namespace wts::learning
