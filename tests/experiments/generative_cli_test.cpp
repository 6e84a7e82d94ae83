// The Generative baseline end to end: `wts train --model cvae` on two tiny datasets made with `wts collect`
// (env 1), then `wts eval --method generative` and `wts demo --method generative` with the checkpoint. The
// checkpoint records both datasets' fingerprints like an affordance model's; the parameters do not depend
// on --threads; the result rows and the summary name the method and its settings; misuse is one line, exit 2.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "learning/cvae.h"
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

class GenerativeCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("wts_generative_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    a_ = dir_ / "a.h5";
    b_ = dir_ / "b.h5";
    const Output c1 =
        Wts("collect --skill grasp --env 1 --scenes 3 --configs-per-scene 5 --seed 3 --threads 2 --out " +
            a_.string());
    const Output c2 =
        Wts("collect --skill grasp --env 1 --scenes 2 --configs-per-scene 5 --seed 4 --threads 2 --out " +
            b_.string());
    ok_ = c1.code == 0 && c2.code == 0;
    err_ = c1.err + c2.err;
    config_ = dir_ / "tiny.yaml";
    WriteText(config_,
              "preset: small\noverrides: {max1: 16, K1: 8, max2: 4, K2: 8, a: 8, b: 8, C: 16, G: 16}\n");
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  void SetUp() override { ASSERT_TRUE(ok_) << err_; }

  static std::string TrainArgs(const fs::path& out, int threads) {
    return "train --model cvae --data " + a_.string() + "," + b_.string() + " --config " + config_.string() +
           " --epochs 3 --batch 8 --seed 1 --lr 1e-3 --val-fraction 0.3 --latent 4 --threads " +
           std::to_string(threads) + " --out " + out.string();
  }

  static fs::path dir_, a_, b_, config_;
  static bool ok_;
  static std::string err_;
};
fs::path GenerativeCli::dir_, GenerativeCli::a_, GenerativeCli::b_, GenerativeCli::config_;
bool GenerativeCli::ok_ = false;
std::string GenerativeCli::err_;

TEST_F(GenerativeCli, TrainRecordsTheDatasetsAndEvalAndDemoRunTheMethod) {
  const fs::path one = dir_ / "one.wtsm", two = dir_ / "two.wtsm";
  const Output t1 = Wts(TrainArgs(one, 1));
  ASSERT_EQ(t1.code, 0) << t1.err;
  const Output t2 = Wts(TrainArgs(two, 2));
  ASSERT_EQ(t2.code, 0) << t2.err;
  EXPECT_NE(t1.err.find("epoch 3/3: loss"), std::string::npos) << t1.err;
  EXPECT_NE(t1.err.find("val loss"), std::string::npos) << t1.err;
  const json s = LastLine(t1);
  EXPECT_EQ(s["model"], "cvae");
  EXPECT_EQ(s["latent"], 4);
  EXPECT_GE(s["best_epoch"].get<int>(), 1);
  EXPECT_TRUE(s["val_loss"].is_number()) << s.dump();
  // trained on the positives only
  long positives = 0;
  for (const fs::path& d : {a_, b_}) {
    const wts::DatasetReader reader(d);
    for (int i = 0; i < reader.NumScenes(); ++i) {
      const wts::SceneRecord r = reader.ReadScene(i);
      if (r.target_points.empty()) continue;
      for (const wts::Sample& x : r.samples) positives += x.label == 1 ? 1 : 0;
    }
  }
  EXPECT_EQ(s["samples"], positives);
  EXPECT_EQ(s["train_samples"].get<long>() + s["val_samples"].get<long>(), positives);

  json h1, h2;
  const auto m1 = wts::learning::LoadCvae(one.string(), &h1);
  const auto m2 = wts::learning::LoadCvae(two.string(), &h2);
  EXPECT_TRUE(m1->parameters() == m2->parameters()) << "the parameters must not depend on --threads";
  EXPECT_EQ(m1->config().dof, 7);
  EXPECT_EQ(m1->settings().Z, 4);
  EXPECT_EQ(m1->config().overrides["pos_scale"], 10.0);
  const json& extra = h1["extra"];
  EXPECT_EQ(extra["robot"], "sawyer");
  EXPECT_EQ(extra["skill"], "grasp");
  ASSERT_EQ(extra["data"]["datasets"].size(), 2u);
  EXPECT_EQ(extra["data"]["datasets"][0]["fingerprint"], Hex(wts::DatasetFingerprint(a_)));
  EXPECT_EQ(extra["data"]["datasets"][1]["fingerprint"], Hex(wts::DatasetFingerprint(b_)));
  EXPECT_EQ(extra["data"]["datasets"][1]["file"], "b.h5");
  EXPECT_EQ(extra["training"]["epochs"], 3);
  EXPECT_EQ(extra["summary"]["best_epoch"], s["best_epoch"]);
  EXPECT_EQ(extra["summary"]["epochs"].size(), 3u);

  // eval: one line per episode, method "generative" with its detail; the summary names the settings
  const fs::path res = dir_ / "g.jsonl";
  const Output e =
      Wts("eval --method generative --model " + one.string() +
          " --skill grasp --env 1 --episodes 2 --seed 2 --samples 8 --threads 2 --out " + res.string());
  ASSERT_EQ(e.code, 0) << e.err;
  const std::vector<std::string> lines = Lines(Slurp(res));
  ASSERT_EQ(lines.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    const json j = json::parse(lines[static_cast<size_t>(k)]);
    EXPECT_EQ(j["method"], "generative");
    EXPECT_EQ(j["episode"], k);
    const std::string reason = j["reason"];
    if (reason != "no_valid_scene" && reason != "target_not_visible") {
      ASSERT_TRUE(j.contains("method_detail")) << lines[static_cast<size_t>(k)];
      EXPECT_EQ(j["method_detail"]["samples"], 8);
      EXPECT_LE(j["method_detail"]["drawn"].get<int>(), 8);
    }
    if (reason == "generative:no_feasible_sample") {
      EXPECT_EQ(j["method_detail"]["chosen"], -1);
    }
  }
  const json es = LastLine(e);
  EXPECT_EQ(es["method"], "generative");
  EXPECT_EQ(es["model"], one.string());
  EXPECT_EQ(es["samples"], 8);
  EXPECT_FALSE(es.contains("solver"));
  // wts view re-simulates a generative episode (and checks it equals its line) with the same flags.
  const fs::path page = dir_ / "g.html";
  const Output v = Wts("view --results " + res.string() + " --episode 1 --seed 2 --samples 8 --model " +
                       one.string() + " --out " + page.string());
  if (v.err.find("three.js is not installed") == std::string::npos || std::getenv("CI") != nullptr) {
    ASSERT_EQ(v.code, 0) << v.err;
    EXPECT_TRUE(fs::exists(page));
  }

  const fs::path demo = dir_ / "demo";
  const Output d =
      Wts("demo --method generative --model " + one.string() + " --env 1 --out " + demo.string());
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_NE(d.out.find("samples:"), std::string::npos) << d.out;
  const json start = json::parse(Slurp(demo / "start.json"));
  EXPECT_EQ(start["method"], "generative");
  EXPECT_EQ(start["detail"]["samples"], 16);
  EXPECT_EQ(json::parse(Slurp(demo / "result.json"))["method"], "generative");
}

TEST_F(GenerativeCli, MisuseIsOneLineExitTwo) {
  const fs::path g = dir_ / "misuse.wtsm";
  ASSERT_EQ(Wts(TrainArgs(g, 1)).code, 0);
  const fs::path graph = dir_ / "graph.wtsm";
  wts_test::WriteTinyModel(graph, "grasp");
  const std::string out = " --skill grasp --env 1 --episodes 1 --out " + (dir_ / "x.jsonl").string();
  ExpectOneLineError("eval --method ours --model " + g.string() + out, "is a cvae model");
  ExpectOneLineError("eval --method generative --model " + graph.string() + out,
                     "is a graph model, not a cvae");
  ExpectOneLineError("eval --method generative" + out, "--method generative needs a cvae checkpoint");
  ExpectOneLineError("eval --method naive --model " + g.string() + out, "only --method ours or generative");
  ExpectOneLineError("eval --method naive --samples 3" + out, "--samples");
  ExpectOneLineError("eval --method generative --model " + g.string() +
                         " --skill place --env 1 --episodes 1 --out " + (dir_ / "x.jsonl").string(),
                     "trained for skill grasp");
  EXPECT_FALSE(fs::exists(dir_ / "x.jsonl.partial"));
  const std::string data = " --data " + a_.string() + " --out " + (dir_ / "y.wtsm").string();
  ExpectOneLineError("train --model cvae --resume" + data, "--resume: not supported for --model cvae");
  ExpectOneLineError("train --model cvae --pos-weight 2" + data, "--pos-weight");
  ExpectOneLineError("train --model graph --latent 4" + data, "--latent");
  ExpectOneLineError(
      "demo --method generative --model " + graph.string() + " --env 1 --out " + (dir_ / "d").string(),
      "is a graph model, not a cvae");
}

}  // namespace
