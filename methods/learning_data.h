#pragma once
// From rollout datasets and scenes to the affordance model's inputs (learning/model.h), for `wts train` and
// `wts score`.
//
// Frames. Datasets store clouds in the world frame W (sim/dataset.h); the model's inputs are in the robot
// base frame B (learning/model.h). The robot stands at X_WB = RobotBasePose() in every generated scene
// (collect and eval place it there; it is not stored in the dataset), so p_B = X_WB^-1 p_W. Key points come
// from geometry's forward kinematics of a model whose X_WB is the identity (LearningRobot), i.e. directly
// in B. The graph models only see relative positions, but pointnet-cartesian reads the key points
// themselves: B keeps them the same whatever the table's placement in W.
//
// Scenes without target points (the head camera saw no target; CollectScene then stores only facing-away
// negatives) are SKIPPED, counted in LearningData::skipped_scenes / skipped_samples and reported by the
// caller: the model needs N_t >= 1 and such a scene says nothing about where to start.
//
// Errors: InputError, one line naming the file and what is wrong (another skill than expected, skills or
// robots mixed across files, an unknown robot, no scenes / no samples, a non-finite point, a truncated or
// unfinished file via DatasetReader).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "geometry/scene.h"
#include "learning/model.h"
#include "learning/train_scene.h"
#include "robot/kinematics.h"
#include "robot/robot_model.h"
#include "robot/robot_source.h"

namespace wts {

// The robot key point sets a model can be trained with (`wts train --keypoints`, recorded in the checkpoint
// header's extra "keypoints"): "links", the links' centres of mass (the paper's 8), and "links+gripper",
// those and the three of RobotOptions::gripper_keypoints (tool point, open fingertips; docs/network.md).
inline constexpr const char* kDefaultKeypoints = "links";
// The robot options that give `set`'s key points. InputError "<what> <set>: expected links or links+gripper".
RobotOptions KeypointSetOptions(const std::string& set, const std::string& what = "--keypoints");

// RobotModel::Shipped(name, options) with X_WB = identity: FK results are in the base frame B. Throws
// InputError for an unknown name.
RobotModel LearningRobot(const std::string& name, const RobotOptions& options = {});

// A checkpoint named by --model: the model and its header's "extra" (what `wts train` recorded).
struct ModelFile {
  std::string path;
  std::unique_ptr<learning::AffordanceModel<float>> model;
  nlohmann::json extra = nlohmann::json::object();
  std::string Field(const char* key) const;  // a string field of extra, "" when absent
  // The robot options of the key points it was trained with (extra "keypoints"; "links" when absent: a
  // checkpoint without the field was trained on the links). InputError "--model PATH: keypoints <set>:
  // expected ..." for an unknown set.
  RobotOptions KeypointOptions() const;
};
// InputError "<option>: empty file name" or "<option> PATH: the file name is not valid UTF-8" (the names
// are written into JSON: summaries, checkpoint headers).
void CheckFileNameText(const std::string& path, const std::string& option);
// InputError "--model PATH: no such file" or "--model: <why>" for a file that is not a checkpoint.
ModelFile LoadModelFile(const std::string& path);
// InputError naming the file unless the model reads robot's joints and key points.
void CheckModelFitsRobot(const std::string& path, const learning::AffordanceModel<float>& model,
                         const RobotModel& robot);
// The checkpoint a method runs with (eval --method ours, demo) and the robot it runs on: LoadModelFile, the
// robot LoadRobot(robot, file.KeypointOptions()), then the header's skill and robot (when recorded) must be
// `skill` and the robot's name, and CheckModelFitsRobot. InputError otherwise.
struct MethodModel {
  RobotModel robot;
  std::unique_ptr<learning::AffordanceModel<float>> model;
};
MethodModel LoadMethodModel(const std::string& path, const std::string& skill, const RobotSource& robot);

// p_B = X_WB^-1 p_W for X_WB = RobotBasePose(); (N, 3).
learning::MatrixX3<float> WorldToBase(const std::vector<Eigen::Vector3f>& p_W);

// q and the key points of q (R_all, 3) in B (model.X_WB must be the identity; data is scratch). Throws
// InputError for a q of the wrong length or with a non-finite value.
template <typename T>
learning::RobotInput<T> MakeRobotInput(const RobotModel& model_B, RobotData* data, const Eigen::VectorXd& q);

// Indices into model.keypoints() of the gripper's key points (RobotModel::GripperKeypoints()), for graph-eef.
std::vector<int> GripperKeypointIndices(const RobotModel& model);

struct LearningData {
  std::string skill, robot;
  int nq = 0;
  int num_keypoints = 0;
  std::string keypoints = kDefaultKeypoints;  // the key point set
  std::vector<std::string> files;
  std::vector<uint64_t> fingerprints;  // DatasetFingerprint of each file
  std::vector<learning::TrainScene> scenes;
  long samples = 0, positives = 0;  // over the kept scenes
  int skipped_scenes = 0;           // without target points (see above)
  long skipped_samples = 0;
  nlohmann::json ToJson() const;  // files, fingerprints (16 hex digits), counts (not the scenes)
};

// Reads every scene of every file (in order: file, then scene index). `skill` must match every file's
// header skill ("" = take the first file's, the others must agree).
// `keypoints`: the key point set (KeypointSetOptions) the robot inputs are computed with.
LearningData LoadLearningData(const std::vector<std::string>& files, const std::string& skill,
                              const std::string& keypoints = kDefaultKeypoints);

// The model's clouds for a scene observed exactly as at the start of an episode (sim/episode.h ObserveScene
// with DefaultEpisodeOptions(env, task): head + wrist views, kinect noise, segmentation distortion), voxel
// down-sampled like a dataset (CollectOptions::dataset_voxel), target = target points, obstacle = obstacle +
// structure points, in B. `key` seeds the noise and the wrist view. Throws InputError if no target is seen.
learning::SceneClouds<float> ObserveSceneClouds(const Scene& scene, const std::string& robot, uint64_t key);

}  // namespace wts
