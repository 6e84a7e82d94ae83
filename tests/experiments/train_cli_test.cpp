// wts train | score end to end on a tiny dataset made with `wts collect` (3 scenes x 4 configurations, env 2)
// and a tiny network (--config with overrides): the checkpoint records the architecture, preset, options,
// dataset fingerprints and summary; the parameters do not depend on --threads; scoring prints the logit, p
// and a d logit / d q that matches central differences (double precision); bad input is one line, exit 2.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "learning/model.h"
#include "sim/dataset.h"
#include "wts_cli.h"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using wts_test::ExpectOneLineError;
using wts_test::Hex;
using wts_test::LastLine;
using wts_test::Lines;
using wts_test::Output;
using wts_test::Slurp;
using wts_test::WriteText;
using wts_test::Wts;

std::string QArg(const std::vector<double>& q) {
  std::string s = "--q=";
  char buf[40];
  for (size_t i = 0; i < q.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.17g", i ? "," : "", q[i]);
    s += buf;
  }
  return s;
}

// Hand-made datasets for the error paths and the skipped scene: cheap, no rollouts.
wts::DatasetHeader Header(const std::string& skill) {
  wts::DatasetHeader header;
  header.skill = skill;
  header.robot = "sawyer";
  header.nq = 7;
  header.joint_names = {"right_j0", "right_j1", "right_j2", "right_j3", "right_j4", "right_j5", "right_j6"};
  return header;
}

wts::SceneRecord Record(int index, bool with_target) {
  wts::SceneRecord r;
  r.env = 2;
  r.scene_seed = static_cast<uint64_t>(index);
  for (int i = 0; i < 30 && with_target; ++i)
    r.target_points.push_back(Eigen::Vector3f(0.01f * (i % 5), 0.01f * (i / 5), 0.05f + 0.001f * index));
  for (int i = 0; i < 20; ++i)
    r.obstacle_points.push_back(Eigen::Vector3f(0.2f + 0.01f * (i % 4), 0.1f, 0.01f * (i / 4)));
  for (int s = 0; s < 4; ++s) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
    q[0] = 0.1 * s - 0.15;
    q[3] = 1.0 + 0.05 * index;
    r.samples.push_back({q, (s + index) % 2, (s + index) % 2 ? "" : "test"});
  }
  return r;
}

void WriteDataset(const fs::path& path, const std::string& skill,
                  const std::vector<wts::SceneRecord>& records, bool validate = true) {
  wts::DatasetWriter writer = wts::DatasetWriter::Create(path, Header(skill));
  for (size_t i = 0; i < records.size(); ++i)
    writer.WriteSceneForTesting(static_cast<int>(i), records[i], {true, validate});
  writer.Finish();
}

class TrainCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("wts_train_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    data_ = dir_ / "g2.h5";
    const Output c =
        Wts("collect --skill grasp --env 2 --scenes 3 --configs-per-scene 4 --seed 3 --threads 2 --out " +
            data_.string());
    collect_ok_ = c.code == 0;
    collect_err_ = c.err;
    config_ = dir_ / "tiny.yaml";
    WriteText(config_,
              "preset: small\noverrides: {max1: 16, K1: 8, max2: 4, K2: 8, a: 8, b: 8, C: 16, G: 16}\n");
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  void SetUp() override { ASSERT_TRUE(collect_ok_) << collect_err_; }

  static std::string TrainArgs(const std::string& model, const fs::path& out, int threads) {
    return "train --data " + data_.string() + " --model " + model + " --config " + config_.string() +
           " --epochs 2 --batch 5 --seed 4 --lr 1e-3 --val-fraction 0.34 --pos-weight 1 --threads " +
           std::to_string(threads) + " --out " + out.string();
  }

  static fs::path dir_, data_, config_;
  static bool collect_ok_;
  static std::string collect_err_;
};
fs::path TrainCli::dir_, TrainCli::data_, TrainCli::config_;
bool TrainCli::collect_ok_ = false;
std::string TrainCli::collect_err_;

TEST_F(TrainCli, TrainsRecordsEverythingAndDoesNotDependOnThreads) {
  const fs::path one = dir_ / "one.wtsm", two = dir_ / "two.wtsm";
  const Output a = Wts(TrainArgs("graph", one, 1));
  ASSERT_EQ(a.code, 0) << a.err;
  const Output b = Wts(TrainArgs("graph", two, 2));
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_NE(a.err.find("epoch 1/2: loss"), std::string::npos) << a.err;
  EXPECT_NE(a.err.find("epoch 2/2: loss"), std::string::npos) << a.err;

  const json s = LastLine(b);
  for (const char* key : {"best_epoch", "val_accuracy", "val_auc", "val_scene_auc", "val_top1",
                          "val_top1_chance", "majority_accuracy", "train_seconds", "time_to_best", "samples",
                          "scenes", "train_scenes", "val_scenes", "pos_weight", "parameters"})
    EXPECT_TRUE(s.contains(key)) << key << " in " << s.dump();
  const wts::DatasetReader reader(data_);
  long samples = 0, kept_scenes = 0;
  for (int i = 0; i < reader.NumScenes(); ++i) {
    const wts::SceneRecord r = reader.ReadScene(i);
    if (r.target_points.empty() || r.samples.empty()) continue;
    samples += static_cast<long>(r.samples.size());
    ++kept_scenes;
  }
  EXPECT_EQ(s["samples"], samples);
  EXPECT_EQ(s["scenes"], kept_scenes);
  EXPECT_EQ(s["train_scenes"].get<int>() + s["val_scenes"].get<int>(), kept_scenes);
  EXPECT_GE(s["best_epoch"].get<int>(), 1);
  EXPECT_LE(s["best_epoch"].get<int>(), 2);
  const double majority = s["majority_accuracy"].get<double>();
  EXPECT_GE(majority, 0.5);
  EXPECT_LE(majority, 1.0);

  nlohmann::json h1, h2;
  const auto m1 = wts::learning::LoadCheckpoint(one.string(), &h1);
  const auto m2 = wts::learning::LoadCheckpoint(two.string(), &h2);
  EXPECT_TRUE(m1->parameters() == m2->parameters()) << "the parameters must not depend on --threads";
  EXPECT_EQ(m1->config().architecture, "graph");
  EXPECT_EQ(m1->config().dof, 7);
  EXPECT_EQ(m1->config().num_keypoints, 8);
  EXPECT_EQ(m1->config().overrides["G"], 16);
  const json& extra = h2["extra"];
  EXPECT_EQ(extra["robot"], "sawyer");
  EXPECT_EQ(extra["skill"], "grasp");
  EXPECT_EQ(extra["preset"], "small");
  EXPECT_EQ(extra["data"]["datasets"][0]["fingerprint"], Hex(wts::DatasetFingerprint(data_)));
  // the file name, not the (absolute) path it was given by
  EXPECT_EQ(extra["data"]["datasets"][0]["file"], data_.filename().string());
  EXPECT_NE(data_.string(), data_.filename().string());
  EXPECT_EQ(extra["training"]["batch_size"], 5);
  EXPECT_EQ(extra["training"]["epochs"], 2);
  EXPECT_DOUBLE_EQ(extra["training"]["adam"]["lr"].get<double>(), 1e-3);
  EXPECT_EQ(extra["summary"]["best_epoch"], s["best_epoch"]);
  EXPECT_EQ(extra["summary"]["epochs"].size(), 2u);
  EXPECT_EQ(extra["summary"]["val_auc"], s["val_auc"]);
}

TEST_F(TrainCli, GraphEefUsesTheGripperKeyPoints) {
  const fs::path out = dir_ / "eef.wtsm";
  const Output o = Wts(TrainArgs("graph-eef", out, 2) + " --preset small");
  ASSERT_EQ(o.code, 0) << o.err;
  const auto model = wts::learning::LoadCheckpoint(out.string());
  EXPECT_EQ(model->config().architecture, "graph-eef");
  EXPECT_EQ(model->config().robot_nodes, std::vector<int>{7}) << "the Sawyer's gripper_base key point only";
}

// --keypoints links+gripper: 11 key points (the 8 links' + tool point + fingertips), recorded in the header;
// graph-eef then has 4 gripper nodes; score and eval --method ours build the robot with the model's set.
TEST_F(TrainCli, GripperKeyPointsAreRecordedAndUsedByScoreAndEval) {
  const fs::path out = dir_ / "kg.wtsm", eef = dir_ / "kg_eef.wtsm", scene = dir_ / "kg_scene";
  const Output o = Wts(TrainArgs("graph", out, 2) + " --keypoints links+gripper");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(LastLine(o)["keypoints"], "links+gripper");
  json header;
  const auto model = wts::learning::LoadCheckpoint(out.string(), &header);
  EXPECT_EQ(model->config().num_keypoints, 11);
  EXPECT_EQ(header["extra"]["keypoints"], "links+gripper");
  const Output e = Wts(TrainArgs("graph-eef", eef, 2) + " --keypoints links+gripper");
  ASSERT_EQ(e.code, 0) << e.err;
  EXPECT_EQ(wts::learning::LoadCheckpoint(eef.string())->config().robot_nodes,
            (std::vector<int>{7, 8, 9, 10}));

  ASSERT_EQ(Wts("scene --env 2 --seed 5 --width 160 --height 120 --out " + scene.string()).code, 0);
  const Output sc = Wts("score --model " + out.string() + " --scene " + scene.string() +
                        " --q=0.1,-0.9,0.05,1.6,-0.1,0.85,3.3");
  ASSERT_EQ(sc.code, 0) << sc.err;
  EXPECT_EQ(LastLine(sc)["dlogit_dq"].size(), 7u);
  const fs::path res = dir_ / "kg_eval.jsonl";
  const Output ev = Wts("eval --method ours --model " + out.string() +
                        " --skill grasp --env 1 --episodes 1 --seed 2 --out " + res.string());
  ASSERT_EQ(ev.code, 0) << ev.err;
  EXPECT_EQ(LastLine(ev)["episodes"], 1);

  ExpectOneLineError(TrainArgs("graph", dir_ / "kg_bad.wtsm", 1) + " --keypoints wrist", "--keypoints wrist");
}

// The network's unit: decimetres unless --pos-scale (or the --config) says otherwise; recorded in the model.
TEST_F(TrainCli, PosScaleIsDecimetresByDefaultAndRecorded) {
  const fs::path dm = dir_ / "ps_default.wtsm", m = dir_ / "ps_1.wtsm";
  ASSERT_EQ(Wts(TrainArgs("graph", dm, 2)).code, 0);
  EXPECT_EQ(wts::learning::LoadCheckpoint(dm.string())->config().overrides["pos_scale"], 10.0);
  ASSERT_EQ(Wts(TrainArgs("graph", m, 2) + " --pos-scale 1").code, 0);
  EXPECT_EQ(wts::learning::LoadCheckpoint(m.string())->config().overrides["pos_scale"], 1.0);
  ExpectOneLineError(TrainArgs("graph", dir_ / "ps_bad.wtsm", 1) + " --pos-scale -1", "--pos-scale");
}

// --position-messages: recorded in the model as an override, with one message weight per GATv2 relation;
// graph models only.
TEST_F(TrainCli, PositionMessagesAreRecordedAndNeedAGraphModel) {
  const fs::path m = dir_ / "pm.wtsm", plain = dir_ / "pm_plain.wtsm";
  ASSERT_EQ(Wts(TrainArgs("graph", m, 1) + " --position-messages").code, 0);
  ASSERT_EQ(Wts(TrainArgs("graph", plain, 1)).code, 0);
  auto with = wts::learning::LoadCheckpoint(m.string());
  auto without = wts::learning::LoadCheckpoint(plain.string());
  EXPECT_EQ(with->config().overrides["position_messages"], true);
  EXPECT_FALSE(without->config().overrides.contains("position_messages"));
  int n = 0;
  for (const std::string& name : with->parameter_names())
    n += name.find(".lin_msg.weight") != std::string::npos;
  EXPECT_EQ(n, 18);
  EXPECT_GT(with->parameters().size(), without->parameters().size());
  ExpectOneLineError(TrainArgs("pointnet-joint", dir_ / "pm_bad.wtsm", 1) + " --position-messages",
                     "--position-messages");
}

// --yaw-augmentation: recorded in radians with the training options, changes the trained parameters, and a
// value outside [0, 180] degrees is one line.
TEST_F(TrainCli, YawAugmentationIsRecordedAndChangesTraining) {
  const fs::path m = dir_ / "yaw.wtsm", plain = dir_ / "yaw_plain.wtsm";
  ASSERT_EQ(Wts(TrainArgs("graph", m, 1) + " --yaw-augmentation 30").code, 0);
  ASSERT_EQ(Wts(TrainArgs("graph", plain, 1)).code, 0);
  nlohmann::json header, plain_header;
  auto with = wts::learning::LoadCheckpoint(m.string(), &header);
  auto without = wts::learning::LoadCheckpoint(plain.string(), &plain_header);
  EXPECT_NEAR(header["extra"]["training"]["yaw_augmentation"].get<double>(), 30.0 * M_PI / 180.0, 1e-12);
  EXPECT_FALSE(plain_header["extra"]["training"].contains("yaw_augmentation"));
  EXPECT_FALSE(with->parameters() == without->parameters());
  ExpectOneLineError(TrainArgs("graph", dir_ / "yaw_bad.wtsm", 1) + " --yaw-augmentation 200",
                     "--yaw-augmentation");
  ExpectOneLineError(TrainArgs("graph", dir_ / "yaw_bad.wtsm", 1) + " --yaw-augmentation -1",
                     "--yaw-augmentation");
}

// wts metrics: the counts and the chance rate agree with the dataset read directly; a model named twice is
// its own ensemble (the mean of equal logits); an ensemble reports each member as it would be alone; bad
// input is one line.
TEST_F(TrainCli, MetricsOfCheckpointsOnADataset) {
  const fs::path a = dir_ / "met_a.wtsm", b = dir_ / "met_b.wtsm", kp = dir_ / "met_kp.wtsm";
  ASSERT_EQ(Wts(TrainArgs("graph", a, 1)).code, 0);
  ASSERT_EQ(Wts(TrainArgs("graph", b, 1) + " --weight-decay 0.5").code, 0);
  ASSERT_EQ(Wts(TrainArgs("graph", kp, 1) + " --keypoints links+gripper").code, 0);
  // Hand-made scenes with both labels in each (the tiny collected dataset may have no positive).
  const fs::path held = dir_ / "met_held.h5";
  WriteDataset(held, "grasp", {Record(0, true), Record(1, true), Record(2, false), Record(3, true)});
  auto metrics = [&](const std::string& models) {
    const Output o = Wts("metrics --model " + models + " --data " + held.string() + " --threads 2");
    EXPECT_EQ(o.code, 0) << o.err;
    return LastLine(o);
  };
  const json one = metrics(a.string());
  // The dataset itself: samples, positives, and the mean success of a random viewing start per scene.
  const wts::DatasetReader reader(held);
  long samples = 0, positives = 0;
  double chance = 0;
  int scenes = 0;
  for (int i = 0; i < reader.NumScenes(); ++i) {
    const wts::SceneRecord r = reader.ReadScene(i);
    if (r.target_points.empty()) continue;
    double viewing = 0, viewing_positive = 0;
    for (const auto& sample : r.samples) {
      ++samples;
      positives += sample.label;
      if (sample.reason == "facing_away") continue;
      ++viewing;
      viewing_positive += sample.label;
    }
    if (viewing > 0) {
      chance += viewing_positive / viewing;
      ++scenes;
    }
  }
  ASSERT_GT(scenes, 0);
  EXPECT_EQ(one["samples"].get<long>(), samples);
  EXPECT_EQ(one["positives"].get<long>(), positives);
  EXPECT_NEAR(one["top1_chance"].get<double>(), chance / scenes, 1e-12);
  ASSERT_FALSE(one["auc"].is_null());
  EXPECT_GE(one["auc"].get<double>(), 0.0);
  EXPECT_LE(one["auc"].get<double>(), 1.0);
  EXPECT_EQ(one["per_model"].size(), 1u);
  EXPECT_EQ(one["per_model"][0]["auc"], one["auc"]);
  EXPECT_EQ(one["data"][0]["file"], held.filename().string());
  EXPECT_EQ(one["scenes"].get<int>(), 3) << "the scene without target points is skipped";

  const json twice = metrics(a.string() + "," + a.string());
  for (const char* k : {"auc", "scene_auc", "top1", "accuracy", "bce"}) EXPECT_EQ(twice[k], one[k]) << k;
  const json other = metrics(b.string());
  const json both = metrics(a.string() + "," + b.string());
  ASSERT_EQ(both["per_model"].size(), 2u);
  EXPECT_EQ(both["per_model"][0]["auc"], one["auc"]);
  EXPECT_EQ(both["per_model"][1]["scene_auc"], other["scene_auc"]);
  EXPECT_NE(other["bce"], one["bce"]) << "two trainings, two models";
  EXPECT_NE(both["bce"], one["bce"]);

  ExpectOneLineError("metrics --model " + a.string() + "," + kp.string() + " --data " + held.string(),
                     "key points");
  ExpectOneLineError("metrics --model " + (dir_ / "none.wtsm").string() + " --data " + held.string(),
                     "none.wtsm");
  ExpectOneLineError("metrics --model " + a.string() + " --data " + (dir_ / "none.h5").string(), "none.h5");
  const fs::path place = dir_ / "met_place.h5";
  WriteDataset(place, "place", {Record(0, true), Record(1, true)});
  ExpectOneLineError("metrics --model " + a.string() + " --data " + place.string(), "expected grasp");
}

TEST_F(TrainCli, ScorePrintsLogitAndAGradientThatMatchesFiniteDifferences) {
  const fs::path model = dir_ / "score.wtsm", scene = dir_ / "scene";
  ASSERT_EQ(Wts(TrainArgs("graph", model, 2)).code, 0);
  const Output sc = Wts("scene --env 2 --seed 5 --width 160 --height 120 --out " + scene.string());
  ASSERT_EQ(sc.code, 0) << sc.err;

  // Sawyer neutral-ish posture; q +- h e_i for every joint in one call (the scene is encoded once).
  const std::vector<double> q0 = {0.1, -0.9, 0.05, 1.6, -0.1, 0.85, 3.3};
  std::string args =
      "score --double --model " + model.string() + " --scene " + scene.string() + " " + QArg(q0);
  std::vector<double> steps(7);
  for (int i = 0; i < 7; ++i) {
    steps[i] = std::cbrt(std::numeric_limits<double>::epsilon()) * std::max(std::abs(q0[i]), 1.0);
    for (double sign : {1.0, -1.0}) {
      std::vector<double> q = q0;
      q[i] += sign * steps[i];
      args += " " + QArg(q);
    }
  }
  const Output o = Wts(args);
  ASSERT_EQ(o.code, 0) << o.err;
  const std::vector<std::string> lines = Lines(o.out);
  ASSERT_EQ(lines.size(), 15u) << o.out;
  const json j = json::parse(lines[0]);
  const double logit = j["logit"].get<double>();
  EXPECT_NEAR(j["p"].get<double>(), 1.0 / (1.0 + std::exp(-logit)), 1e-12);
  ASSERT_EQ(j["dlogit_dq"].size(), 7u);
  EXPECT_GT(j["target_points"].get<int>(), 0);
  double grad_norm = 0;
  for (int i = 0; i < 7; ++i) {
    const double plus = json::parse(lines[1 + 2 * i])["logit"].get<double>();
    const double minus = json::parse(lines[2 + 2 * i])["logit"].get<double>();
    const double fd = (plus - minus) / (2 * steps[i]);
    const double analytic = j["dlogit_dq"][i].get<double>();
    EXPECT_NEAR(analytic, fd, 1e-6 + 1e-4 * std::abs(fd)) << "joint " << i;
    grad_norm += analytic * analytic;
  }
  EXPECT_GT(grad_norm, 0.0) << "the logit depends on q";

  // float32 scoring agrees with the double evaluation to float precision.
  const Output f = Wts("score --model " + model.string() + " --scene " + scene.string() + " " + QArg(q0));
  ASSERT_EQ(f.code, 0) << f.err;
  EXPECT_NEAR(LastLine(f)["logit"].get<double>(), logit, 1e-4 * std::max(1.0, std::abs(logit)));
}

TEST_F(TrainCli, ResumeContinuesToTheSameModel) {
  const fs::path straight = dir_ / "straight.wtsm", resumed = dir_ / "resumed.wtsm";
  ASSERT_EQ(Wts(TrainArgs("graph", straight, 2)).code, 0);
  std::string args = TrainArgs("graph", resumed, 2) + " --resume";
  const std::string one_epoch = args.replace(args.find("--epochs 2"), 10, "--epochs 1");
  const Output a = Wts(one_epoch);
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_TRUE(fs::exists(resumed.string() + ".state"));
  ExpectOneLineError(TrainArgs("graph", resumed, 2), "exists");  // no --resume: never overwritten
  const Output b = Wts(TrainArgs("graph", resumed, 1) + " --resume");
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_NE(b.err.find("resuming"), std::string::npos) << b.err;
  const auto m1 = wts::learning::LoadCheckpoint(straight.string());
  const auto m2 = wts::learning::LoadCheckpoint(resumed.string());
  EXPECT_TRUE(m1->parameters() == m2->parameters()) << "1 epoch + resume to 2 == 2 epochs";
  EXPECT_EQ(LastLine(b)["epochs"], 2);
  // Resuming with other settings is one line naming the field.
  // (found once training is set up, so after the "wts train: <model>" line: the error is the last line).
  std::string other = TrainArgs("graph", resumed, 1) + " --resume";
  const Output o = Wts(other.replace(other.find("--batch 5"), 9, "--batch 3"));
  EXPECT_EQ(o.code, 2) << o.err;
  const std::vector<std::string> lines = Lines(o.err);
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines.back().rfind("wts train: error: ", 0), 0u) << o.err;
  EXPECT_NE(lines.back().find("batch_size was 5, now 3"), std::string::npos) << o.err;
}

TEST_F(TrainCli, BadTrainInputIsOneLineExitTwo) {
  const std::string out = (dir_ / "bad.wtsm").string(), data = data_.string(), cfg = config_.string();
  const std::string tail = " --config " + cfg + " --epochs 1 --out " + out;
  ExpectOneLineError("train --data " + data + " --model mlp" + tail, "--model: mlp");
  ExpectOneLineError("train --data " + data + " --model graph --preset huge" + tail, "--preset: huge");
  ExpectOneLineError("train --data " + data + " --model graph --epochs 0 --out " + out, "--epochs: Value 0");
  ExpectOneLineError("train --data " + data + " --model graph --batch 0" + tail, "--batch: Value 0");
  ExpectOneLineError("train --data " + data + " --model graph --threads -1" + tail, "--threads: Value -1");
  ExpectOneLineError("train --data " + data + " --model graph --clip-grad-norm -1" + tail,
                     "--clip-grad-norm");
  ExpectOneLineError("train --data " + data + " --model graph --weight-decay 2" + tail, "--weight-decay");
  ExpectOneLineError("train --data " + (dir_ / "missing.h5").string() + " --model graph" + tail,
                     "missing.h5");
  ExpectOneLineError("train --data " + data + " --skill place --model graph" + tail,
                     "a grasp dataset, expected place");

  // Skills mixed across --data files.
  const fs::path place = dir_ / "place.h5";
  WriteDataset(place, "place", {Record(0, true), Record(1, true)});
  ExpectOneLineError("train --data " + data + "," + place.string() + " --model graph" + tail, "skills mixed");
  // No scenes.
  const fs::path empty = dir_ / "empty.h5";
  WriteDataset(empty, "grasp", {});
  ExpectOneLineError("train --data " + empty.string() + " --model graph" + tail, "no scenes");
  // A NaN in a cloud.
  const fs::path nan = dir_ / "nan.h5";
  wts::SceneRecord bad = Record(1, true);
  bad.target_points[3].y() = std::numeric_limits<float>::quiet_NaN();
  WriteDataset(nan, "grasp", {Record(0, true), bad}, false);
  ExpectOneLineError("train --data " + nan.string() + " --model graph" + tail, "nan.h5");
  // A truncated file.
  const fs::path cut = dir_ / "cut.h5";
  const std::string bytes = Slurp(data_);
  WriteText(cut, bytes.substr(0, bytes.size() / 2));
  ExpectOneLineError("train --data " + cut.string() + " --model graph" + tail, "cut.h5");
  // A bad model settings file.
  const fs::path yaml = dir_ / "bad.yaml";
  WriteText(yaml, "preset: small\noverrides: {Q: 3}\n");
  ExpectOneLineError(
      "train --data " + data + " --model graph --epochs 1 --config " + yaml.string() + " --out " + out,
      "unknown override");
  // An empty item in --data names the flag before the missing --model.
  ExpectOneLineError("train --data , --out " + out, "--data: empty file name");
  ExpectOneLineError("train --data " + data + ", --model graph" + tail, "--data: empty file name");
  // A file name that is not UTF-8 cannot be recorded in the JSON summary or header.
  ExpectOneLineError(
      "train --data " + data + " --model graph --config " + cfg + " --out " + (dir_ / "\xff.wtsm").string(),
      "the file name is not valid UTF-8");
  // The datasets' robot is sawyer: --robot panda is refused, naming both.
  ExpectOneLineError(
      "train --data " + data + " --model graph --robot panda" + tail,
      "--robot panda: robot panda (7 joints), but " + data + " was recorded with robot sawyer");
  // An existing --out is never overwritten.
  WriteText(out, "keep");
  ExpectOneLineError("train --data " + data + " --model graph" + tail, "exists");
  EXPECT_EQ(Slurp(out), "keep");
  fs::remove(out);
}

TEST_F(TrainCli, ScenesWithoutTargetPointsAreSkipped) {
  const fs::path data = dir_ / "skip.h5", out = dir_ / "skip.wtsm";
  WriteDataset(data, "grasp", {Record(0, true), Record(1, false), Record(2, true), Record(3, true)});
  const Output o = Wts("train --data " + data.string() + " --model pointnet-cartesian --config " +
                       config_.string() + " --epochs 1 --val-fraction 0.34 --out " + out.string());
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.err.find("skipped 1 scenes without target points (4 samples)"), std::string::npos) << o.err;
  const json s = LastLine(o);
  EXPECT_EQ(s["skipped_scenes"], 1);
  EXPECT_EQ(s["scenes"], 3);
  EXPECT_EQ(s["samples"], 12);
}

TEST_F(TrainCli, BadScoreInputIsOneLineExitTwo) {
  const fs::path model = dir_ / "bad_score.wtsm", scene = dir_ / "bad_scene";
  ASSERT_EQ(Wts(TrainArgs("pointnet-joint", model, 2)).code, 0);
  const std::string q = "--q=0,0,0,1,0,0,0";
  ExpectOneLineError("score --model " + model.string() + " --scene " + (dir_ / "nowhere").string() + " " + q,
                     "--scene");
  fs::create_directories(scene);
  ExpectOneLineError("score --model " + model.string() + " --scene " + scene.string() + " --q=0,0,0,1,0,0",
                     "expected 7 joint values, got 6");
  ExpectOneLineError("score --model " + model.string() + " --scene " + scene.string() + " --q=0,0,x,1,0,0,0",
                     "'x' is not a number");
  const std::string score = "score --model " + model.string() + " --scene " + scene.string();
  ExpectOneLineError(score + " --q=1e308,0,0,1,0,0,0",
                     "--q 1e308,0,0,1,0,0,0: joint right_j0: 1e+308 is outside its limits");
  ExpectOneLineError(score + " --q=0,0,0,1,0,0,4.8", "joint right_j6");
  ExpectOneLineError(score + " --q=0,0,0,1,0,0,1e999", "--q");
  const fs::path fake = dir_ / "fake.wtsm";
  WriteText(fake, "{\"format\": \"something else\"}\n");
  ExpectOneLineError("score --model " + fake.string() + " --scene " + scene.string() + " " + q,
                     "not a wts checkpoint");
  ExpectOneLineError("score --model " + data_.string() + " --scene " + scene.string() + " " + q,
                     "not a wts checkpoint");
  ExpectOneLineError("score --model " + model.string() + " --scene " + scene.string() + " " + q,
                     "scene.json");
}

}  // namespace
