// The PointNet ablations (docs/network.md): per cloud SA1 + SA2, a global max over the SA2 features (C each;
// zeros for an empty obstacle cloud), then MLP `head` (2C + D, G, G, 1) on [f_target, f_obstacle, u] with
// u = q (pointnet-joint, D = dof) or the flattened robot key points (pointnet-cartesian, D = 3 R).
#pragma once

#include <memory>

#include "learning/network_config.h"

namespace wts::learning {

template <typename T>
struct PointNetEncoding : SceneEncoding<T> {
  const void* owner = nullptr;                 // the model that made it (Score checks)
  VectorX<T> global;                           // (2C) [f_target, f_obstacle]
  std::array<IndexVector, kNumClouds> argmax;  // (C) winning node per channel (-1: empty cloud)
};

template <typename T>
class PointNetModel final : public ModelBase<T> {
 public:
  PointNetModel(const ModelConfig& config, unsigned long long seed);
  std::unique_ptr<Workspace<T>> MakeWorkspace() const override;
  std::unique_ptr<SceneEncoding<T>> Encode(const SceneClouds<T>& clouds, Workspace<T>& ws) const override;
  T Score(const SceneEncoding<T>& encoding, const RobotInput<T>& robot, RobotGradient<T>* grad,
          Workspace<T>& ws) const override;
  T ForwardBackward(const SceneClouds<T>& clouds, std::span<const RobotInput<T>> robots,
                    std::span<const T> labels, T pos_weight, T loss_scale, Eigen::Ref<VectorX<T>> grad_accum,
                    std::vector<T>* logits, Workspace<T>& ws) const override;

  struct Work;

 private:
  void EncodeInto(const SceneClouds<T>& clouds, Work& w, PointNetEncoding<T>& enc) const;
  // Writes u into row `row` of the head input, after the global feature.
  void RobotFeature(const RobotInput<T>& robot, MatrixRM<T>& input, Eigen::Index row) const;

  bool joint_ = true;
  int robot_dim_ = 0;  // D
  CloudEncoderParams encoder_;
  MlpParams head_;
  std::vector<int> robot_nodes_;
};

}  // namespace wts::learning
