// The trainer's data order (paper, Appendix B.2): the validation split by scene, the batches of an epoch and
// the yaw augmentation. Every draw comes from a counter-based stream keyed by (seed, purpose, indices) over
// core/rng.h's mixing, so the order depends neither on the thread count nor on the standard library.
//
// Batches. A batch is batch_size consecutive samples of the epoch's stream: scenes in a shuffled order, each
// scene's samples in a shuffled order. A batch therefore holds a few whole scenes (a scene is split only at
// a batch boundary), and each of its scenes is encoded once per batch.
#pragma once

#include <cstdint>
#include <vector>

#include "learning/model.h"
#include "learning/train_scene.h"

namespace wts::learning {

// The validation split: which scenes are validation scenes (true) for `num_scenes` scenes. A keyed shuffle
// of the scene indices; the first round(fraction * num_scenes) (clamped to [1, num_scenes - 1] when
// fraction > 0 and num_scenes >= 2; 0 scenes when fraction == 0) are validation scenes. Deterministic in
// (seed, num_scenes). Throws InputError for a fraction outside [0, 1) or a split of fewer than 2 scenes.
std::vector<bool> SplitByScene(int num_scenes, double fraction, uint64_t seed);

// The batches of one epoch over `train` (indices into `scenes`): each batch is a list of (scene, sample
// indices) parts, at most batch_size samples in all. Deterministic in (seed, epoch).
struct BatchPart {
  int scene = 0;
  std::vector<int> samples;
};
std::vector<std::vector<BatchPart>> MakeBatches(const std::vector<TrainScene>& scenes,
                                                const std::vector<int>& train, int batch_size, uint64_t seed,
                                                int epoch);

// The yaw augmentation's angle (rad) for `scene` in `epoch`: uniform in [-max_yaw, max_yaw], keyed by
// (seed, epoch, scene) and so independent of threads.
double YawAugmentationAngle(uint64_t seed, int epoch, int scene, double max_yaw);

// The yaw augmentation's turn (TrainOptions::yaw_augmentation): *turned = the clouds turned by `yaw` (rad)
// about the base z axis; each robot input's key points turned in place and its q[0] shifted by yaw.
void TurnAboutBaseZ(const SceneClouds<float>& clouds, double yaw, SceneClouds<float>* turned,
                    std::vector<RobotInput<float>>& robots);

}  // namespace wts::learning
