// Trainer: exact ROC AUC with ties (hand-computed and brute force), the stable weighted BCE, the split by
// scene, the batches, and real training of tiny models: a separable synthetic problem is learnt, the
// parameters do not depend on the thread count, the best checkpoint is what the model holds, bad scenes are
// one clear error.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "learning/batching.h"
#include "learning/metrics.h"
#include "learning/model.h"
#include "learning/trainer.h"

namespace {
namespace fs = std::filesystem;
using namespace wts::learning;

// ---- metrics ---------------------------------------------------------------------------------------------
TEST(RocAuc, HandComputedValues) {
  // 4 positive-negative pairs: (0.35 vs 0.1) yes, (0.35 vs 0.4) no, (0.8 vs both) yes -> 3/4.
  EXPECT_DOUBLE_EQ(*RocAuc({0.1f, 0.4f, 0.35f, 0.8f}, {0, 0, 1, 1}), 0.75);
  EXPECT_DOUBLE_EQ(*RocAuc({0.1f, 0.2f, 0.3f}, {0, 1, 1}), 1.0);
  EXPECT_DOUBLE_EQ(*RocAuc({0.9f, 0.2f, 0.3f}, {1, 0, 0}), 1.0);
  EXPECT_DOUBLE_EQ(*RocAuc({0.1f, 0.2f, 0.3f}, {1, 0, 0}), 0.0);
}

TEST(RocAuc, TiesCountHalf) {
  // Positives {0.5, 0.9}, negatives {0.5, 0.5}: 0.5 vs 0.5 twice -> 2 x 1/2, 0.9 vs both -> 2: 3/4.
  EXPECT_DOUBLE_EQ(*RocAuc({0.5f, 0.5f, 0.5f, 0.9f}, {0, 1, 0, 1}), 0.75);
  // Everything tied: 1/2.
  EXPECT_DOUBLE_EQ(*RocAuc({2.f, 2.f, 2.f, 2.f, 2.f}, {0, 1, 1, 0, 1}), 0.5);
  // Positives {1, 3, 3}, negatives {1, 1, 3}: pairs won: 1 vs {1,1,3}: 0.5+0.5+0 = 1; 3 vs {1,1,3}: 2.5 (x2).
  EXPECT_DOUBLE_EQ(*RocAuc({1.f, 3.f, 3.f, 1.f, 1.f, 3.f}, {1, 1, 1, 0, 0, 0}), 6.0 / 9.0);
}

TEST(RocAuc, MatchesBruteForceWithManyTies) {
  std::vector<float> scores, labels;
  for (int i = 0; i < 301; ++i) {
    scores.push_back(static_cast<float>((i * 7919) % 13));  // 13 distinct values: many ties
    labels.push_back(static_cast<float>(((i * 104729) % 5) < 2));
  }
  double won = 0, pairs = 0;
  for (size_t i = 0; i < scores.size(); ++i)
    for (size_t j = 0; j < scores.size(); ++j)
      if (labels[i] == 1 && labels[j] == 0) {
        pairs += 1;
        won += scores[i] > scores[j] ? 1.0 : scores[i] == scores[j] ? 0.5 : 0.0;
      }
  ASSERT_GT(pairs, 0);
  EXPECT_NEAR(*RocAuc(scores, labels), won / pairs, 1e-12);
}

TEST(RocAuc, UndefinedAndBadInput) {
  EXPECT_FALSE(RocAuc({0.1f, 0.2f}, {1, 1}).has_value());
  EXPECT_FALSE(RocAuc({0.1f, 0.2f}, {0, 0}).has_value());
  EXPECT_FALSE(RocAuc({}, {}).has_value());
  EXPECT_THROW(RocAuc({0.1f}, {0, 1}), std::runtime_error);
  EXPECT_THROW(RocAuc({0.1f, 0.2f}, {0, 2}), std::runtime_error);
  EXPECT_THROW(RocAuc({NAN, 0.2f}, {0, 1}), std::runtime_error);
}

// Hand-computed: scene 0 ranks its one positive first; scene 1 ranks its two positives below its negative,
// and its extra (facing-away) negative, scored lowest, is left out; scene 2 has no positive (top-1 and chance
// only).
TEST(SceneRankingMetrics, HandComputedValuesLeaveExtraSamplesOut) {
  std::vector<TrainScene> scenes(4);
  scenes[0].labels = {1, 0, 0};
  scenes[1].labels = {1, 0, 1, 0};
  scenes[1].extra = {false, false, false, true};
  scenes[2].labels = {0, 0};
  scenes[3].labels = {1};  // not in `which`
  const std::vector<int> which = {0, 1, 2};
  const std::vector<std::vector<float>> logits = {{3, 1, 2}, {0, 5, 1, -9}, {1, 2}};
  EpochStats st;
  SceneRankingMetrics(scenes, which, logits, st);
  EXPECT_EQ(st.val_ranked_scenes, 2);
  ASSERT_TRUE(st.val_scene_auc && st.val_top1 && st.val_top1_chance);
  EXPECT_NEAR(*st.val_scene_auc, 0.5, 1e-12);  // (1 + 0) / 2
  EXPECT_NEAR(*st.val_top1, 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(*st.val_top1_chance, (1.0 / 3.0 + 2.0 / 3.0 + 0.0) / 3.0, 1e-12);
  // Counted, the extra negative would lift scene 1's AUC to 2/4.
  scenes[1].extra.clear();
  EpochStats with_extra;
  SceneRankingMetrics(scenes, which, logits, with_extra);
  EXPECT_NEAR(*with_extra.val_scene_auc, (1.0 + 0.5) / 2.0, 1e-12);
  EXPECT_THROW(SceneRankingMetrics(scenes, {0, 1}, logits, st),
               std::runtime_error);  // 3 logit lists, 2 scenes
}

TEST(MeanBce, WeightedAndStable) {
  const double ln2 = std::log(2.0);
  EXPECT_NEAR(MeanBce({0.0f}, {1}, 2.5), 2.5 * ln2, 1e-12);  // -w log sigmoid(0)
  EXPECT_NEAR(MeanBce({0.0f}, {0}, 2.5), ln2, 1e-12);        // negatives are not weighted
  EXPECT_NEAR(MeanBce({100.0f}, {0}, 1.0), 100.0, 1e-9);     // log(1 - sigmoid(100)) without overflow
  EXPECT_NEAR(MeanBce({-100.0f}, {1}, 3.0), 300.0, 1e-9);
  EXPECT_NEAR(MeanBce({2.0f, -1.0f}, {1, 0}, 1.0),
              0.5 * (std::log1p(std::exp(-2.0)) + std::log1p(std::exp(-1.0))), 1e-9);
  EXPECT_THROW(MeanBce({0.0f}, {}, 1.0), std::runtime_error);
}

// ---- split and batches -------------------------------------------------------------------------------
TEST(SplitByScene, DeterministicInSeedWithTheRequestedFraction) {
  const std::vector<bool> a = SplitByScene(50, 0.2, 7), b = SplitByScene(50, 0.2, 7),
                          c = SplitByScene(50, 0.2, 8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c) << "another seed, another split";
  EXPECT_EQ(std::count(a.begin(), a.end(), true), 10);
  EXPECT_EQ(std::count(c.begin(), c.end(), true), 10);
  const std::vector<bool> none = SplitByScene(50, 0.0, 7);
  EXPECT_EQ(std::count(none.begin(), none.end(), true), 0);
  // At least one scene each side.
  const std::vector<bool> two = SplitByScene(2, 0.01, 1);
  EXPECT_EQ(std::count(two.begin(), two.end(), true), 1);
  const std::vector<bool> most = SplitByScene(3, 0.9, 1);
  EXPECT_EQ(std::count(most.begin(), most.end(), true), 2);
  EXPECT_THROW(SplitByScene(1, 0.2, 1), std::runtime_error);
  EXPECT_THROW(SplitByScene(10, 1.0, 1), std::runtime_error);
}

std::vector<TrainScene> CountingScenes(const std::vector<int>& samples_per_scene) {
  std::vector<TrainScene> scenes(samples_per_scene.size());
  for (size_t i = 0; i < scenes.size(); ++i)
    scenes[i].labels.assign(static_cast<size_t>(samples_per_scene[i]), 0.0f);
  return scenes;
}

TEST(MakeBatches, EveryTrainingSampleOncePerEpochScenesGrouped) {
  const std::vector<TrainScene> scenes = CountingScenes({5, 3, 10, 1, 7, 4});
  const std::vector<int> train = {0, 2, 3, 5};  // 1 and 4 are validation scenes
  const auto batches = MakeBatches(scenes, train, 6, 11, 1);
  std::set<std::pair<int, int>> seen;
  long total = 0;
  for (const auto& batch : batches) {
    long in_batch = 0;
    std::set<int> batch_scenes;
    for (const BatchPart& p : batch) {
      EXPECT_TRUE(std::find(train.begin(), train.end(), p.scene) != train.end())
          << "validation scene " << p.scene;
      EXPECT_TRUE(batch_scenes.insert(p.scene).second) << "a scene appears once per batch (one encoding)";
      for (int s : p.samples)
        EXPECT_TRUE(seen.insert({p.scene, s}).second) << p.scene << ":" << s << " twice";
      in_batch += static_cast<long>(p.samples.size());
    }
    EXPECT_LE(in_batch, 6);
    EXPECT_GT(in_batch, 0);
    total += in_batch;
  }
  EXPECT_EQ(total, 5 + 10 + 1 + 4);
  EXPECT_EQ(batches.size(), 4u) << "full batches except the last (20 samples / 6)";
  EXPECT_EQ(MakeBatches(scenes, train, 6, 11, 1).size(), batches.size());
  // Deterministic in (seed, epoch), reshuffled across epochs.
  auto flat = [](const std::vector<std::vector<BatchPart>>& bs) {
    std::vector<std::pair<int, int>> v;
    for (const auto& b : bs)
      for (const auto& p : b)
        for (int s : p.samples) v.push_back({p.scene, s});
    return v;
  };
  EXPECT_EQ(flat(MakeBatches(scenes, train, 6, 11, 1)), flat(batches));
  EXPECT_NE(flat(MakeBatches(scenes, train, 6, 11, 2)), flat(batches));
}

// ---- training real (tiny) models ---------------------------------------------------------------------
// Synthetic separable problem: a target blob somewhere on a table; the robot's key points are a fixed
// chain whose last point (the "gripper") is 4 cm from the target's centre (label 1) or 40 cm away (label 0),
// in a random direction. Obstacles: a second blob. Deterministic.
struct Lcg {
  uint64_t s;
  double Uniform() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  }
  double Range(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
};

MatrixX3<float> Blob(Lcg& rng, const Eigen::Vector3d& centre, int n, double radius) {
  MatrixX3<float> p(n, 3);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) p(i, k) = static_cast<float>(centre[k] + rng.Range(-radius, radius));
  return p;
}

std::vector<TrainScene> SeparableScenes(int num_scenes, int samples_per_scene, uint64_t seed) {
  Lcg rng{seed};
  std::vector<TrainScene> scenes;
  for (int s = 0; s < num_scenes; ++s) {
    TrainScene scene;
    scene.name = "synthetic:" + std::to_string(s);
    const Eigen::Vector3d target(rng.Range(0.4, 0.8), rng.Range(-0.3, 0.3), rng.Range(0.0, 0.2));
    scene.clouds.target = Blob(rng, target, 40, 0.03);
    scene.clouds.obstacle = Blob(rng, target + Eigen::Vector3d(0.0, 0.25, 0.0), 30, 0.05);
    for (int i = 0; i < samples_per_scene; ++i) {
      const bool positive = (i + s) % 2 == 0;
      Eigen::Vector3d dir(rng.Range(-1, 1), rng.Range(-1, 1), rng.Range(0.2, 1));
      dir.normalize();
      const Eigen::Vector3d gripper = target + (positive ? 0.04 : 0.40) * dir;
      RobotInput<float> robot;
      robot.q = VectorX<float>::Zero(7);
      robot.keypoints.resize(8, 3);
      for (int k = 0; k < 8; ++k) {  // a chain from the base towards the gripper
        const Eigen::Vector3d p = gripper * (k + 1) / 8.0 + Eigen::Vector3d(0, 0, 0.3 * std::sin(k * 0.4));
        robot.keypoints.row(k) = p.cast<float>().transpose();
      }
      robot.keypoints.row(7) = gripper.cast<float>().transpose();
      for (int k = 0; k < 7; ++k) robot.q[k] = static_cast<float>(robot.keypoints(7, k % 3));
      scene.robots.push_back(robot);
      scene.labels.push_back(positive ? 1.0f : 0.0f);
    }
    scenes.push_back(std::move(scene));
  }
  return scenes;
}

ModelConfig TinyConfig(const std::string& architecture) {
  ModelConfig config;
  config.architecture = architecture;
  config.preset = "small";
  config.overrides = {{"max1", 16}, {"K1", 8}, {"max2", 4}, {"K2", 8},
                      {"a", 8},     {"b", 8},  {"C", 16},   {"G", 16}};
  return config;
}

TrainOptions FastOptions(int epochs, int threads) {
  TrainOptions options;
  options.epochs = epochs;
  options.batch_size = 16;
  options.seed = 5;
  options.threads = threads;
  options.adam.lr = 3e-3;
  options.progress = false;
  return options;
}

// The pooled ROC AUC of `model` on the validation scenes of SplitByScene(fraction, seed), recomputed.
double ValidationAuc(const AffordanceModel<float>& model, const std::vector<TrainScene>& scenes,
                     double fraction, uint64_t seed) {
  std::vector<int> val;
  const std::vector<bool> is_val = SplitByScene(static_cast<int>(scenes.size()), fraction, seed);
  for (size_t i = 0; i < scenes.size(); ++i)
    if (is_val[i]) val.push_back(static_cast<int>(i));
  const auto logits = PredictScenes(model, scenes, val, 1);
  std::vector<float> flat, labels;
  for (size_t k = 0; k < val.size(); ++k) {
    flat.insert(flat.end(), logits[k].begin(), logits[k].end());
    const TrainScene& scene = scenes[static_cast<size_t>(val[k])];
    labels.insert(labels.end(), scene.labels.begin(), scene.labels.end());
  }
  return *RocAuc(flat, labels);
}

TEST(Train, LearnsASeparableProblem) {
  const std::vector<TrainScene> scenes = SeparableScenes(30, 8, 1);
  const std::unique_ptr<AffordanceModel<float>> model = MakeModel<float>(TinyConfig("graph"), 3);
  const TrainSummary s = Train(*model, scenes, FastOptions(8, 2));
  ASSERT_EQ(s.epochs.size(), 8u);
  ASSERT_NE(s.best(), nullptr);
  ASSERT_TRUE(s.best()->val_auc.has_value());
  EXPECT_GT(*s.best()->val_auc, 0.9) << s.BriefReport();
  EXPECT_LT(s.epochs.back().train_loss, s.epochs.front().train_loss) << s.BriefReport();
  EXPECT_EQ(s.train_scenes + s.val_scenes, 30);
  EXPECT_EQ(s.val_scenes, 6);
  EXPECT_EQ(s.train_samples + s.val_samples, 240);
  EXPECT_NEAR(s.pos_weight, static_cast<double>(s.train_samples - s.train_positives) / s.train_positives,
              1e-12);
  EXPECT_NEAR(s.majority_accuracy,
              static_cast<double>(std::max(s.val_positives, s.val_samples - s.val_positives)) / s.val_samples,
              1e-12);
  // The model holds the best epoch's parameters: its validation AUC is the best one.
  EXPECT_NEAR(ValidationAuc(*model, scenes, 0.2, 5), *s.best()->val_auc, 1e-12);
}

TEST(Train, ParametersDoNotDependOnThreadCount) {
  const std::vector<TrainScene> scenes = SeparableScenes(12, 5, 2);
  const ModelConfig config = TinyConfig("graph");
  const auto one = MakeModel<float>(config, 9), three = MakeModel<float>(config, 9);
  ASSERT_EQ(one->parameters(), three->parameters());
  const TrainSummary a = Train(*one, scenes, FastOptions(2, 1));
  const TrainSummary b = Train(*three, scenes, FastOptions(2, 3));
  EXPECT_TRUE(one->parameters() == three->parameters()) << "bit-identical parameters for 1 and 3 threads";
  ASSERT_EQ(a.epochs.size(), b.epochs.size());
  for (size_t e = 0; e < a.epochs.size(); ++e) {
    EXPECT_EQ(a.epochs[e].train_loss, b.epochs[e].train_loss);
    EXPECT_EQ(a.epochs[e].val_loss, b.epochs[e].val_loss);
  }
  // ... and training moved them (the comparison could fail).
  EXPECT_FALSE(one->parameters() == MakeModel<float>(config, 9)->parameters());
}

// The turn is a rotation about the base z axis: every point's height and distance from the axis are kept,
// it turns by exactly yaw, q[0] moves by yaw and nothing else of q does.
TEST(TurnAboutBaseZ, RotatesCloudsAndKeyPointsAndShiftsTheFirstJoint) {
  const std::vector<TrainScene> scenes = SeparableScenes(1, 3, 8);
  const TrainScene& s = scenes[0];
  std::vector<RobotInput<float>> robots = s.robots;
  SceneClouds<float> turned;
  const double yaw = 0.4;
  TurnAboutBaseZ(s.clouds, yaw, &turned, robots);
  auto check = [&](const MatrixX3<float>& before, const MatrixX3<float>& after) {
    ASSERT_EQ(after.rows(), before.rows());
    for (Eigen::Index i = 0; i < before.rows(); ++i) {
      const Eigen::Vector3d p = before.row(i).cast<double>().transpose(),
                            t = after.row(i).cast<double>().transpose();
      const Eigen::Vector3d expected = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * p;
      EXPECT_LT((t - expected).norm(), 1e-5) << "row " << i;
      EXPECT_FLOAT_EQ(after(i, 2), before(i, 2));
    }
  };
  check(s.clouds.target, turned.target);
  check(s.clouds.obstacle, turned.obstacle);
  for (size_t r = 0; r < robots.size(); ++r) {
    check(s.robots[r].keypoints, robots[r].keypoints);
    EXPECT_FLOAT_EQ(robots[r].q[0], s.robots[r].q[0] + static_cast<float>(yaw));
    EXPECT_EQ(robots[r].q.tail(6), s.robots[r].q.tail(6));
  }
  TurnAboutBaseZ(s.clouds, 0.0, &turned, robots = s.robots);
  EXPECT_EQ(turned.target, s.clouds.target);
  EXPECT_EQ(robots[1].keypoints, s.robots[1].keypoints);
}

// Yaw augmentation changes what is trained on (the parameters differ from a run without it), is keyed by
// (seed, epoch, scene) so that the thread count does not matter, is recorded, and leaves validation alone.
TEST(Train, YawAugmentationIsDeterministicAndRecorded) {
  const std::vector<TrainScene> scenes = SeparableScenes(12, 5, 2);
  const ModelConfig config = TinyConfig("graph");
  TrainOptions options = FastOptions(2, 1);
  options.yaw_augmentation = 0.5;
  const auto one = MakeModel<float>(config, 9), two = MakeModel<float>(config, 9),
             plain = MakeModel<float>(config, 9);
  const TrainSummary a = Train(*one, scenes, options);
  options.threads = 2;
  Train(*two, scenes, options);
  EXPECT_TRUE(one->parameters() == two->parameters()) << "bit-identical parameters for 1 and 2 threads";
  Train(*plain, scenes, FastOptions(2, 1));
  EXPECT_FALSE(one->parameters() == plain->parameters()) << "the augmentation changed nothing";
  EXPECT_DOUBLE_EQ(options.ToJson().at("yaw_augmentation").get<double>(), 0.5);
  EXPECT_FALSE(FastOptions(2, 1).ToJson().contains("yaw_augmentation"))
      << "off is absent, as before it existed";
  // Validation is never turned: the best epoch's recorded validation AUC is the model's on the scenes as
  // given.
  ASSERT_TRUE(a.best() && a.best()->val_auc);
  EXPECT_NEAR(ValidationAuc(*one, scenes, 0.2, options.seed), *a.best()->val_auc, 1e-12);  // the best epoch
  TrainOptions bad = FastOptions(1, 1);
  bad.yaw_augmentation = -0.1;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("yaw_augmentation"), std::string::npos);
  bad.yaw_augmentation = std::nan("");
  EXPECT_FALSE(bad.IsValid(&why));
}

TEST(Train, SplitIsByScene) {
  const std::vector<TrainScene> scenes = SeparableScenes(10, 3, 4);
  const auto model = MakeModel<float>(TinyConfig("pointnet-cartesian"), 1);
  TrainOptions options = FastOptions(1, 1);
  options.validation_fraction = 0.3;
  const TrainSummary s = Train(*model, scenes, options);
  const std::vector<bool> is_val = SplitByScene(10, 0.3, options.seed);
  EXPECT_EQ(s.val_scenes, 3);
  EXPECT_EQ(s.val_samples, 9) << "whole scenes: 3 scenes x 3 samples";
  EXPECT_EQ(s.train_samples, 21);
  long val_positives = 0;
  for (int i = 0; i < 10; ++i)
    if (is_val[static_cast<size_t>(i)])
      for (float y : scenes[static_cast<size_t>(i)].labels) val_positives += y == 1.0f;
  EXPECT_EQ(s.val_positives, val_positives);
}

// The best epoch is the argmax of the chosen validation metric (ties: the lower loss), and the model holds
// it: with --select scene-auc its within-scene AUC, recomputed, is the best epoch's. With a third of the
// labels flipped the metrics move from epoch to epoch and the two pick different epochs (checked), so a
// selection that ignored the option would fail.
TEST(Train, SelectsTheBestEpochByTheChosenMetric) {
  std::vector<TrainScene> scenes = SeparableScenes(30, 8, 13);
  Lcg flip{2};
  for (TrainScene& scene : scenes)
    for (float& y : scene.labels)
      if (flip.Uniform() < 0.35) y = 1.0f - y;  // label noise: the metrics move from epoch to epoch
  std::vector<int> chosen;
  for (const CheckpointSelection selection : {CheckpointSelection::Auc, CheckpointSelection::SceneAuc}) {
    const auto model = MakeModel<float>(TinyConfig("graph"), 4);
    TrainOptions options = FastOptions(10, 1);
    options.selection = selection;
    const TrainSummary s = Train(*model, scenes, options);
    auto metric = [&](const EpochStats& e) {
      return selection == CheckpointSelection::SceneAuc ? e.val_scene_auc : e.val_auc;
    };
    int expected = 0;
    for (size_t e = 0; e < s.epochs.size(); ++e) {
      const auto m = metric(s.epochs[e]);
      ASSERT_TRUE(m.has_value());
      if (expected == 0) {
        expected = static_cast<int>(e) + 1;
        continue;
      }
      const EpochStats& b = s.epochs[static_cast<size_t>(expected - 1)];
      if (*m > *metric(b) || (*m == *metric(b) && *s.epochs[e].val_loss < *b.val_loss))
        expected = static_cast<int>(e) + 1;
    }
    EXPECT_EQ(s.best_epoch, expected) << ToString(selection) << ": " << s.BriefReport();
    chosen.push_back(s.best_epoch);
    if (selection == CheckpointSelection::SceneAuc) {
      std::vector<int> val;
      const std::vector<bool> is_val = SplitByScene(30, 0.2, options.seed);
      for (int i = 0; i < 30; ++i)
        if (is_val[static_cast<size_t>(i)]) val.push_back(i);
      EpochStats again;
      SceneRankingMetrics(scenes, val, PredictScenes(*model, scenes, val, 1), again);
      EXPECT_NEAR(*again.val_scene_auc, *s.best()->val_scene_auc, 1e-12);
    }
    EXPECT_EQ(options.ToJson()["selection"], ToString(selection));
  }
  EXPECT_NE(chosen[0], chosen[1]) << "the two metrics should disagree on this problem";
  EXPECT_EQ(ParseCheckpointSelection("scene-auc"), CheckpointSelection::SceneAuc);
  EXPECT_THROW(ParseCheckpointSelection("loss"), wts::InputError);
}

TEST(Train, KeepsTheBestCheckpoint) {
  const fs::path path =
      fs::temp_directory_path() / ("wts_trainer_test_" + std::to_string(::getpid()) + ".wtsm");
  const std::vector<TrainScene> scenes = SeparableScenes(10, 4, 3);
  const auto model = MakeModel<float>(TinyConfig("pointnet-joint"), 2);
  TrainOptions options = FastOptions(3, 2);
  options.checkpoint = path.string();
  options.checkpoint_extra = {{"robot", "sawyer"}};
  const TrainSummary s = Train(*model, scenes, options);
  nlohmann::json header;
  const auto loaded = LoadCheckpoint(path.string(), &header);
  EXPECT_TRUE(loaded->parameters() == model->parameters());
  const std::string text = header.dump();
  EXPECT_NE(text.find("\"robot\":\"sawyer\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"best_epoch\":" + std::to_string(s.best_epoch)), std::string::npos) << text;
  EXPECT_NE(text.find("\"batch_size\":16"), std::string::npos) << text;
  fs::remove(path);
}

TEST(Train, BadScenesAndOptionsAreOneClearError) {
  const auto model = MakeModel<float>(TinyConfig("graph"), 1);
  auto expect_error = [&](const std::vector<TrainScene>& scenes, const TrainOptions& options,
                          const std::string& needle) {
    try {
      Train(*model, scenes, options);
      ADD_FAILURE() << "no error, expected " << needle;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  const TrainOptions ok = FastOptions(1, 1);
  std::vector<TrainScene> scenes = SeparableScenes(4, 2, 1);
  scenes[2].clouds.target.resize(0, 3);
  expect_error(scenes, ok, "synthetic:2: empty target cloud");
  scenes = SeparableScenes(4, 2, 1);
  scenes[1].clouds.obstacle(0, 1) = NAN;
  expect_error(scenes, ok, "synthetic:1: non-finite value in the obstacle cloud");
  scenes = SeparableScenes(4, 2, 1);
  scenes[3].labels[1] = 2.0f;
  expect_error(scenes, ok, "synthetic:3: sample 1: label");
  scenes = SeparableScenes(4, 2, 1);
  scenes[0].robots[0].q.resize(6);
  expect_error(scenes, ok, "synthetic:0: sample 0: expected 7 joint values, got 6");
  scenes = SeparableScenes(4, 2, 1);
  for (auto& s : scenes) std::fill(s.labels.begin(), s.labels.end(), 0.0f);
  expect_error(scenes, ok, "0 positives");
  TrainOptions bad = ok;
  bad.batch_size = 0;
  expect_error(SeparableScenes(4, 2, 1), bad, "batch_size 0");
  bad = ok;
  bad.validation_fraction = 1.0;
  expect_error(SeparableScenes(4, 2, 1), bad, "validation_fraction");
  expect_error({}, ok, "no training scenes");
}

TEST(Train, ResumesToTheSameParameters) {
  const fs::path state =
      fs::temp_directory_path() / ("wts_trainer_state_" + std::to_string(::getpid()) + ".wtsm");
  const std::vector<TrainScene> scenes = SeparableScenes(10, 4, 6);
  const ModelConfig config = TinyConfig("graph");
  const auto straight = MakeModel<float>(config, 4);
  const TrainSummary a = Train(*straight, scenes, FastOptions(3, 1));

  TrainOptions first = FastOptions(1, 1);
  first.state = state.string();
  const auto resumed = MakeModel<float>(config, 4);
  Train(*resumed, scenes, first);  // "interrupted" after epoch 1: the state files stay
  ASSERT_TRUE(fs::exists(state));
  TrainOptions rest = FastOptions(3, 2);
  rest.state = state.string();
  const auto fresh = MakeModel<float>(config, 5);  // another initialisation: only the state can match
  const TrainSummary b = Train(*fresh, scenes, rest);
  EXPECT_TRUE(fresh->parameters() == straight->parameters())
      << "resumed training equals the uninterrupted run";
  ASSERT_EQ(b.epochs.size(), 3u);
  for (size_t e = 0; e < 3; ++e) EXPECT_EQ(a.epochs[e].train_loss, b.epochs[e].train_loss) << e;
  EXPECT_EQ(a.best_epoch, b.best_epoch);

  // Other settings are refused, naming the field.
  TrainOptions other = rest;
  other.batch_size = 7;
  try {
    Train(*MakeModel<float>(config, 4), scenes, other);
    ADD_FAILURE() << "resumed with another batch size";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("batch_size"), std::string::npos) << e.what();
  }
  for (const std::string suffix : {"", ".best", ".adam"}) fs::remove(state.string() + suffix);
}

}  // namespace
