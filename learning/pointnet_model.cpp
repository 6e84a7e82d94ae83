#include "learning/pointnet_model.h"

#include "core/error.h"
#include "learning/attention_pooling.h"  // BceWithLogits

namespace wts::learning {

template <typename T>
struct PointNetModel<T>::Work : Workspace<T> {
  CloudEncoderCache<T> encoder;
  PointNetEncoding<T> train_encoding;
  std::array<MatrixN3<T>, kNumClouds> pos;
  std::array<MatrixRM<T>, kNumClouds> feat;
  MlpCache<T> head;                            // input (S, 2C + D)
  MatrixRM<T> dy, dx;                          // (S, 1), (S, 2C + D)
  std::array<MatrixRM<T>, kNumClouds> d_feat;  // (M2, C)
};

template <typename T>
PointNetModel<T>::PointNetModel(const ModelConfig& config, unsigned long long seed) : ModelBase<T>(config) {
  const NetworkSizes& s = this->sizes_;
  joint_ = config.architecture == "pointnet-joint";
  robot_nodes_ = RobotNodes(config);
  robot_dim_ = joint_ ? config.dof : 3 * static_cast<int>(robot_nodes_.size());
  encoder_ = RegisterCloudEncoder(this->store_, s);
  head_ = RegisterMlp(this->store_, "head", {2 * s.C + robot_dim_, s.G, s.G, 1});
  this->store_.Initialize(seed);
}

template <typename T>
std::unique_ptr<Workspace<T>> PointNetModel<T>::MakeWorkspace() const {
  return std::make_unique<Work>();
}

template <typename T>
static typename PointNetModel<T>::Work& AsPointNetWork(Workspace<T>& ws) {
  auto* w = dynamic_cast<typename PointNetModel<T>::Work*>(&ws);
  if (w == nullptr) throw InternalError("pointnet model: the workspace was made by another model");
  return *w;
}

template <typename T>
void PointNetModel<T>::EncodeInto(const SceneClouds<T>& clouds, Work& w, PointNetEncoding<T>& enc) const {
  const int C = this->sizes_.C;
  enc.owner = this;
  CloudEncoderForward(this->store_.data(), encoder_, this->sizes_, clouds, w.encoder, w.pos, w.feat);
  enc.global.setZero(2 * C);
  for (int c = 0; c < kNumClouds; ++c) {
    enc.argmax[c].setConstant(C, -1);
    const MatrixRM<T>& f = w.feat[c];  // (M2, C)
    if (f.rows() == 0) continue;
    for (int ch = 0; ch < C; ++ch) {
      Eigen::Index best = 0;
      enc.global[c * C + ch] = f.col(ch).maxCoeff(&best);  // first maximum
      enc.argmax[c][ch] = static_cast<int>(best);
    }
  }
}

template <typename T>
std::unique_ptr<SceneEncoding<T>> PointNetModel<T>::Encode(const SceneClouds<T>& clouds,
                                                           Workspace<T>& ws) const {
  auto enc = std::make_unique<PointNetEncoding<T>>();
  EncodeInto(clouds, AsPointNetWork(ws), *enc);
  return enc;
}

template <typename T>
void PointNetModel<T>::RobotFeature(const RobotInput<T>& robot, MatrixRM<T>& input, Eigen::Index row) const {
  const Eigen::Index off = 2 * this->sizes_.C;
  if (joint_) {
    if (robot.q.size() != this->config_.dof) {
      throw InputError("robot input: expected " + std::to_string(this->config_.dof) + " joint values, got " +
                       std::to_string(robot.q.size()));
    }
    if (!robot.q.allFinite()) throw InputError("robot input: non-finite joint value");
    input.block(row, off, 1, robot_dim_) = robot.q.transpose();
    return;
  }
  if (robot.keypoints.rows() != this->config_.num_keypoints) {
    throw InputError("robot input: expected " + std::to_string(this->config_.num_keypoints) +
                     " key points, got " + std::to_string(robot.keypoints.rows()));
  }
  if (!robot.keypoints.allFinite()) throw InputError("robot input: non-finite key point");
  for (std::size_t i = 0; i < robot_nodes_.size(); ++i) {
    input.block(row, off + 3 * static_cast<Eigen::Index>(i), 1, 3) =
        robot.keypoints.row(robot_nodes_[i]) * static_cast<T>(this->sizes_.pos_scale);
  }
}

template <typename T>
T PointNetModel<T>::Score(const SceneEncoding<T>& encoding, const RobotInput<T>& robot,
                          RobotGradient<T>* grad, Workspace<T>& ws) const {
  const auto* enc = dynamic_cast<const PointNetEncoding<T>*>(&encoding);
  if (enc == nullptr || enc->owner != this) {
    throw InternalError("pointnet model: the scene encoding was made by another model");
  }
  Work& w = AsPointNetWork(ws);
  const T* P = this->store_.data();
  const Eigen::Index off = 2 * this->sizes_.C;
  w.head.input.resize(1, off + robot_dim_);
  w.head.input.block(0, 0, 1, off) = enc->global.transpose();
  RobotFeature(robot, w.head.input, 0);
  MlpForward(P, head_, w.head);
  const T logit = w.head.output()(0, 0);
  if (grad != nullptr) {
    w.dy.setOnes(1, 1);
    MlpBackward(P, head_, w.head, w.dy, static_cast<T*>(nullptr), &w.dx);
    grad->dlogit_dq.setZero(this->config_.dof);
    grad->dlogit_dkeypoints.setZero(this->config_.num_keypoints, 3);
    if (joint_) {
      grad->dlogit_dq = w.dx.block(0, off, 1, robot_dim_).transpose();
    } else {
      for (std::size_t i = 0; i < robot_nodes_.size(); ++i) {
        grad->dlogit_dkeypoints.row(robot_nodes_[i]) +=
            w.dx.block(0, off + 3 * static_cast<Eigen::Index>(i), 1, 3) *
            static_cast<T>(this->sizes_.pos_scale);
      }
    }
  }
  return logit;
}

template <typename T>
T PointNetModel<T>::ForwardBackward(const SceneClouds<T>& clouds, std::span<const RobotInput<T>> robots,
                                    std::span<const T> labels, T pos_weight, T loss_scale,
                                    Eigen::Ref<VectorX<T>> grad_accum, std::vector<T>* logits,
                                    Workspace<T>& ws) const {
  ValidateTrainingBatch(robots.size(), labels, pos_weight, loss_scale, grad_accum.size(),
                        this->store_.size());
  Work& w = AsPointNetWork(ws);
  PointNetEncoding<T>& enc = w.train_encoding;
  EncodeInto(clouds, w, enc);
  const T* P = this->store_.data();
  T* Gr = grad_accum.data();
  const int C = this->sizes_.C;
  const Eigen::Index off = 2 * C;
  const Eigen::Index S = static_cast<Eigen::Index>(robots.size());
  if (logits != nullptr) logits->resize(robots.size());
  if (S == 0) return T(0);
  // all samples of the scene as one batch through the head: (S, 2C + D)
  w.head.input.resize(S, off + robot_dim_);
  for (Eigen::Index i = 0; i < S; ++i) {
    w.head.input.block(i, 0, 1, off) = enc.global.transpose();
    RobotFeature(robots[static_cast<std::size_t>(i)], w.head.input, i);
  }
  MlpForward(P, head_, w.head);
  w.dy.resize(S, 1);
  T total = 0;
  for (Eigen::Index i = 0; i < S; ++i) {
    const T z = w.head.output()(i, 0);
    T dz = 0;
    total += BceWithLogits(z, labels[static_cast<std::size_t>(i)], pos_weight, &dz);
    w.dy(i, 0) = loss_scale * dz;
    if (logits != nullptr) (*logits)[static_cast<std::size_t>(i)] = z;
  }
  MlpBackward(P, head_, w.head, w.dy, Gr, &w.dx);
  // global max: d feat[c](argmax, ch) += sum_s d input(s, c C + ch)
  for (int c = 0; c < kNumClouds; ++c) {
    w.d_feat[c].setZero(w.feat[c].rows(), C);
    if (w.feat[c].rows() == 0) continue;
    for (int ch = 0; ch < C; ++ch) w.d_feat[c](enc.argmax[c][ch], ch) += w.dx.col(c * C + ch).sum();
  }
  CloudEncoderBackward(P, encoder_, w.encoder, w.d_feat, Gr);
  return total;
}

template class PointNetModel<float>;
template class PointNetModel<double>;

}  // namespace wts::learning
