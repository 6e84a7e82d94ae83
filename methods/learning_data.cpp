// Rollout datasets and scenes -> model inputs (see learning_data.h).
#include "methods/learning_data.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "core/utf8.h"
#include "methods/ours.h"
#include "perception/point_cloud.h"
#include "sim/dataset.h"
#include "sim/episode.h"
#include "sim/execution.h"

namespace wts {

RobotOptions KeypointSetOptions(const std::string& set, const std::string& what) {
  if (set != "links" && set != "links+gripper")
    throw InputError(what + " " + set + ": expected links or links+gripper");
  RobotOptions options;
  options.gripper_keypoints = set == "links+gripper";
  return options;
}

RobotModel LearningRobot(const std::string& name, const RobotOptions& options) {
  RobotModel model = RobotModel::Shipped(name, options);  // InputError for an unknown name
  model.X_WB = Isometry3::Identity();                     // FK in the base frame B
  return model;
}

std::string ModelFile::Field(const char* key) const {
  return extra.is_object() && extra.contains(key) && extra[key].is_string() ? extra[key].get<std::string>()
                                                                            : std::string();
}

RobotOptions ModelFile::KeypointOptions() const {
  const std::string set = Field("keypoints");
  return KeypointSetOptions(set.empty() ? std::string(kDefaultKeypoints) : set,
                            "--model " + path + ": keypoints");
}

void CheckFileNameText(const std::string& path, const std::string& option) {
  if (path.empty()) throw InputError(option + ": empty file name");
  if (!IsUtf8(path)) throw InputError(option + " " + path + ": the file name is not valid UTF-8");
}

ModelFile LoadModelFile(const std::string& path) {
  CheckFileNameText(path, "--model");
  if (!std::filesystem::is_regular_file(path)) throw InputError("--model " + path + ": no such file");
  ModelFile f;
  f.path = path;
  nlohmann::json header;
  try {
    f.model = learning::LoadCheckpoint(path, &header);
  } catch (const std::exception& e) {
    throw InputError(std::string("--model: ") + e.what());
  }
  if (header.contains("extra")) f.extra = header["extra"];
  return f;
}

void CheckModelFitsRobot(const std::string& path, const learning::AffordanceModel<float>& model,
                         const RobotModel& robot) {
  if (model.config().dof != robot.nq() ||
      model.config().num_keypoints != static_cast<int>(robot.keypoints().size()))
    throw InputError("--model " + path + ": made for " + std::to_string(model.config().dof) + " joints and " +
                     std::to_string(model.config().num_keypoints) + " key points, robot " + robot.name() +
                     " has " + std::to_string(robot.nq()) + " and " +
                     std::to_string(robot.keypoints().size()));
}

MethodModel LoadMethodModel(const std::string& path, const std::string& skill,
                            const RobotSource& robot_args) {
  ModelFile file = LoadModelFile(path);
  MethodModel m{LoadRobot(robot_args, file.KeypointOptions()), nullptr};
  const RobotModel& robot = m.robot;
  const std::string trained_skill = file.Field("skill"), robot_name = file.Field("robot");
  if (!trained_skill.empty() && trained_skill != skill)
    throw InputError("--model " + path + ": trained for skill " + trained_skill + ", this run's --skill is " +
                     skill);
  if (!robot_name.empty() && robot_name != robot.name())
    throw InputError("--model " + path + ": trained for robot " + robot_name + ", this run's robot is " +
                     robot.name());
  CheckModelFitsRobot(path, *file.model, robot);
  m.model = std::move(file.model);
  return m;
}

learning::MatrixX3<float> WorldToBase(const std::vector<Eigen::Vector3f>& p_W) {
  return ToBaseFrame(p_W, RobotBasePose());
}

template <typename T>
learning::RobotInput<T> MakeRobotInput(const RobotModel& model_B, RobotData* data, const Eigen::VectorXd& q) {
  model_B.CheckConfiguration(q);  // InputError("expected 7 joint values, got 6") / non-finite
  ForwardKinematics(model_B, data, q);
  learning::RobotInput<T> in;
  in.q = q.cast<T>();                                               // (nq)
  in.keypoints = data->keypoints_W.transpose().template cast<T>();  // (R_all, 3), W = B here
  return in;
}
template learning::RobotInput<float> MakeRobotInput<float>(const RobotModel&, RobotData*,
                                                           const Eigen::VectorXd&);
template learning::RobotInput<double> MakeRobotInput<double>(const RobotModel&, RobotData*,
                                                             const Eigen::VectorXd&);

std::vector<int> GripperKeypointIndices(const RobotModel& model) {
  std::vector<int> indices;
  const std::vector<KeyPoint>& all = model.keypoints();
  for (const KeyPoint& g : model.GripperKeypoints())
    for (size_t k = 0; k < all.size(); ++k)
      if (all[k].link == g.link && all[k].p_L == g.p_L) indices.push_back(static_cast<int>(k));
  std::sort(indices.begin(), indices.end());
  indices.erase(std::unique(indices.begin(), indices.end()), indices.end());
  if (indices.empty()) throw InputError(model.source() + ": the robot has no gripper key points (graph-eef)");
  return indices;
}

namespace {
std::string Hex(uint64_t x) {
  char buf[19];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(x));
  return buf;
}
}  // namespace

nlohmann::json LearningData::ToJson() const {
  nlohmann::json datasets = nlohmann::json::array();
  // The file name only: the fingerprint identifies the dataset, and a folder would name one machine's paths
  // (the header travels with shipped models).
  for (size_t i = 0; i < files.size(); ++i) {
    datasets.push_back({{"file", std::filesystem::path(files[i]).filename().string()},
                        {"fingerprint", Hex(fingerprints[i])}});
  }
  return {{"skill", skill},
          {"robot", robot},
          {"nq", nq},
          {"num_keypoints", num_keypoints},
          {"keypoints", keypoints},
          {"datasets", datasets},
          {"scenes", scenes.size()},
          {"samples", samples},
          {"positives", positives},
          {"skipped_scenes", skipped_scenes},
          {"skipped_samples", skipped_samples}};
}

LearningData LoadLearningData(const std::vector<std::string>& files, const std::string& skill,
                              const std::string& keypoints) {
  if (files.empty()) throw InputError("--data: expected at least one dataset file");
  const RobotOptions robot_options = KeypointSetOptions(keypoints);  // InputError naming --keypoints
  LearningData data;
  data.skill = skill;
  data.keypoints = keypoints;
  RobotModel model_B;
  std::unique_ptr<RobotData> robot_data;
  for (const std::string& file : files) CheckFileNameText(file, "--data");
  for (const std::string& file : files) {
    const DatasetReader reader(file);  // InputError: missing, not HDF5, wrong format, unfinished, truncated
    const DatasetHeader& h = reader.header();
    if (data.skill.empty()) data.skill = h.skill;
    if (h.skill != data.skill)
      throw InputError(file + ": a " + h.skill + " dataset, expected " + data.skill +
                       (skill.empty() ? " (skills mixed across --data files)" : " (--skill)"));
    if (data.robot.empty()) {
      data.robot = h.robot;
      model_B = LearningRobot(h.robot, robot_options);
      robot_data = std::make_unique<RobotData>(model_B);
      data.nq = model_B.nq();
      data.num_keypoints = static_cast<int>(model_B.keypoints().size());
    } else if (h.robot != data.robot) {
      throw InputError(file + ": robot " + h.robot + ", but " + files.front() + " has " + data.robot +
                       " (robots mixed across --data files)");
    }
    if (h.nq != data.nq)
      throw InputError(file + ": nq " + std::to_string(h.nq) + ", but robot " + data.robot + " has " +
                       std::to_string(data.nq) + " joints");
    if (reader.NumScenes() == 0) throw InputError(file + ": the dataset has no scenes");
    for (int i = 0; i < reader.NumScenes(); ++i) {
      const SceneRecord record = reader.ReadScene(i);  // validated: shapes, finite values, labels
      const std::string name = file + ":" + SceneGroupPath(i);
      auto finite = [&](const std::vector<Eigen::Vector3f>& points, const char* what) {
        for (size_t k = 0; k < points.size(); ++k)
          if (!points[k].allFinite())
            throw InputError(name + "/" + what + ": non-finite value in point " + std::to_string(k));
      };
      finite(record.target_points, "target_points");
      finite(record.obstacle_points, "obstacle_points");
      if (record.target_points.empty()) {
        ++data.skipped_scenes;
        data.skipped_samples += static_cast<long>(record.samples.size());
        continue;
      }
      if (record.samples.empty()) continue;  // nothing to learn from (counted nowhere: no samples)
      learning::TrainScene scene;
      scene.name = name;
      scene.clouds.target = WorldToBase(record.target_points);
      scene.clouds.obstacle = WorldToBase(record.obstacle_points);
      scene.robots.reserve(record.samples.size());
      scene.labels.reserve(record.samples.size());
      for (size_t s = 0; s < record.samples.size(); ++s) {
        try {
          scene.robots.push_back(MakeRobotInput<float>(model_B, robot_data.get(), record.samples[s].q));
        } catch (const InputError& e) {
          throw InputError(name + "/q: row " + std::to_string(s) + ": " + e.what());
        }
        scene.labels.push_back(static_cast<float>(record.samples[s].label));
        scene.extra.push_back(record.samples[s].reason == "facing_away");
        data.positives += record.samples[s].label == 1;
      }
      data.samples += static_cast<long>(record.samples.size());
      data.scenes.push_back(std::move(scene));
    }
    data.files.push_back(file);
    data.fingerprints.push_back(DatasetFingerprint(file));
  }
  if (data.samples == 0)
    throw InputError("--data: no samples in scenes with target points (" +
                     std::to_string(data.skipped_scenes) + " scenes skipped without target points)");
  return data;
}

learning::SceneClouds<float> ObserveSceneClouds(const Scene& scene, const std::string& robot, uint64_t key) {
  RobotModel model = RobotModel::Shipped(robot);
  model.X_WB = RobotBasePose();  // as in every episode (sim/episode.h)
  const EpisodeOptions options = DefaultEpisodeOptions(scene.spec.type, scene.spec.task);
  // As CollectScene / RunEpisode: for place the fingers hold the default object (TaskModel in episode.cpp).
  if (scene.spec.task == Task::Place)
    model.SetFingerOpening(std::min(DefaultHeld().width, model.max_finger_opening()));
  const TrueWorld world(scene);
  const InitialObservation init = ObserveScene(model, world, options, false, key);
  if (!init.ok)
    throw InputError("the scene's target is not visible from the head camera (" + init.reason + ")");
  SegmentedCloud stored;
  VoxelDownsample(init.observation.cloud, CollectOptions{}.dataset_voxel, &stored);
  std::vector<Eigen::Vector3f> target, obstacle;
  for (size_t i = 0; i < stored.Size(); ++i) {
    if (stored.labels[i] == Role::Target) target.push_back(stored.points[i]);
    if (stored.labels[i] == Role::Obstacle || stored.labels[i] == Role::Structure)
      obstacle.push_back(stored.points[i]);
  }
  if (target.empty()) throw InputError("the scene's target has no points after down-sampling");
  learning::SceneClouds<float> clouds;
  clouds.target = WorldToBase(target);
  clouds.obstacle = WorldToBase(obstacle);
  return clouds;
}

}  // namespace wts
