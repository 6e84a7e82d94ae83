#include "learning/graph_model.h"

#include "core/error.h"

namespace wts::learning {

namespace {
constexpr int kT = 0, kO = 1, kR = 2;  // node types
}

template <typename T>
struct GraphModel<T>::Work : Workspace<T> {
  CloudEncoderCache<T> encoder;
  GraphEncoding<T> train_encoding;  // ForwardBackward's encoding (reused)
  MatrixN3<T> pos_robot;            // (R, 3)
  // gat1 robot-dependent parts: rel[2][d].XL/B (robot sources), rel[s][2].A (robot destinations), alpha of
  // the five relations involving the robot.
  std::array<std::array<GatRelationCache<T>, kNumNodeTypes>, kNumNodeTypes> rel1;
  std::array<MatrixRM<T>, kNumNodeTypes> pre1, x1;  // (N_t, G) before / after the ReLU
  std::array<MatrixN3<T>, kNumNodeTypes> pos2;      // gat2 positions
  HeteroGatCache<T> gat2;
  AttentionPoolingCache<T> pool;
  // backward
  VectorX<T> dr;
  std::array<MatrixRM<T>, kNumNodeTypes> dx2, dx1;
  MatrixN3<T> dpos_robot;  // (R, 3)
  // gradients of the encoding's static quantities, accumulated over the samples of a scene
  std::array<MatrixRM<T>, kNumClouds> d_out1_static;  // (N_d, G)
  std::array<MatrixRM<T>, kNumClouds> dA_robot_src;   // d A of relation robot -> d, (N_d, G)
  std::array<MatrixRM<T>, kNumClouds> dXL_robot_dst,
      dB_robot_dst;                            // d XL, d B of relation s -> robot, (N_s, G)
  std::array<MatrixRM<T>, kNumClouds> d_feat;  // (N_c, C)
  std::array<std::array<GatRelationCache<T>, kNumClouds>, kNumClouds> static_grad;  // dA, dB, dXL of s -> d
};

template <typename T>
GraphModel<T>::GraphModel(const ModelConfig& config, unsigned long long seed) : ModelBase<T>(config) {
  const NetworkSizes& s = this->sizes_;
  robot_nodes_ = RobotNodes(config);
  const int R = static_cast<int>(robot_nodes_.size());
  auto& store = this->store_;
  encoder_ = RegisterCloudEncoder(store, s);
  gat1_ = RegisterHeteroGat(store, "gat1", {s.C, s.C, R}, s.G, s.position_messages);
  gat2_ = RegisterHeteroGat(store, "gat2", {s.G, s.G, s.G}, s.G, s.position_messages);
  pool_ = RegisterAttentionPooling(store, "pool", s.G, s.G);
  head_ = RegisterLinear(store, "head", s.G, 1);
  store.Initialize(seed);
}

template <typename T>
std::unique_ptr<Workspace<T>> GraphModel<T>::MakeWorkspace() const {
  return std::make_unique<Work>();
}

template <typename T>
static typename GraphModel<T>::Work& AsWork(Workspace<T>& ws) {
  auto* w = dynamic_cast<typename GraphModel<T>::Work*>(&ws);
  if (w == nullptr) throw InternalError("graph model: the workspace was made by another model");
  return *w;
}

template <typename T>
void GraphModel<T>::EncodeInto(const SceneClouds<T>& clouds, Work& w, GraphEncoding<T>& enc) const {
  const T* P = this->store_.data();
  const int G = this->sizes_.G;
  enc.owner = this;
  std::array<MatrixN3<T>, kNumClouds> pos;
  std::array<MatrixRM<T>, kNumClouds> feat;
  CloudEncoderForward(P, encoder_, this->sizes_, clouds, w.encoder, pos, feat);
  for (int c = 0; c < kNumClouds; ++c) {
    enc.pos[c] = pos[c];
    enc.feat[c] = feat[c];
  }
  const int R = static_cast<int>(robot_nodes_.size());
  enc.pos[kR].resize(0, 3);
  enc.feat[kR] = MatrixRM<T>::Identity(R, R);  // one-hot ids
  for (int s = kT; s <= kO; ++s) {
    if (enc.num_nodes(s) == 0) continue;
    for (int d = 0; d < kNumNodeTypes; ++d) {
      GatSourceForward(P, gat1_.rel[s][d], enc.feat[s], enc.pos[s], enc.rel[s][d].XL, enc.rel[s][d].B);
    }
  }
  for (int d = kT; d <= kO; ++d) {
    enc.out1_static[d].setZero(enc.num_nodes(d), G);
    if (enc.num_nodes(d) == 0) continue;
    for (int s = 0; s < kNumNodeTypes; ++s) {
      GatDestinationForward(P, gat1_.rel[s][d], enc.feat[d], enc.pos[d], enc.rel[s][d].A);
    }
    for (int s = kT; s <= kO; ++s) {
      if (enc.num_nodes(s) == 0) continue;
      GatRelationCache<T>& r = enc.rel[s][d];
      GatAttentionForward(P, gat1_.rel[s][d], r.A, r.B, r.XL, r.alpha, enc.out1_static[d], &enc.pos[s],
                          &enc.pos[d]);
    }
  }
}

template <typename T>
std::unique_ptr<SceneEncoding<T>> GraphModel<T>::Encode(const SceneClouds<T>& clouds,
                                                        Workspace<T>& ws) const {
  auto enc = std::make_unique<GraphEncoding<T>>();
  EncodeInto(clouds, AsWork(ws), *enc);
  return enc;
}

template <typename T>
void GraphModel<T>::RobotPositions(const RobotInput<T>& robot, MatrixN3<T>& pos) const {
  const int R_all = this->config_.num_keypoints;
  if (robot.keypoints.rows() != R_all) {
    throw InputError("robot input: expected " + std::to_string(R_all) + " key points, got " +
                     std::to_string(robot.keypoints.rows()));
  }
  if (!robot.keypoints.allFinite()) throw InputError("robot input: non-finite key point");
  pos.resize(static_cast<Eigen::Index>(robot_nodes_.size()), 3);
  for (std::size_t i = 0; i < robot_nodes_.size(); ++i) {
    pos.row(static_cast<Eigen::Index>(i)) =
        robot.keypoints.row(robot_nodes_[i]) * static_cast<T>(this->sizes_.pos_scale);
  }
}

template <typename T>
T GraphModel<T>::RobotForward(const GraphEncoding<T>& enc, Work& w) const {
  const T* P = this->store_.data();
  const int G = this->sizes_.G;
  const MatrixRM<T>& xr = enc.feat[kR];
  const MatrixN3<T>& pr = w.pos_robot;
  // gat1, robot sources and destinations
  GatSourceForward(P, gat1_.rel[kR][kR], xr, pr, w.rel1[kR][kR].XL, w.rel1[kR][kR].B);
  GatDestinationForward(P, gat1_.rel[kR][kR], xr, pr, w.rel1[kR][kR].A);
  for (int c = kT; c <= kO; ++c) {
    if (enc.num_nodes(c) == 0) continue;
    GatSourceForward(P, gat1_.rel[kR][c], xr, pr, w.rel1[kR][c].XL, w.rel1[kR][c].B);
    GatDestinationForward(P, gat1_.rel[c][kR], xr, pr, w.rel1[c][kR].A);
  }
  for (int d = kT; d <= kO; ++d) {
    w.pre1[d] = enc.out1_static[d];
    if (enc.num_nodes(d) == 0) continue;
    GatRelationCache<T>& r = w.rel1[kR][d];  // robot -> d: A from the encoding
    GatAttentionForward(P, gat1_.rel[kR][d], enc.rel[kR][d].A, r.B, r.XL, r.alpha, w.pre1[d], &pr,
                        &enc.pos[d]);
  }
  w.pre1[kR].setZero(xr.rows(), G);
  for (int s = kT; s <= kO; ++s) {
    if (enc.num_nodes(s) == 0) continue;
    GatRelationCache<T>& r = w.rel1[s][kR];  // s -> robot: XL, B from the encoding
    GatAttentionForward(P, gat1_.rel[s][kR], r.A, enc.rel[s][kR].B, enc.rel[s][kR].XL, r.alpha, w.pre1[kR],
                        &enc.pos[s], &pr);
  }
  {
    GatRelationCache<T>& r = w.rel1[kR][kR];
    GatAttentionForward(P, gat1_.rel[kR][kR], r.A, r.B, r.XL, r.alpha, w.pre1[kR], &pr, &pr);
  }
  HeteroGraphInput<T> in2;
  for (int t = 0; t < kNumNodeTypes; ++t) {
    w.x1[t].resize(w.pre1[t].rows(), G);
    w.x1[t] = w.pre1[t].cwiseMax(T(0));
    in2.x[t] = &w.x1[t];
    in2.pos[t] = t == kR ? &pr : &enc.pos[t];
  }
  HeteroGatForward(P, gat2_, in2, w.gat2);
  const std::array<const MatrixRM<T>*, kNumNodeTypes> x2 = {&w.gat2.out[0], &w.gat2.out[1], &w.gat2.out[2]};
  AttentionPoolingForward(P, pool_, x2, w.pool);
  return head_.weight.Of(P).row(0).dot(w.pool.r) + head_.bias.Vec(P)[0];
}

template <typename T>
void GraphModel<T>::RobotBackward(const GraphEncoding<T>& enc, T dlogit, Work& w, T* Gr, bool acc) const {
  const T* P = this->store_.data();
  const int G = this->sizes_.G;
  const MatrixRM<T>& xr = enc.feat[kR];
  const MatrixN3<T>& pr = w.pos_robot;
  // head: logit = w_h . r + b_h
  if (Gr != nullptr) {
    head_.weight.Of(Gr).row(0) += dlogit * w.pool.r.transpose();
    head_.bias.Vec(Gr)[0] += dlogit;
  }
  w.dr = dlogit * head_.weight.Of(P).row(0).transpose();
  const std::array<const MatrixRM<T>*, kNumNodeTypes> x2 = {&w.gat2.out[0], &w.gat2.out[1], &w.gat2.out[2]};
  AttentionPoolingBackward(P, pool_, x2, w.pool, w.dr, Gr, {&w.dx2[0], &w.dx2[1], &w.dx2[2]});
  // gat2 (positions of the cloud nodes are constants; the robot's get gradients)
  HeteroGraphInput<T> in2;
  for (int t = 0; t < kNumNodeTypes; ++t) {
    in2.x[t] = &w.x1[t];
    in2.pos[t] = t == kR ? &pr : &enc.pos[t];
    w.dx1[t].setZero(w.x1[t].rows(), G);
  }
  w.dpos_robot.setZero(pr.rows(), 3);
  HeteroGatBackward(P, gat2_, in2, w.gat2, w.dx2, Gr, {&w.dx1[0], &w.dx1[1], &w.dx1[2]},
                    {static_cast<MatrixN3<T>*>(nullptr), static_cast<MatrixN3<T>*>(nullptr), &w.dpos_robot});
  // ReLU: d pre1 = d x1 [pre1 > 0]   (in place in dx1)
  for (int t = 0; t < kNumNodeTypes; ++t)
    w.dx1[t] = (w.pre1[t].array() > T(0)).select(w.dx1[t].array(), T(0));
  // gat1, the robot relations
  for (int d = kT; d <= kO; ++d) {
    if (enc.num_nodes(d) == 0) continue;
    GatRelationCache<T>& r = w.rel1[kR][d];
    GatAttentionBackward(P, gat1_.rel[kR][d], enc.rel[kR][d].A, r.B, r.XL, r.alpha, w.dx1[d], Gr, r.dA, r.dB,
                         r.dXL, r.scratch, &pr, &enc.pos[d], &w.dpos_robot,
                         static_cast<MatrixN3<T>*>(nullptr));
    GatSourceBackward(P, gat1_.rel[kR][d], xr, pr, r.dXL, r.dB, Gr, static_cast<MatrixRM<T>*>(nullptr),
                      &w.dpos_robot, r.scratch);
    if (acc) {
      w.dA_robot_src[d] += r.dA;
      w.d_out1_static[d] += w.dx1[d];
    }
  }
  for (int s = kT; s <= kO; ++s) {
    if (enc.num_nodes(s) == 0) continue;
    GatRelationCache<T>& r = w.rel1[s][kR];
    GatAttentionBackward(P, gat1_.rel[s][kR], r.A, enc.rel[s][kR].B, enc.rel[s][kR].XL, r.alpha, w.dx1[kR],
                         Gr, r.dA, r.dB, r.dXL, r.scratch, &enc.pos[s], &pr,
                         static_cast<MatrixN3<T>*>(nullptr), &w.dpos_robot);
    GatDestinationBackward(P, gat1_.rel[s][kR], xr, pr, r.dA, Gr, static_cast<MatrixRM<T>*>(nullptr),
                           &w.dpos_robot);
    if (acc) {
      w.dXL_robot_dst[s] += r.dXL;
      w.dB_robot_dst[s] += r.dB;
    }
  }
  {
    GatRelationCache<T>& r = w.rel1[kR][kR];
    GatAttentionBackward(P, gat1_.rel[kR][kR], r.A, r.B, r.XL, r.alpha, w.dx1[kR], Gr, r.dA, r.dB, r.dXL,
                         r.scratch, &pr, &pr, &w.dpos_robot, &w.dpos_robot);
    GatSourceBackward(P, gat1_.rel[kR][kR], xr, pr, r.dXL, r.dB, Gr, static_cast<MatrixRM<T>*>(nullptr),
                      &w.dpos_robot, r.scratch);
    GatDestinationBackward(P, gat1_.rel[kR][kR], xr, pr, r.dA, Gr, static_cast<MatrixRM<T>*>(nullptr),
                           &w.dpos_robot);
  }
}

template <typename T>
void GraphModel<T>::StaticBackward(const GraphEncoding<T>& enc, Work& w, T* Gr) const {
  const T* P = this->store_.data();
  for (int c = kT; c <= kO; ++c) w.d_feat[c].setZero(enc.num_nodes(c), this->sizes_.C);
  // the four static attentions
  for (int d = kT; d <= kO; ++d) {
    if (enc.num_nodes(d) == 0) continue;
    for (int s = kT; s <= kO; ++s) {
      if (enc.num_nodes(s) == 0) continue;
      const GatRelationCache<T>& r = enc.rel[s][d];
      GatRelationCache<T>& g = w.static_grad[s][d];
      GatAttentionBackward(P, gat1_.rel[s][d], r.A, r.B, r.XL, r.alpha, w.d_out1_static[d], Gr, g.dA, g.dB,
                           g.dXL, g.scratch, &enc.pos[s], &enc.pos[d]);
    }
  }
  // source sides of the cloud nodes (into every destination type)
  for (int s = kT; s <= kO; ++s) {
    if (enc.num_nodes(s) == 0) continue;
    for (int d = 0; d < kNumNodeTypes; ++d) {
      if (d != kR && enc.num_nodes(d) == 0) continue;
      const MatrixRM<T>& dXL = d == kR ? w.dXL_robot_dst[s] : w.static_grad[s][d].dXL;
      const MatrixRM<T>& dB = d == kR ? w.dB_robot_dst[s] : w.static_grad[s][d].dB;
      GatSourceBackward(P, gat1_.rel[s][d], enc.feat[s], enc.pos[s], dXL, dB, Gr, &w.d_feat[s],
                        static_cast<MatrixN3<T>*>(nullptr),
                        w.static_grad[s][d < kR ? d : 0].scratch);  // tmp is (N_s, G) for every d
    }
  }
  // destination sides of the cloud nodes (from every source type)
  for (int d = kT; d <= kO; ++d) {
    if (enc.num_nodes(d) == 0) continue;
    for (int s = 0; s < kNumNodeTypes; ++s) {
      if (s != kR && enc.num_nodes(s) == 0) continue;
      const MatrixRM<T>& dA = s == kR ? w.dA_robot_src[d] : w.static_grad[s][d].dA;
      GatDestinationBackward(P, gat1_.rel[s][d], enc.feat[d], enc.pos[d], dA, Gr, &w.d_feat[d],
                             static_cast<MatrixN3<T>*>(nullptr));
    }
  }
  CloudEncoderBackward(P, encoder_, w.encoder, w.d_feat, Gr);
}

template <typename T>
T GraphModel<T>::Score(const SceneEncoding<T>& encoding, const RobotInput<T>& robot, RobotGradient<T>* grad,
                       Workspace<T>& ws) const {
  const auto* enc = dynamic_cast<const GraphEncoding<T>*>(&encoding);
  if (enc == nullptr || enc->owner != this) {
    throw InternalError("graph model: the scene encoding was made by another model");
  }
  Work& w = AsWork(ws);
  RobotPositions(robot, w.pos_robot);
  const T logit = RobotForward(*enc, w);
  if (grad != nullptr) {
    RobotBackward(*enc, T(1), w, nullptr, false);
    grad->dlogit_dq.setZero(this->config_.dof);
    grad->dlogit_dkeypoints.setZero(this->config_.num_keypoints, 3);
    for (std::size_t i = 0; i < robot_nodes_.size(); ++i) {
      grad->dlogit_dkeypoints.row(robot_nodes_[i]) +=
          w.dpos_robot.row(static_cast<Eigen::Index>(i)) * static_cast<T>(this->sizes_.pos_scale);
    }
  }
  return logit;
}

template <typename T>
T GraphModel<T>::ForwardBackward(const SceneClouds<T>& clouds, std::span<const RobotInput<T>> robots,
                                 std::span<const T> labels, T pos_weight, T loss_scale,
                                 Eigen::Ref<VectorX<T>> grad_accum, std::vector<T>* logits,
                                 Workspace<T>& ws) const {
  ValidateTrainingBatch(robots.size(), labels, pos_weight, loss_scale, grad_accum.size(),
                        this->store_.size());
  Work& w = AsWork(ws);
  GraphEncoding<T>& enc = w.train_encoding;
  EncodeInto(clouds, w, enc);
  const int G = this->sizes_.G;
  for (int c = kT; c <= kO; ++c) {
    w.d_out1_static[c].setZero(enc.num_nodes(c), G);
    w.dA_robot_src[c].setZero(enc.num_nodes(c), G);
    w.dXL_robot_dst[c].setZero(enc.num_nodes(c), G);
    w.dB_robot_dst[c].setZero(enc.num_nodes(c), G);
  }
  if (logits != nullptr) logits->resize(robots.size());
  T* Gr = grad_accum.data();
  T total = 0;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    RobotPositions(robots[i], w.pos_robot);
    const T z = RobotForward(enc, w);
    T dz = 0;
    total += BceWithLogits(z, labels[i], pos_weight, &dz);
    if (logits != nullptr) (*logits)[i] = z;
    RobotBackward(enc, loss_scale * dz, w, Gr, true);
  }
  if (!robots.empty()) StaticBackward(enc, w, Gr);
  return total;
}

template class GraphModel<float>;
template class GraphModel<double>;

}  // namespace wts::learning
