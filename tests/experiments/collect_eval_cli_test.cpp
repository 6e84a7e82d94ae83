// wts collect | eval end to end: the dataset does not depend on --threads, an interrupted collection resumes
// to the same dataset, eval writes one line per episode and its summary, and bad input is one line, exit 2.
// CI-sized: 2 scenes x 3 configurations (env 2), 3 episodes (env 1).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "geometry/scene.h"
#include "robot/robot_model.h"
#include "sim/dataset.h"
#include "sim/episode.h"
#include "wts_cli.h"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using wts_test::ExpectOneLineError;
using wts_test::Hex;
using wts_test::LastLine;
using wts_test::Lines;
using wts_test::Output;
using wts_test::Sealed;
using wts_test::Slurp;
using wts_test::WriteText;
using wts_test::Wts;

class CollectEvalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("wts_collect_eval_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

constexpr uint64_t kSeed = 3;
const std::string kCollectArgs = "collect --skill grasp --env 2 --scenes 2 --configs-per-scene 3 --seed 3";

TEST_F(CollectEvalCli, CollectDatasetDoesNotDependOnThreads) {
  const fs::path one = dir_ / "one.h5", two = dir_ / "two.h5";
  const Output a = Wts(kCollectArgs + " --threads 1 --out " + one.string());
  ASSERT_EQ(a.code, 0) << a.err;
  const Output b = Wts(kCollectArgs + " --threads 2 --out " + two.string());
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_FALSE(fs::exists(one.string() + ".partial"));
  const uint64_t f1 = wts::DatasetFingerprint(one), f2 = wts::DatasetFingerprint(two);
  EXPECT_EQ(f1, f2) << "the dataset must not depend on --threads";

  const json s = LastLine(b);
  for (const char* key : {"out", "scenes", "samples", "positives", "negatives", "extra_negatives",
                          "resumed_scenes", "reasons", "seconds"})
    EXPECT_TRUE(s.contains(key)) << key << " in " << s.dump();
  EXPECT_EQ(s["scenes"], 2);
  EXPECT_EQ(s["resumed_scenes"], 0);
  EXPECT_EQ(s["fingerprint"], Hex(f2));
  EXPECT_GT(s["samples"].get<long>(), 0);
  EXPECT_EQ(s["samples"].get<long>(), s["positives"].get<long>() + s["negatives"].get<long>());
  long reasons = 0;
  for (const auto& [reason, n] : s["reasons"].items()) reasons += n.get<long>();
  EXPECT_EQ(reasons, s["negatives"].get<long>());
  EXPECT_EQ(LastLine(a)["samples"], s["samples"]);
  EXPECT_EQ(LastLine(a)["reasons"], s["reasons"]);

  const wts::DatasetReader reader(two);
  EXPECT_EQ(reader.NumScenes(), 2);
  EXPECT_EQ(reader.header().skill, "grasp");
  EXPECT_EQ(reader.header().nq, 7);
}

TEST_F(CollectEvalCli, InterruptedCollectResumesToTheSameDataset) {
  // Scene 0 written by the library exactly as the CLI would, then the process "dies" (no Finish).
  const fs::path out = dir_ / "resumed.h5", fresh = dir_ / "fresh.h5";
  wts::RobotModel model = wts::RobotModel::Shipped("sawyer");
  model.X_WB = wts::RobotBasePose();
  wts::CollectOptions options;
  options.episode = wts::DefaultEpisodeOptions(2, wts::Task::Grasp);
  options.configs_per_scene = 3;
  wts::DatasetHeader header;
  header.skill = "grasp";
  header.robot = model.name();
  header.nq = model.nq();
  header.joint_names = model.joint_names();
  header.settings_json = wts::CollectSettingsJson(options, kSeed, 2);
  {
    wts::DatasetWriter writer = wts::DatasetWriter::Create(out, header);
    writer.WriteScene(0, wts::CollectScene(model, options, kSeed, 0));
  }
  ASSERT_TRUE(fs::exists(out.string() + ".partial"));
  ASSERT_FALSE(fs::exists(out));

  const Output r = Wts(kCollectArgs + " --threads 2 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(LastLine(r)["resumed_scenes"], 1) << r.out;
  EXPECT_FALSE(fs::exists(out.string() + ".partial"));
  const Output f = Wts(kCollectArgs + " --threads 2 --out " + fresh.string());
  ASSERT_EQ(f.code, 0) << f.err;
  EXPECT_EQ(wts::DatasetFingerprint(out), wts::DatasetFingerprint(fresh));
  EXPECT_EQ(LastLine(r)["samples"], LastLine(f)["samples"]) << "the summary covers the resumed scenes too";
  EXPECT_EQ(LastLine(r)["reasons"], LastLine(f)["reasons"]);

  // A .partial of other settings is refused, not mixed in.
  const fs::path other = dir_ / "other.h5";
  { wts::DatasetWriter writer = wts::DatasetWriter::Create(other, header); }
  const Output m = Wts(kCollectArgs + " --threads 2 --extra-negatives 0.5 --out " + other.string());
  EXPECT_EQ(m.code, 2) << m.err;
  EXPECT_EQ(std::count(m.err.begin(), m.err.end(), '\n'), 1) << m.err;
}

TEST_F(CollectEvalCli, EvalWritesOneLinePerEpisodeAndResumes) {
  const fs::path out = dir_ / "results.jsonl";
  const std::string args = "eval --method naive --skill grasp --env 1 --episodes 3 --seed 1 --threads 2";
  const Output o = Wts(args + " --out " + out.string());
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_FALSE(fs::exists(out.string() + ".partial"));
  EXPECT_FALSE(fs::exists(out.string() + ".tmp"));
  const std::vector<std::string> lines = Lines(Slurp(out));
  ASSERT_EQ(lines.size(), 3u);
  for (int e = 0; e < 3; ++e) {
    const json j = json::parse(lines[e]);
    EXPECT_EQ(j["episode"], e) << "sorted by episode";
  }
  const json s = LastLine(o);
  for (const char* key :
       {"method", "skill", "env", "seed", "episodes", "success_rate", "failures", "episode_ms_median"})
    EXPECT_TRUE(s.contains(key)) << key << " in " << s.dump();
  EXPECT_EQ(s["episodes"], 3);
  EXPECT_EQ(s["method"], "naive");
  const double rate = s["success_rate"].get<double>();
  EXPECT_GE(rate, 0.0);
  EXPECT_LE(rate, 1.0);
  int failed = 0;
  for (const auto& [reason, n] : s["failures"].items()) failed += n.get<int>();
  EXPECT_NEAR(rate, (3 - failed) / 3.0, 1e-9);

  // Resume: a .partial holding episodes 0 and 2 and a torn line; only episode 1 is run again.
  const fs::path again = dir_ / "again.jsonl";
  const std::string settings =
      R"({"eval_settings":{"method":"naive","skill":"grasp","env":1,"seed":1,"episodes":3,)"
      R"("validate_scenes":true,"robot":"sawyer","urdf":""}})";
  WriteText(again.string() + ".partial", settings + "\n" + Sealed(settings, lines[0]) + "\n" +
                                             Sealed(settings, lines[2]) + "\n" +
                                             lines[1].substr(0, lines[1].size() / 2));
  const Output r = Wts(args + " --out " + again.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(LastLine(r)["resumed_episodes"], 2) << r.out;
  const std::vector<std::string> resumed = Lines(Slurp(again));
  ASSERT_EQ(resumed.size(), 3u);
  EXPECT_EQ(resumed[0], lines[0]);
  EXPECT_EQ(resumed[2], lines[2]);
  const json a = json::parse(lines[1]), b = json::parse(resumed[1]);
  for (const char* key : {"episode", "scene_seed", "success", "reason"}) EXPECT_EQ(a[key], b[key]) << key;
  EXPECT_EQ(LastLine(r)["success_rate"], s["success_rate"]);
  EXPECT_FALSE(fs::exists(again.string() + ".partial"));
}

TEST_F(CollectEvalCli, BadInputIsOneLineExitTwo) {
  const std::string out = (dir_ / "x.h5").string(), res = (dir_ / "x.jsonl").string();
  ExpectOneLineError("collect --env 7 --scenes 1 --out " + out, "--env: Value 7");
  ExpectOneLineError("collect --skill pour --env 1 --scenes 1 --out " + out, "--skill: pour");
  ExpectOneLineError("collect --env 1 --scenes 0 --out " + out, "--scenes: Value 0");
  ExpectOneLineError("collect --env 1 --scenes 1 --configs-per-scene 0 --out " + out,
                     "--configs-per-scene: Value 0");
  ExpectOneLineError("collect --env 1 --scenes 1 --threads -1 --out " + out, "--threads: Value -1");
  ExpectOneLineError("collect --env 1 --scenes 1 --extra-negatives 2 --out " + out, "--extra-negatives 2");
  ExpectOneLineError("collect --env 1 --scenes 1 --noise fancy --out " + out, "fancy");
  ExpectOneLineError("eval --method pour --env 1 --episodes 1 --out " + res, "--method: pour");
  ExpectOneLineError("eval --method ours --env 1 --episodes 1 --out " + res,
                     "--model");  // ours needs a model
  ExpectOneLineError("eval --skill pour --env 1 --episodes 1 --out " + res, "--skill: pour");
  ExpectOneLineError("eval --env 7 --episodes 1 --out " + res, "--env: Value 7");
  ExpectOneLineError("eval --env 1 --episodes 0 --out " + res, "--episodes: Value 0");
  ExpectOneLineError("eval --env 1 --episodes 1 --threads -2 --out " + res, "--threads: Value -2");
  ExpectOneLineError("eval --env 1 --episodes 1 --start-self-margin 0.5 --out " + res, "--start-self-margin");
  ExpectOneLineError("eval --env 1 --episodes 1 --start-self-margin nan --out " + res, "--start-self-margin");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".partial"));
  EXPECT_FALSE(fs::exists(res + ".partial"));

  // A finished dataset is never overwritten (nor resumed into): a cheap hand-made one.
  const fs::path done = dir_ / "done.h5";
  wts::DatasetHeader header;
  header.skill = "grasp";
  header.robot = "sawyer";
  header.nq = 7;
  header.joint_names = {"j0", "j1", "j2", "j3", "j4", "j5", "j6"};
  wts::SceneRecord record;
  record.samples.push_back({Eigen::VectorXd::Zero(7), 0, "test"});
  {
    wts::DatasetWriter writer = wts::DatasetWriter::Create(done, header);
    writer.WriteScene(0, record);
    writer.Finish();
  }
  const uint64_t before = wts::DatasetFingerprint(done);
  ExpectOneLineError(kCollectArgs + " --out " + done.string(), "exists");
  EXPECT_EQ(wts::DatasetFingerprint(done), before);
  EXPECT_FALSE(fs::exists(done.string() + ".partial"));
  // A .partial of another run is refused, not mixed in: a line without this run's checksum, and one with it
  // that names another environment.
  const fs::path mixed = dir_ / "mixed.jsonl";
  const std::string foreign = "{\"method\":\"naive\",\"env\":1,\"task\":\"grasp\",\"episode\":0}";
  WriteText(mixed.string() + ".partial", foreign + "\n");
  ExpectOneLineError("eval --env 2 --episodes 1 --out " + mixed.string(),
                     "mixed.jsonl.partial: line 1: checksum does not match");
  const std::string settings =
      R"({"eval_settings":{"method":"naive","skill":"grasp","env":2,"seed":0,"episodes":1,)"
      R"("validate_scenes":true,"robot":"sawyer","urdf":""}})";
  WriteText(mixed.string() + ".partial", settings + "\n" + Sealed(settings, foreign) + "\n");
  ExpectOneLineError("eval --env 2 --episodes 1 --out " + mixed.string(), "\"env\" is 1");
  EXPECT_FALSE(fs::exists(mixed));
  WriteText(res, "{}\n");
  ExpectOneLineError("eval --env 1 --episodes 1 --out " + res, "exists");
  EXPECT_EQ(Slurp(res), "{}\n");
}

}  // namespace
