// The `graph` and `graph-eef` models (docs/network.md): SA nodes of both clouds + one robot node per key
// point (one-hot id), gat1 -> ReLU -> gat2 -> attention pooling -> head.
//
// Split for deployment: Encode computes the set abstraction and, for gat1, everything that does not depend
// on the robot (xL, B of target/obstacle sources, A of target/obstacle destinations, and the four
// target/obstacle relations' outputs). Score runs the five relations that involve the robot, gat2, pooling
// and the head. Training uses the same split: the robot part runs forward/backward per sample and
// accumulates gradients into the encoding's quantities, then one backward runs through the static part.
#pragma once

#include <memory>

#include "learning/attention_pooling.h"
#include "learning/network_config.h"

namespace wts::learning {

template <typename T>
struct GraphEncoding : SceneEncoding<T> {
  const void* owner = nullptr;                  // the model that made it (Score checks)
  std::array<MatrixN3<T>, kNumNodeTypes> pos;   // node positions (N_t, 3); robot: unused
  std::array<MatrixRM<T>, kNumNodeTypes> feat;  // node features (N_t, C); robot: one-hot (R, R)
  // gat1 static parts: rel[s][d].XL/B for s in {target, obstacle}; rel[s][d].A for d in {target, obstacle};
  // rel[s][d].alpha for s, d both in {target, obstacle}.
  std::array<std::array<GatRelationCache<T>, kNumNodeTypes>, kNumNodeTypes> rel;
  std::array<MatrixRM<T>, kNumClouds> out1_static;  // (N_d, G): sum of the static relations into d (+ biases)
  int num_nodes(int t) const { return static_cast<int>(t == 2 ? feat[2].rows() : pos[t].rows()); }
};

template <typename T>
class GraphModel final : public ModelBase<T> {
 public:
  GraphModel(const ModelConfig& config, unsigned long long seed);
  std::unique_ptr<Workspace<T>> MakeWorkspace() const override;
  std::unique_ptr<SceneEncoding<T>> Encode(const SceneClouds<T>& clouds, Workspace<T>& ws) const override;
  T Score(const SceneEncoding<T>& encoding, const RobotInput<T>& robot, RobotGradient<T>* grad,
          Workspace<T>& ws) const override;
  T ForwardBackward(const SceneClouds<T>& clouds, std::span<const RobotInput<T>> robots,
                    std::span<const T> labels, T pos_weight, T loss_scale, Eigen::Ref<VectorX<T>> grad_accum,
                    std::vector<T>* logits, Workspace<T>& ws) const override;

  struct Work;  // the workspace (graph_model.cpp)

 private:
  void EncodeInto(const SceneClouds<T>& clouds, Work& w, GraphEncoding<T>& enc) const;
  void RobotPositions(const RobotInput<T>& robot, MatrixN3<T>& pos) const;
  T RobotForward(const GraphEncoding<T>& enc, Work& w) const;
  // dlogit -> w.dpos_robot; parameter gradients into G (nullptr = none); when accumulate_encoding, the
  // gradients of the encoding's static quantities are accumulated into w's encoding-gradient buffers.
  void RobotBackward(const GraphEncoding<T>& enc, T dlogit, Work& w, T* G, bool accumulate_encoding) const;
  void StaticBackward(const GraphEncoding<T>& enc, Work& w, T* G) const;

  CloudEncoderParams encoder_;
  HeteroGatParams gat1_, gat2_;
  AttentionPoolingParams pool_;
  LinearParams head_;
  std::vector<int> robot_nodes_;
};

}  // namespace wts::learning
