// Split, batches and yaw augmentation (batching.h).
#include "learning/batching.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <utility>

#include "core/error.h"
#include "core/rng.h"

namespace wts::learning {
namespace {

// Counter-based stream: draw k is Mix64(key + golden * k); Fisher-Yates with a multiply-shift bounded draw.
class Stream {
 public:
  explicit Stream(uint64_t key) : key_(key) {}
  uint64_t Next() { return Mix64(key_ + 0x9E3779B97F4A7C15ull * ++count_); }
  double Unit() { return ToUnit(Next()); }  // uniform in [0, 1)
  size_t Below(size_t n) {                  // uniform in [0, n) up to a 2^-64 bias
    return static_cast<size_t>((static_cast<unsigned __int128>(Next()) * n) >> 64);
  }
  template <typename T>
  void Shuffle(std::vector<T>* v) {
    for (size_t i = v->size(); i > 1; --i) std::swap((*v)[i - 1], (*v)[Below(i)]);
  }

 private:
  uint64_t key_, count_ = 0;
};
constexpr uint64_t kPurposeSplit = 0x5917, kPurposeScenes = 0x5CE2E5, kPurposeSamples = 0x5A3F1E,
                   kPurposeYaw = 0x9A3;

}  // namespace

std::vector<bool> SplitByScene(int num_scenes, double fraction, uint64_t seed) {
  if (num_scenes < 0) throw InternalError("SplitByScene: num_scenes " + std::to_string(num_scenes) + " < 0");
  if (!(fraction >= 0.0 && fraction < 1.0))
    throw InputError("validation_fraction " + std::to_string(fraction) + ": expected [0, 1)");
  std::vector<bool> val(static_cast<size_t>(num_scenes), false);
  if (fraction == 0.0 || num_scenes == 0) return val;
  if (num_scenes < 2)
    throw InputError("a validation split needs at least 2 scenes, got " + std::to_string(num_scenes));
  const int n_val = std::clamp(static_cast<int>(std::lround(fraction * num_scenes)), 1, num_scenes - 1);
  std::vector<int> order(static_cast<size_t>(num_scenes));
  std::iota(order.begin(), order.end(), 0);
  Stream(StreamKey({seed, kPurposeSplit, static_cast<uint64_t>(num_scenes)})).Shuffle(&order);
  for (int k = 0; k < n_val; ++k) val[static_cast<size_t>(order[static_cast<size_t>(k)])] = true;
  return val;
}

std::vector<std::vector<BatchPart>> MakeBatches(const std::vector<TrainScene>& scenes,
                                                const std::vector<int>& train, int batch_size, uint64_t seed,
                                                int epoch) {
  if (batch_size < 1) throw InputError("batch_size " + std::to_string(batch_size) + ": expected at least 1");
  std::vector<int> order = train;
  Stream(StreamKey({seed, kPurposeScenes, static_cast<uint64_t>(epoch)})).Shuffle(&order);
  std::vector<std::vector<BatchPart>> batches;
  std::vector<BatchPart> batch;
  int in_batch = 0;
  for (int scene : order) {
    std::vector<int> samples(scenes[static_cast<size_t>(scene)].labels.size());
    std::iota(samples.begin(), samples.end(), 0);
    Stream(StreamKey({seed, kPurposeSamples, static_cast<uint64_t>(epoch), static_cast<uint64_t>(scene)}))
        .Shuffle(&samples);
    for (size_t i = 0; i < samples.size();) {
      const size_t take = std::min(samples.size() - i, static_cast<size_t>(batch_size - in_batch));
      batch.push_back({scene, std::vector<int>(samples.begin() + static_cast<long>(i),
                                               samples.begin() + static_cast<long>(i + take))});
      in_batch += static_cast<int>(take);
      i += take;
      if (in_batch == batch_size) {
        batches.push_back(std::move(batch));
        batch.clear();
        in_batch = 0;
      }
    }
  }
  if (!batch.empty()) batches.push_back(std::move(batch));
  return batches;
}

double YawAugmentationAngle(uint64_t seed, int epoch, int scene, double max_yaw) {
  Stream draw(StreamKey({seed, kPurposeYaw, static_cast<uint64_t>(epoch), static_cast<uint64_t>(scene)}));
  return (2.0 * draw.Unit() - 1.0) * max_yaw;
}

void TurnAboutBaseZ(const SceneClouds<float>& clouds, double yaw, SceneClouds<float>* turned,
                    std::vector<RobotInput<float>>& robots) {
  Eigen::Matrix3f R_T = Eigen::Matrix3f::Identity();  // rows are points: p' = p R^T
  const float c = static_cast<float>(std::cos(yaw)), s = static_cast<float>(std::sin(yaw));
  R_T(0, 0) = c;
  R_T(0, 1) = s;
  R_T(1, 0) = -s;
  R_T(1, 1) = c;
  turned->target.noalias() = clouds.target * R_T;
  turned->obstacle.noalias() = clouds.obstacle * R_T;
  for (RobotInput<float>& r : robots) {  // row by row: fixed-size products, no temporary matrix
    for (Eigen::Index k = 0; k < r.keypoints.rows(); ++k) {
      const Eigen::RowVector3f p = r.keypoints.row(k);
      r.keypoints.row(k).noalias() = p * R_T;
    }
    if (r.q.size() > 0) r.q[0] += static_cast<float>(yaw);
  }
}

}  // namespace wts::learning
