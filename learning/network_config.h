// The resolved sizes of an architecture (docs/network.md presets `small` and `paper`, plus overrides) and
// the cloud encoder shared by all four models (SA1 + SA2 per cloud, names sa_<cloud>.<1|2>.mlp.*).
#pragma once

#include <array>
#include <string>

#include "learning/model.h"
#include "learning/set_abstraction.h"

namespace wts::learning {

struct NetworkSizes {
  double ratio1 = 0.25;
  int max1 = 256;
  double r1 = 0.04;
  int K1 = 16;
  double ratio2 = 0.125;
  int max2 = 32;
  double r2 = 0.12;
  int K2 = 16;
  int a = 32, b = 64, C = 128;  // SA MLP widths: MLP(3, a, a, b), MLP(3 + b, b, b, C)
  int G = 128;                  // graph width (GATs, pooling), pointnet head width
  // Length unit of the network's inputs, in units per metre: clouds and key points are multiplied by it (and
  // the radii r1, r2, which stay in metres, with them) before the first layer, and d logit / d K by it on the
  // way out. 1 = metres (the presets'); 10 = decimetres, which keeps the set abstractions' local offsets
  // (|p_j - c_i| < r1 = 4 cm) from being too small beside Adam's fixed-size bias steps (docs/network.md
  // "Input unit").
  double pos_scale = 1.0;
  // GATv2 messages carry the edge's relative position too (learning/gatv2.h; docs/network.md "Position
  // messages"); off in both presets, which are PyG's GATv2Conv.
  bool position_messages = false;
  nlohmann::json ToJson() const;
};

// Preset + overrides; throws InputError naming an unknown preset, override key or bad value.
NetworkSizes ResolveSizes(const ModelConfig& config);
// Checks architecture, preset, dof, num_keypoints, robot_nodes and the overrides.
void ValidateConfig(const ModelConfig& config);
// Whether the architecture has GATv2 layers, and so takes the position_messages override.
bool HasGatLayers(const std::string& architecture);
// The key point indices that become robot inputs (robot_nodes, or all when empty).
std::vector<int> RobotNodes(const ModelConfig& config);

// M = clamp(round(ratio * n), 1, max_count).
int CentroidCount(double ratio, int n, int max_count);

inline constexpr int kNumClouds = 2;  // target, obstacle (node types 0 and 1)

struct CloudEncoderParams {
  std::array<SetAbstractionParams, kNumClouds> sa1, sa2;
};
template <typename T>
CloudEncoderParams RegisterCloudEncoder(ParameterStore<T>& store, const NetworkSizes& s);

template <typename T>
struct CloudEncoderCache {
  std::array<MatrixX3<T>, kNumClouds> scaled;  // the clouds times pos_scale (when it is not 1)
  std::array<SetAbstractionCache<T>, kNumClouds> sa1, sa2;
  std::array<MatrixRM<T>, kNumClouds> d_sa1;  // (M1, b) backward scratch
};

// Throws InputError naming the cloud and row of a non-finite point, or an empty target cloud.
template <typename T>
void ValidateClouds(const SceneClouds<T>& clouds);

// ForwardBackward's arguments: one label in [0, 1] per robot input, pos_weight > 0, finite loss_scale,
// grad_accum of the parameter count. Throws InputError naming the bad value (InternalError for grad_accum).
template <typename T>
void ValidateTrainingBatch(std::size_t num_robots, std::span<const T> labels, T pos_weight, T loss_scale,
                           Eigen::Index grad_size, std::size_t num_parameters);

// Runs SA1 + SA2 on each non-empty cloud (times s.pos_scale): node positions pos[c] (M2, 3, in the network's
// unit) and features feat[c] (M2, C) (empty (0, 3) / (0, C) for an empty cloud).
template <typename T>
void CloudEncoderForward(const T* params, const CloudEncoderParams& p, const NetworkSizes& s,
                         const SceneClouds<T>& clouds, CloudEncoderCache<T>& cache,
                         std::array<MatrixN3<T>, kNumClouds>& pos, std::array<MatrixRM<T>, kNumClouds>& feat);
// d_feat[c] (M2, C) -> parameter gradients (accumulated).
template <typename T>
void CloudEncoderBackward(const T* params, const CloudEncoderParams& p, CloudEncoderCache<T>& cache,
                          const std::array<MatrixRM<T>, kNumClouds>& d_feat, T* grads);

// Shared by the model classes: the store, the config and the sizes.
template <typename T>
class ModelBase : public AffordanceModel<T> {
 public:
  const ModelConfig& config() const override { return config_; }
  Eigen::Map<VectorX<T>> parameters() override {
    return Eigen::Map<VectorX<T>>(store_.data(), static_cast<Eigen::Index>(store_.size()));
  }
  Eigen::Map<const VectorX<T>> parameters() const override {
    return Eigen::Map<const VectorX<T>>(store_.data(), static_cast<Eigen::Index>(store_.size()));
  }
  std::vector<std::string> parameter_names() const override { return store_.names(); }
  const ParameterStore<T>& store() const { return store_; }
  const NetworkSizes& sizes() const { return sizes_; }

 protected:
  explicit ModelBase(const ModelConfig& config) : config_(config), sizes_(ResolveSizes(config)) {}
  ModelConfig config_;
  NetworkSizes sizes_;
  ParameterStore<T> store_;
};

}  // namespace wts::learning
