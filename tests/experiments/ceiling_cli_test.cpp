// wts ceiling end to end on tiny settings (2 env-1 grasp episodes without scene validation, 3 starts, 2
// replays): the lines are well formed and follow the definitions, the file does not depend on --threads, a
// killed run (a .partial with one episode and a torn line) resumes to the same file, a shard's lines are the
// unsharded run's (and wts merge joins the shards into its file), the episodes' scenes are `wts eval`'s for
// the same flags, the summary matches the lines, and bad flags are one line, exit 2.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "wts_cli.h"

namespace {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using wts_test::ExpectOneLineError;
using wts_test::LastLine;
using wts_test::Lines;
using wts_test::Output;
using wts_test::Sealed;
using wts_test::Slurp;
using wts_test::WriteText;
using wts_test::Wts;

const std::string kFlags = "--skill grasp --env 1 --episodes 2 --seed 1 --no-validate";
const std::string kCeiling = "ceiling " + kFlags + " --starts 3 --replays 2";
// The settings line the run above writes first into its .partial.
const std::string kSettings =
    R"({"eval_settings":{"method":"ceiling","skill":"grasp","env":1,"seed":1,"episodes":2,"starts":3,)"
    R"("replays":2,"wide":false,"validate_scenes":false,"robot":"sawyer","urdf":""}})";

// Every output is made once for the suite (each run costs seconds on the shared machine).
class CeilingCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("wts_ceiling_cli_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    runs_ = new std::vector<Output>;
    runs_->push_back(Wts(kCeiling + " --threads 1 --out " + P("one.jsonl")));                          // 0
    runs_->push_back(Wts(kCeiling + " --threads 2 --out " + P("two.jsonl")));                          // 1
    runs_->push_back(Wts(kCeiling + " --threads 1 --shard 1/2 --out " + P("s1.jsonl")));               // 2
    runs_->push_back(Wts("eval --method naive " + kFlags + " --threads 2 --out " + P("eval.jsonl")));  // 3
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete runs_;
  }
  void SetUp() override {
    for (size_t i = 0; i < runs_->size(); ++i)
      ASSERT_EQ((*runs_)[i].code, 0) << "run " << i << ": " << (*runs_)[i].err;
  }
  static std::string P(const std::string& name) { return (*dir_ / name).string(); }
  static const Output& Run(size_t i) { return (*runs_)[i]; }

  static fs::path* dir_;
  static std::vector<Output>* runs_;
};
fs::path* CeilingCli::dir_ = nullptr;
std::vector<Output>* CeilingCli::runs_ = nullptr;

TEST_F(CeilingCli, LinesAreWellFormedAndFollowTheDefinitions) {
  const std::vector<std::string> lines = Lines(Slurp(P("one.jsonl")));
  ASSERT_EQ(lines.size(), 2u);
  int ceilings = 0, any = 0;
  for (int e = 0; e < 2; ++e) {
    const Json j = Json::parse(lines[e]);
    EXPECT_EQ(j["method"], "ceiling");
    EXPECT_EQ(j["env"], 1);
    EXPECT_EQ(j["task"], "grasp");
    EXPECT_EQ(j["episode"], e) << "sorted by episode";
    EXPECT_EQ(j["replays"], 2);
    EXPECT_TRUE(j["scene_seed"].is_number_unsigned());
    EXPECT_FALSE(j["target_kind"].get<std::string>().empty());
    EXPECT_EQ(j["status"], "ok") << "an open table always has a viewing start";
    const Json& starts = j["starts"];
    ASSERT_TRUE(starts.is_array());
    EXPECT_EQ(j["starts_drawn"], starts.size());
    EXPECT_GE(starts.size(), 1u);
    EXPECT_LE(starts.size(), 3u);
    int best = 0;
    for (const Json& s : starts) {
      EXPECT_EQ(s["q"].size(), 7u);
      const int k = s["successes"].get<int>();
      EXPECT_GE(k, 0);
      EXPECT_LE(k, 2);
      int failed = 0;
      for (const auto& [reason, n] : s["reasons"].items()) {
        EXPECT_NE(reason, "success");
        failed += n.get<int>();
      }
      EXPECT_EQ(k + failed, 2) << "every replay is a success or a failure reason";
      best = std::max(best, k);
    }
    EXPECT_EQ(j["best"], best);
    EXPECT_EQ(j["ceiling"], best >= 2) << "ceil(0.8 * 2) = 2";
    EXPECT_EQ(j["any_success"], best > 0);
    ceilings += j["ceiling"].get<bool>();
    any += j["any_success"].get<bool>();
    EXPECT_EQ(lines[e].find("\"ms\""), std::string::npos) << "no timings in the lines";
  }
  const Json s = LastLine(Run(0));
  for (const char* key : {"method",
                          "skill",
                          "env",
                          "seed",
                          "episodes",
                          "starts",
                          "replays",
                          "wide",
                          "validate_scenes",
                          "ceiling_threshold",
                          "ceiling_rate",
                          "any_success_rate",
                          "mean_start_success",
                          "repeatability",
                          "failures",
                          "starts_drawn",
                          "replays_run",
                          "resumed_episodes",
                          "out",
                          "threads",
                          "seconds"})
    EXPECT_TRUE(s.contains(key)) << key << " in " << s.dump();
  EXPECT_EQ(s["method"], "ceiling");
  EXPECT_EQ(s["episodes"], 2);
  EXPECT_EQ(s["ceiling_threshold"], 2);
  EXPECT_DOUBLE_EQ(s["ceiling_rate"].get<double>(), ceilings / 2.0);
  EXPECT_DOUBLE_EQ(s["any_success_rate"].get<double>(), any / 2.0);
  EXPECT_GE(s["mean_start_success"].get<double>(), 0.0);
  EXPECT_LE(s["mean_start_success"].get<double>(), s["any_success_rate"].get<double>());
  EXPECT_EQ(s["replays_run"], 2 * s["starts_drawn"].get<int>());
  long failures = 0;
  for (const auto& [reason, n] : s["failures"].items()) failures += n.get<long>();
  EXPECT_LE(failures, s["replays_run"].get<long>());
  EXPECT_EQ(s["resumed_episodes"], 0);
  EXPECT_FALSE(fs::exists(P("one.jsonl.partial")));
}

TEST_F(CeilingCli, FileDoesNotDependOnThreads) {
  EXPECT_FALSE(Slurp(P("one.jsonl")).empty());
  EXPECT_EQ(Slurp(P("one.jsonl")), Slurp(P("two.jsonl")));
  const Json a = LastLine(Run(0)), b = LastLine(Run(1));
  for (const char* key :
       {"ceiling_rate", "any_success_rate", "mean_start_success", "repeatability", "failures"})
    EXPECT_EQ(a[key], b[key]) << key;
}

TEST_F(CeilingCli, ScenesAreTheEvaluationsScenes) {
  const std::vector<std::string> ceiling = Lines(Slurp(P("one.jsonl"))), eval = Lines(Slurp(P("eval.jsonl")));
  ASSERT_EQ(ceiling.size(), 2u);
  ASSERT_EQ(eval.size(), 2u);
  for (size_t e = 0; e < 2; ++e) {
    const Json c = Json::parse(ceiling[e]), v = Json::parse(eval[e]);
    EXPECT_EQ(c["scene_seed"], v["scene_seed"]) << "episode " << e;
    EXPECT_EQ(c["scene_attempts"], v["scene_attempts"]);
    EXPECT_EQ(c["target_kind"], v["target_kind"]);
  }
}

TEST_F(CeilingCli, ShardLinesAreTheUnshardedRunsLines) {
  const std::vector<std::string> whole = Lines(Slurp(P("one.jsonl"))), shard = Lines(Slurp(P("s1.jsonl")));
  ASSERT_EQ(shard.size(), 2u);  // the settings line, then episode 1
  EXPECT_EQ(Json::parse(shard[0])["eval_settings"]["shard"], "1/2");
  EXPECT_EQ(Json::parse(shard[0])["eval_settings"]["method"], "ceiling");
  EXPECT_EQ(shard[1], whole[1]);
  const Json s = LastLine(Run(2));
  EXPECT_EQ(s["shard"], "1/2");
  EXPECT_EQ(s["shard_episodes"], 1);

  // wts merge joins the shards into the unsharded run's file, byte for byte.
  const Output s0 = Wts(kCeiling + " --threads 1 --shard 0/2 --out " + P("s0.jsonl"));
  ASSERT_EQ(s0.code, 0) << s0.err;
  const Output m = Wts("merge --out " + P("merged.jsonl") + " " + P("s1.jsonl") + " " + P("s0.jsonl"));
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_EQ(Slurp(P("merged.jsonl")), Slurp(P("one.jsonl")));
}

TEST_F(CeilingCli, KilledRunResumesToTheSameFile) {
  // What a run killed during episode 1 leaves: the settings line, episode 0 sealed, half of episode 1.
  const std::vector<std::string> lines = Lines(Slurp(P("one.jsonl")));
  ASSERT_EQ(lines.size(), 2u);
  const std::string out = P("resumed.jsonl");
  WriteText(out + ".partial",
            kSettings + "\n" + Sealed(kSettings, lines[0]) + "\n" + lines[1].substr(0, lines[1].size() / 2));
  const Output r = Wts(kCeiling + " --threads 2 --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(LastLine(r)["resumed_episodes"], 1) << r.out;
  EXPECT_EQ(Slurp(out), Slurp(P("one.jsonl")));
  EXPECT_EQ(LastLine(r)["ceiling_rate"], LastLine(Run(0))["ceiling_rate"])
      << "the summary covers the resumed";
  EXPECT_FALSE(fs::exists(out + ".partial"));

  // A .partial of other flags is refused, one line; a finished file is never overwritten.
  const std::string other = P("other.jsonl");
  WriteText(other + ".partial", kSettings + "\n");
  ExpectOneLineError("ceiling " + kFlags + " --starts 4 --replays 2 --out " + other, "other flags");
  ExpectOneLineError(kCeiling + " --out " + out, "exists");
}

TEST_F(CeilingCli, BadFlagsAreOneLineExitTwo) {
  const std::string out = " --out " + P("bad.jsonl");
  ExpectOneLineError("ceiling --skill pour --env 1 --episodes 1" + out, "--skill");
  ExpectOneLineError("ceiling --env 7 --episodes 1" + out, "--env");
  ExpectOneLineError("ceiling --env 1 --episodes 0" + out, "--episodes");
  ExpectOneLineError("ceiling --env 1 --episodes 1 --starts 0" + out, "--starts");
  ExpectOneLineError("ceiling --env 1 --episodes 1 --replays 0" + out, "--replays");
  ExpectOneLineError("ceiling --env 1 --episodes 1 --shard 2/2" + out, "--shard");
  ExpectOneLineError("ceiling --env 1 --episodes 1 --shard 1/2" + out, "--shard");  // no episode 1
  ExpectOneLineError("ceiling --env 1 --episodes 1", "--out");
  ExpectOneLineError("ceiling --env 1 --episodes 1 --robot nao" + out, "nao");
  EXPECT_FALSE(fs::exists(P("bad.jsonl")));
  EXPECT_FALSE(fs::exists(P("bad.jsonl.partial")));
}

}  // namespace
