// wts_fuzz_seeds OUT: the seed corpus of every fuzz target, OUT/<target>/<name>, written by the project's own
// writers (SaveScene, WriteMesh, the shipped URDFs, CuboidsJson, WriteCloudPly, WriteOccupancy,
// SaveCheckpoint, DatasetWriter, EpisodeResult lines and their .partial seals), so that every seed is a file
// the loaders accept. Deterministic: the same files every run.
// OctoMap's writer, instantiated here, prints progress to stderr otherwise (as in robot/collision.cpp).
#define OCTOMAP_NODEBUGOUT
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <octomap/OcTree.h>

#include "core/error.h"
#include "core/file_io.h"
#include "experiments/results_file.h"
#include "geometry/mesh_io.h"
#include "geometry/scene.h"
#include "geometry/shapes.h"
#include "learning/cvae.h"
#include "learning/model.h"
#include "perception/cloud_io.h"
#include "perception/observation_io.h"
#include "perception/occupancy.h"
#include "robot/robot_model.h"
#include "sim/dataset.h"
#include "sim/episode.h"
#include "tests/tiny_model.h"

namespace fs = std::filesystem;
using namespace wts;

namespace {

void Put(const fs::path& file, const std::string& bytes) {
  fs::create_directories(file.parent_path());
  WriteFileAtomic(file, bytes);
}

// A scene folder packed as scene_fuzz.cpp reads it: scene.json, then (name, bytes) per mesh file.
std::string PackScene(const fs::path& dir) {
  std::string packed = ReadFile(dir / "scene.json");
  std::vector<fs::path> meshes;
  for (const auto& entry : fs::directory_iterator(dir / "meshes")) meshes.push_back(entry.path());
  std::sort(meshes.begin(), meshes.end());
  for (const fs::path& m : meshes) {
    packed += '\0' + ("meshes/" + m.filename().string()) + '\0';
    packed += ReadFile(m);
  }
  return packed;
}

void Scenes(const fs::path& out, const fs::path& work) {
  for (int type : {1, 3, 5}) {  // small scenes: each execution reads every byte
    EnvSpec spec;
    spec.type = type;
    const Scene scene = GenerateScene(spec, 7 + type);
    const fs::path dir = work / ("scene" + std::to_string(type));
    SaveScene(scene, dir);
    Put(out / "scene" / ("env" + std::to_string(type)), PackScene(dir));
    if (type == 1)  // the target's mesh, in each format
      for (const char* ext : {"off", "obj", "ply", "stl"}) {
        const fs::path file = work / (std::string("target.") + ext);
        WriteMesh(scene.objects[scene.target].model.mesh, file);
        Put(out / (std::string("mesh_") + ext) / "target", ReadFile(file));
      }
  }
  for (const char* ext : {"off", "obj", "ply", "stl"}) {  // a small closed mesh: fast to mutate
    const fs::path file = work / (std::string("box.") + ext);
    WriteMesh(MakeBox(Vec3(0.1, 0.06, 0.04)), file);
    Put(out / (std::string("mesh_") + ext) / "box", ReadFile(file));
  }
}

void ObservationFiles(const fs::path& out) {
  Cuboid table;
  table.half_extents = Vec3(0.6, 0.4, 0.02);
  table.label = Role::Table;
  Cuboid box;
  box.X_WB.translation() = Vec3(0.1, -0.2, 0.05);
  box.X_WB.linear() = Eigen::AngleAxisd(0.3, Vec3::UnitZ()).toRotationMatrix();
  box.half_extents = Vec3(0.05, 0.04, 0.05);
  box.segment = 3;
  Put(out / "cuboids" / "two", CuboidsJson({table, box}));
  Put(out / "cuboids" / "none", CuboidsJson({}));

  SegmentedCloud cloud;
  for (int i = 0; i < 12; ++i) {
    cloud.points.emplace_back(0.01f * i, -0.02f * i, 0.03f + 0.001f * i);
    cloud.labels.push_back(i % 3 == 0 ? Role::Target : Role::Obstacle);
    cloud.segments.push_back(static_cast<uint16_t>(1 + i % 3));
  }
  const fs::path ply = out / "cloud" / "twelve";
  fs::create_directories(ply.parent_path());
  WriteCloudPly(cloud, ply);

  octomap::OcTree tree(0.02);
  for (int i = 0; i < 20; ++i) tree.updateNode(octomap::point3d(0.02f * i, 0.01f * i, 0.1f), true);
  tree.updateNode(octomap::point3d(0.3f, 0.3f, 0.3f), false);
  fs::create_directories(out / "occupancy");
  WriteOccupancy(tree, (out / "occupancy" / "line").string());
}

void Robots(const fs::path& out) {
  for (const char* name : {"sawyer", "panda"}) Put(out / "urdf" / name, RobotModel::ShippedUrdf(name));
}

void Checkpoints(const fs::path& out) {
  const RobotModel robot = RobotModel::Shipped("sawyer");
  learning::ModelConfig graph = test_support::TinyGraphConfig(robot);
  learning::ModelConfig pointnet = graph;
  pointnet.architecture = "pointnet-joint";
  fs::create_directories(out / "checkpoint");
  for (const auto& [name, config] : {std::pair{"graph", graph}, std::pair{"pointnet", pointnet}}) {
    const auto model = learning::MakeModel<float>(config, 1);
    learning::SaveCheckpoint((out / "checkpoint" / name).string(), *model,
                             {{"skill", "grasp"}, {"robot", "sawyer"}, {"keypoints", "links"}});
  }
  learning::ModelConfig cvae;  // a tiny generative model (learning/cvae.h)
  cvae.architecture = "cvae";
  cvae.dof = robot.nq();
  cvae.overrides = {{"a", 4},    {"b", 5},  {"C", 6},  {"G", 7}, {"max1", 10},
                    {"max2", 4}, {"K1", 4}, {"K2", 3}, {"Z", 2}};
  std::vector<double> lower(robot.lower().data(), robot.lower().data() + robot.nq());
  std::vector<double> upper(robot.upper().data(), robot.upper().data() + robot.nq());
  cvae.overrides["q_lower"] = lower;
  cvae.overrides["q_upper"] = upper;
  const learning::CvaeModel<float> generative(cvae, 1);
  learning::SaveCvae((out / "checkpoint" / "cvae").string(), generative,
                     {{"skill", "grasp"}, {"robot", "sawyer"}});
}

// A finished two-scene dataset with these header settings, as the seed file `seed`.
void Dataset(const fs::path& seed, const fs::path& work, const DatasetHeader& header,
             const RobotModel& robot) {
  const fs::path file = work / "rollouts.h5";
  DatasetWriter writer = DatasetWriter::Create(file, header);
  for (int s = 0; s < 2; ++s) {
    SceneRecord r;
    r.scene_seed = 100 + s;
    r.env = 2;
    for (int i = 0; i < 6; ++i) {
      r.target_points.emplace_back(0.5f + 0.01f * i, 0.0f, 0.05f);
      r.obstacle_points.emplace_back(0.4f, 0.1f + 0.01f * i, 0.04f);
    }
    Cuboid box;
    box.half_extents = Vec3(0.03, 0.03, 0.04);
    box.segment = 2;
    r.cuboids.push_back(box);
    for (int k = 0; k < 3; ++k) {
      Sample sample;
      sample.q = robot.Home() * (1.0 - 0.1 * k);
      sample.label = k == 0;
      sample.reason = k == 0 ? "" : "skill_collision:right_l6:obstacle_1";
      r.samples.push_back(sample);
    }
    writer.WriteScene(s, r);
  }
  writer.Finish();
  Put(seed, ReadFile(file));
  fs::remove(file);
}

void Datasets(const fs::path& out, const fs::path& work) {
  const RobotModel robot = RobotModel::Shipped("sawyer");
  DatasetHeader header;
  header.skill = "grasp";
  header.robot = robot.name();
  header.nq = robot.nq();
  header.joint_names = robot.joint_names();
  for (const char* settings : {R"({"seed":1,"env":2,"scenes":2,"configs_per_scene":3})",
                               R"({"seed":1,"env":2,"scenes":2,"configs_per_scene":3,"shard":"0/1"})"}) {
    header.settings_json = settings;
    Dataset(
        out / "dataset" / (header.settings_json.find("shard") == std::string::npos ? "two_scenes" : "shard"),
        work, header, robot);
  }
}

void Results(const fs::path& out) {
  std::vector<std::string> lines;
  for (int e = 0; e < 4; ++e) {
    EpisodeResult r;
    r.method = "naive";
    r.env = 2;
    r.episode = e;
    r.scene_seed = 1000 + e;
    r.scene_attempts = 1;
    r.target_kind = "mug";
    r.success = e % 2 == 0;
    r.reason = r.success ? "success" : "skill_collision:right_l6:obstacle_3";
    r.q_start = Eigen::VectorXd::LinSpaced(7, -0.5, 0.5);
    lines.push_back(r.ToJson());
  }
  const std::string settings =
      R"({"eval_settings":{"method":"naive","skill":"grasp","env":2,"seed":3,"episodes":4,"validate_scenes":true,"robot":"sawyer","urdf":""}})";
  std::string partial = settings + "\n", finished;
  for (const std::string& l : lines) {
    partial += cli::Sealed(settings, l) + "\n";
    finished += l + "\n";
  }
  Put(out / "results" / "partial", partial);
  Put(out / "results" / "finished", finished);
  const std::string shard_settings =
      R"({"eval_settings":{"method":"naive","skill":"grasp","env":2,"seed":3,"episodes":4,"validate_scenes":true,"robot":"sawyer","urdf":"","shard":"0/1"}})";
  Put(out / "results" / "shard", shard_settings + "\n" + finished);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: wts_fuzz_seeds OUT\n");
    return 2;
  }
  try {
    const fs::path out = argv[1];
    const fs::path work = out / ".work";
    fs::create_directories(work);
    Scenes(out, work);
    ObservationFiles(out);
    Robots(out);
    Checkpoints(out);
    Datasets(out, work);
    Results(out);
    fs::remove_all(work);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wts_fuzz_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
