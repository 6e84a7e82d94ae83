// Object sets end to end: `wts objects export` and `check`, `wts scene --objects`, the set's fingerprint in
// the scene summary and the eval and collect records, scenes of a set validated by the grasp and place
// oracles, and one-line errors for bad input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/file_io.h"
#include "experiments/objects_flag.h"
#include "geometry/mesh_io.h"
#include "geometry/object_set.h"
#include "geometry/shapes.h"
#include "sim/dataset.h"
#include "sim/scene_validation.h"
#include "wts_cli.h"

namespace {
namespace fs = std::filesystem;
using wts_test::ExpectOneLineError;
using wts_test::Lines;
using wts_test::Wts;

// One exported set of 20 objects for the suite, and a scratch folder per test.
class ObjectsCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    set_ = new fs::path(fs::temp_directory_path() / ("wts_objects_cli_set_" + std::to_string(::getpid())));
    fs::remove_all(*set_);
    const wts_test::Output o = Wts("objects export " + set_->string() + " --count 20 --seed 2");
    ASSERT_EQ(o.code, 0) << o.err;
    export_line_ = new nlohmann::json(wts_test::LastLine(o));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*set_);
    delete set_;
    delete export_line_;
  }
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() /
        ("wts_objects_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
         "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static const wts::RobotModel& Sawyer() {
    static const wts::RobotModel model = wts::LoadRobot(wts::RobotSource{});
    return model;
  }

  static fs::path* set_;
  static nlohmann::json* export_line_;
  fs::path dir_;
};
fs::path* ObjectsCli::set_ = nullptr;
nlohmann::json* ObjectsCli::export_line_ = nullptr;

TEST_F(ObjectsCli, ExportWritesTheSet) {
  EXPECT_EQ((*export_line_)["objects"], 20);
  EXPECT_EQ((*export_line_)["names"].size(), 20u);
  for (const auto& name : (*export_line_)["names"])
    EXPECT_TRUE(fs::exists(*set_ / name.get<std::string>())) << name;
  // A folder in use is refused, and left alone.
  ExpectOneLineError("objects export " + set_->string(), "not an empty folder");
  ExpectOneLineError("objects export " + (dir_ / "x").string() + " --format obj", "--format obj");
  ExpectOneLineError("objects export " + (dir_ / "x").string() + " --count 0", "--count");
}

TEST_F(ObjectsCli, CheckReportsEveryObject) {
  const wts_test::Output o = Wts("objects check " + set_->string() + " --threads 2");
  ASSERT_EQ(o.code, 0) << o.err;
  const std::vector<std::string> lines = Lines(o.out);
  ASSERT_EQ(lines.size(), 21u);
  int graspable = 0, containers = 0, upright = 0;
  for (size_t k = 0; k + 1 < lines.size(); ++k) {
    const nlohmann::json j = nlohmann::json::parse(lines[k]);
    SCOPED_TRACE(lines[k]);
    for (const char* key :
         {"name", "split", "watertight", "volume", "parts", "bbox", "antipodal_grasps", "graspable",
          "container", "stable_upright", "stable_poses", "grasp_target", "place_target", "obstacle", "notes"})
      EXPECT_TRUE(j.contains(key)) << key;
    const std::string name = j["name"];
    EXPECT_TRUE(j["watertight"].get<bool>());
    EXPECT_GT(j["volume"].get<double>(), 0.0);
    EXPECT_EQ(j["bbox"].size(), 3u);
    graspable += j["graspable"].get<bool>() ? 1 : 0;
    containers += j["container"].get<bool>() ? 1 : 0;
    upright += j["stable_upright"].get<bool>() ? 1 : 0;
    EXPECT_EQ(j["graspable"].get<bool>(), j["antipodal_grasps"].get<int>() > 0);
    // The boxes, cans and bottles are graspable targets; the bins are containers, not targets.
    if (name.find("_box") != std::string::npos || name.find("_can") != std::string::npos ||
        name.find("_bottle") != std::string::npos) {
      EXPECT_GT(j["antipodal_grasps"].get<int>(), 0);
      EXPECT_TRUE(j["grasp_target"].get<bool>());
    }
    if (name.find("_bin") != std::string::npos) {
      EXPECT_TRUE(j["container"].get<bool>());
      EXPECT_TRUE(j["place_target"].get<bool>());
      EXPECT_FALSE(j["grasp_target"].get<bool>());
      EXPECT_TRUE(j["opening"].is_object());
    }
    EXPECT_EQ(j["split"].get<std::string>(), wts::HeldOutForEvaluation(name) ? "eval" : "train");
  }
  EXPECT_GE(graspable, 10);
  EXPECT_EQ(containers, 5);  // the two bowls, the pan, the bin and the basket
  EXPECT_EQ(upright, 20);
  const nlohmann::json summary = nlohmann::json::parse(lines.back());
  EXPECT_EQ(summary["objects"], 20);
  EXPECT_EQ(summary["train"].get<int>() + summary["eval"].get<int>(), 20);
  EXPECT_EQ(summary["place_targets"], 5);
  EXPECT_EQ(summary["fingerprint"].get<std::string>().size(), 16u);
  EXPECT_EQ(summary["robot"], "sawyer");
  std::printf("objects check: %d of 20 graspable (%d grasp targets), %d containers\n", graspable,
              summary["grasp_targets"].get<int>(), containers);
}

TEST_F(ObjectsCli, SceneWithASetRecordsItAndIsReproducible) {
  const std::string args =
      "scene --env 2 --seed 1 --objects " + set_->string() + " --width 64 --height 48 --out ";
  const wts_test::Output a = Wts(args + (dir_ / "a").string());
  ASSERT_EQ(a.code, 0) << a.err;
  const wts_test::Output b = Wts(args + (dir_ / "b").string() + " --threads 1");
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(wts::ReadFile(dir_ / "a" / "scene.json"), wts::ReadFile(dir_ / "b" / "scene.json"));
  const nlohmann::json summary = nlohmann::json::parse(wts::ReadFile(dir_ / "a" / "summary.json"));
  ASSERT_TRUE(summary.contains("object_set")) << summary.dump();
  EXPECT_EQ(summary["object_set"]["dir"], set_->string());
  EXPECT_EQ(summary["object_set"]["split"], "all");
  EXPECT_EQ(summary["object_set"]["objects"], 20);
  const std::string target = summary["target_kind"];
  EXPECT_EQ(target.rfind("set:", 0), 0u) << target;
  // The fingerprint is the set's, as `wts objects check` reports it.
  const wts_test::Output check = Wts("objects check " + set_->string());
  ASSERT_EQ(check.code, 0) << check.err;
  EXPECT_EQ(summary["object_set"]["fingerprint"], wts_test::LastLine(check)["fingerprint"]);
  // The scene reads back with the set's meshes.
  const wts::Scene scene = wts::LoadScene(dir_ / "a");
  EXPECT_EQ(scene.Target().kind, target);
  EXPECT_EQ(scene.Target().model.kind, wts::ObjectKind::Mesh);
  // A split: another fingerprint, and only that split's objects.
  const wts_test::Output train =
      Wts("scene --env 1 --seed 1 --objects " + set_->string() +
          " --objects-split train --width 64 --height 48 --out " + (dir_ / "t").string());
  ASSERT_EQ(train.code, 0) << train.err;
  const nlohmann::json t = nlohmann::json::parse(wts::ReadFile(dir_ / "t" / "summary.json"));
  EXPECT_NE(t["object_set"]["fingerprint"], summary["object_set"]["fingerprint"]);
  EXPECT_FALSE(wts::HeldOutForEvaluation(t["target_kind"].get<std::string>().substr(4)));
}

TEST_F(ObjectsCli, ScenesOfASetPassTheOracles) {
  const wts::ObjectSet loaded =
      wts::LoadObjectSet(*set_, wts::cli::ObjectSetOptionsFor(Sawyer(), wts::ObjectSplit::All, 1.0));
  for (const wts::ObjectSetEntry& e : loaded.objects)
    if (e.grasp_target) {
      EXPECT_GT(e.antipodal_grasps, 0) << e.name;
    }  // checked with the 2F-85
  const auto set = std::make_shared<const wts::ObjectSet>(loaded);
  for (wts::Task task : {wts::Task::Grasp, wts::Task::Place}) {
    int feasible = 0;
    for (uint64_t seed = 0; seed < 4; ++seed) {
      wts::EnvSpec spec{.type = 2, .task = task};
      spec.objects = set;
      const wts::Scene scene = wts::GenerateScene(spec, seed);
      const wts::OracleResult r = wts::ValidateScene(scene, Sawyer());
      SCOPED_TRACE(std::string(wts::ToString(task)) + " seed " + std::to_string(seed) + " target " +
                   scene.Target().kind + ": " + r.reason);
      if (task == wts::Task::Grasp) {
        EXPECT_GT(r.grasps_found, 0);
      }  // antipodal grasps on the set's target
      feasible += r.feasible ? 1 : 0;
    }
    EXPECT_GE(feasible, 2) << wts::ToString(task);
  }
}

TEST_F(ObjectsCli, EvalAndCollectRecordTheSet) {
  const std::string objects = " --objects " + set_->string() + " --objects-split train";
  const wts_test::Output e =
      Wts("eval --method naive --env 1 --episodes 1 --seed 1 --no-validate --threads 1" + objects +
          " --out " + (dir_ / "e.jsonl").string());
  ASSERT_EQ(e.code, 0) << e.err;
  const nlohmann::json eval = wts_test::LastLine(e);
  ASSERT_TRUE(eval.contains("object_set")) << eval.dump();
  EXPECT_EQ(eval["object_set"]["split"], "train");
  const std::string episode = Lines(wts::ReadFile(dir_ / "e.jsonl")).front();
  EXPECT_EQ(nlohmann::json::parse(episode)["target_kind"].get<std::string>().rfind("set:", 0), 0u) << episode;

  const wts_test::Output c =
      Wts("collect --env 1 --scenes 1 --configs-per-scene 1 --extra-negatives 0 --seed 1 "
          "--threads 1" +
          objects + " --out " + (dir_ / "c.h5").string());
  ASSERT_EQ(c.code, 0) << c.err;
  const nlohmann::json collect = wts_test::LastLine(c);
  EXPECT_EQ(collect["object_set"], eval["object_set"]);
  const wts::DatasetReader reader(dir_ / "c.h5");
  const nlohmann::json settings = nlohmann::json::parse(reader.header().settings_json);
  EXPECT_EQ(settings["object_set"], eval["object_set"]);
  EXPECT_EQ(settings["object_set"]["fingerprint"].get<std::string>().size(), 16u);
}

TEST_F(ObjectsCli, BadInputIsOneLine) {
  const std::string out = " --width 64 --height 48 --out " + (dir_ / "s").string();
  ExpectOneLineError("scene --env 1 --objects " + dir_.string() + out, "no objects");
  ExpectOneLineError("scene --env 1 --objects " + (dir_ / "nope").string() + out, "no such folder");
  ExpectOneLineError("scene --env 1 --objects " + set_->string() + " --objects-split test" + out,
                     "--objects-split test: expected train, eval or all");
  ExpectOneLineError("scene --env 1 --objects " + set_->string() + " --objects-scale 0" + out,
                     "--objects-scale");
  ExpectOneLineError("scene --env 1 --objects " + set_->string() + " --objects-use all" + out,
                     "--objects-use all");
  ExpectOneLineError("scene --env 1 --objects-split train" + out, "--objects-split: only with --objects");
  // Meshes: an empty file, a non-finite vertex, a wrong scale, a bad objects.json, no usable target.
  const fs::path bad = dir_ / "bad";
  fs::create_directories(bad);
  wts_test::WriteText(bad / "empty.stl", "");
  ExpectOneLineError("scene --env 1 --objects " + bad.string() + out, "empty.stl");
  fs::remove(bad / "empty.stl");
  wts_test::WriteText(bad / "nan.off", "OFF\n4 1 0\n0 0 0\nnan 0 0\n0 1 0\n0 0 1\n3 0 1 2\n");
  ExpectOneLineError("scene --env 1 --objects " + bad.string() + out, "nan.off");
  fs::remove(bad / "nan.off");
  wts::WriteMesh(wts::MakeBox(wts::Vec3(0.05, 0.05, 0.08)), bad / "box.off");
  ExpectOneLineError("scene --env 1 --objects " + bad.string() + " --objects-scale 100" + out, "too large");
  wts_test::WriteText(bad / "objects.json", R"({"objects": {"box.off": {"role": "lamp"}}})");
  ExpectOneLineError("scene --env 1 --objects " + bad.string() + out, "objects.box.off.role");
  wts_test::WriteText(bad / "objects.json", R"({"objects": {"box.off": {"role": "obstacle"}}})");
  ExpectOneLineError("scene --env 1 --objects " + bad.string() + out, "no object usable as a grasp target");
  ExpectOneLineError("scene --env 1 --task place --objects " + bad.string() + out,
                     "no object usable as a place target");
  ExpectOneLineError("objects check " + (dir_ / "nope").string(), "no such folder");
  EXPECT_FALSE(fs::exists(dir_ / "s" / "summary.json"));
}

}  // namespace
