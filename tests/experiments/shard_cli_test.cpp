// wts collect | eval --shard i/N and wts merge end to end: the shards' outputs merged equal the unsharded
// run's (eval: the same episode lines apart from their timings, byte for byte once "ms" is dropped, and the
// merged file is exactly the shards' lines sorted by episode; collect: the same dataset content, header
// included), a .partial of another shard is refused, and bad --shard values and bad merges (missing,
// duplicate, mixed settings, unsharded or unfinished inputs) are one line, exit 2.
// CI-sized: 4 env-1 episodes (no scene validation) in 2 shards; 3 env-1 scenes x 2 configurations in 2
// shards.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sim/dataset.h"
#include "wts_cli.h"

namespace {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using wts_test::ExpectOneLineError;
using wts_test::Hex;
using wts_test::LastLine;
using wts_test::Lines;
using wts_test::Output;
using wts_test::Sealed;
using wts_test::Slurp;
using wts_test::WriteText;
using wts_test::Wts;

const std::string kEval = "eval --method naive --skill grasp --env 1 --episodes 4 --no-validate";
const std::string kCollect = "collect --skill grasp --env 1 --scenes 3 --configs-per-scene 2";

// Every output is made once for the suite (each run costs seconds on the shared machine).
class ShardCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("wts_shard_cli_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    runs_ = new std::vector<Output>;
    auto run = [](const std::string& args) {
      runs_->push_back(Wts(args));
      return runs_->back();
    };
    run(kEval + " --seed 1 --threads 2 --out " + P("whole.jsonl"));                 // 0
    run(kEval + " --seed 1 --threads 1 --shard 0/2 --out " + P("s0.jsonl"));        // 1
    run(kEval + " --seed 1 --threads 2 --shard 1/2 --out " + P("s1.jsonl"));        // 2
    run(kEval + " --seed 2 --threads 1 --shard 1/2 --out " + P("s1_seed2.jsonl"));  // 3
    run(kCollect + " --seed 3 --threads 2 --out " + P("whole.h5"));                 // 4
    run(kCollect + " --seed 3 --threads 2 --shard 0/2 --out " + P("s0.h5"));        // 5
    run(kCollect + " --seed 3 --threads 1 --shard 1/2 --out " + P("s1.h5"));        // 6
    run(kCollect + " --seed 4 --threads 1 --shard 1/2 --out " + P("s1_seed4.h5"));  // 7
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
fs::path* ShardCli::dir_ = nullptr;
std::vector<Output>* ShardCli::runs_ = nullptr;

// An episode line without its timings ("ms"; Naive has no method_detail), dumped in its own key order.
std::string WithoutTimings(const std::string& line) {
  Json j = Json::parse(line);
  j.erase("ms");
  return j.dump();
}

TEST_F(ShardCli, EvalShardHoldsItsSettingsAndEpisodes) {
  const std::vector<std::string> s0 = Lines(Slurp(P("s0.jsonl"))), s1 = Lines(Slurp(P("s1.jsonl")));
  ASSERT_EQ(s0.size(), 3u);  // settings line + episodes 0, 2
  ASSERT_EQ(s1.size(), 3u);  // settings line + episodes 1, 3
  EXPECT_EQ(Json::parse(s0[0])["eval_settings"]["shard"], "0/2");
  EXPECT_EQ(Json::parse(s1[0])["eval_settings"]["shard"], "1/2");
  EXPECT_EQ(Json::parse(s0[1])["episode"], 0);
  EXPECT_EQ(Json::parse(s0[2])["episode"], 2);
  EXPECT_EQ(Json::parse(s1[1])["episode"], 1);
  EXPECT_EQ(Json::parse(s1[2])["episode"], 3);
  const Json summary = LastLine(Run(1));
  EXPECT_EQ(summary["shard"], "0/2");
  EXPECT_EQ(summary["shard_episodes"], 2);
  EXPECT_EQ(summary["episodes"], 4);
  int failed = 0;
  for (const auto& [reason, n] : summary["failures"].items()) failed += n.get<int>();
  EXPECT_EQ(summary["successes"].get<int>() + failed, 2) << "the summary counts the shard's episodes";
  EXPECT_FALSE(fs::exists(P("s0.jsonl.partial")));
}

TEST_F(ShardCli, MergedEvalShardsEqualTheUnshardedRun) {
  const std::string merged = P("merged.jsonl");
  const Output m = Wts("merge --out " + merged + " " + P("s1.jsonl") + " " + P("s0.jsonl"));  // any order
  ASSERT_EQ(m.code, 0) << m.err;
  const std::vector<std::string> whole = Lines(Slurp(P("whole.jsonl")));
  const std::vector<std::string> s0 = Lines(Slurp(P("s0.jsonl"))), s1 = Lines(Slurp(P("s1.jsonl")));
  // Byte for byte the shards' episode lines in episode order, newline-terminated, no settings line.
  EXPECT_EQ(Slurp(merged), s0[1] + "\n" + s1[1] + "\n" + s0[2] + "\n" + s1[2] + "\n");
  // ... and the unsharded run's lines apart from the timings.
  const std::vector<std::string> lines = Lines(Slurp(merged));
  ASSERT_EQ(lines.size(), whole.size());
  ASSERT_EQ(whole.size(), 4u);
  for (size_t e = 0; e < whole.size(); ++e)
    EXPECT_EQ(WithoutTimings(lines[e]), WithoutTimings(whole[e])) << "episode " << e;
  EXPECT_FALSE(fs::exists(merged + ".tmp"));

  // The unsharded eval's summary, key for key, apart from the run's own facts.
  const Json a = LastLine(Run(0)), b = LastLine(m);
  std::vector<std::string> keys_a, keys_b;
  for (const auto& [k, v] : a.items()) keys_a.push_back(k);
  for (const auto& [k, v] : b.items()) keys_b.push_back(k);
  EXPECT_EQ(keys_a, keys_b);
  for (const auto& [k, v] : a.items()) {
    if (k == "out" || k == "seconds" || k == "threads" || k == "episode_ms_median") continue;
    EXPECT_EQ(b[k], v) << k;
  }
  EXPECT_EQ(b["out"], merged);
}

TEST_F(ShardCli, EvalShardResumesItsOwnPartial) {
  const std::string out = P("resumed_s1.jsonl");
  const std::vector<std::string> s1 = Lines(Slurp(P("s1.jsonl")));  // settings, episodes 1 and 3
  WriteText(out + ".partial", s1[0] + "\n" + Sealed(s1[0], s1[2]) + "\n");
  const Output r = Wts(kEval + " --seed 1 --threads 1 --shard 1/2 --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(LastLine(r)["resumed_episodes"], 1);
  const std::vector<std::string> lines = Lines(Slurp(out));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], s1[0]);
  EXPECT_EQ(WithoutTimings(lines[1]), WithoutTimings(s1[1]));
  EXPECT_EQ(lines[2], s1[2]) << "the resumed line is kept as it was";
  // A .partial of this shard holding an episode of another one is refused (even with this run's checksum).
  const std::string bad = P("bad_s1.jsonl");
  WriteText(bad + ".partial", s1[0] + "\n" + Sealed(s1[0], Lines(Slurp(P("s0.jsonl")))[1]) + "\n");
  ExpectOneLineError(kEval + " --seed 1 --shard 1/2 --out " + bad, "not in --shard 1/2");
}

TEST_F(ShardCli, CollectShardResumesItsOwnPartial) {
  const std::string out = P("resumed_s0.h5");
  const wts::DatasetReader s0(P("s0.h5"));
  {
    wts::DatasetWriter writer = wts::DatasetWriter::Create(out, s0.header());
    writer.WriteScene(1, s0.ReadScene(1));  // the shard's scene 1 (scene 2 of the run), then a "crash"
  }
  const Output r = Wts(kCollect + " --seed 3 --threads 1 --shard 0/2 --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(LastLine(r)["resumed_scenes"], 1);
  EXPECT_EQ(wts::DatasetFingerprint(out), wts::DatasetFingerprint(P("s0.h5")));
  EXPECT_EQ(LastLine(r)["samples"], LastLine(Run(5))["samples"]);
}

TEST_F(ShardCli, EvalRefusesAPartialOfAnotherShard) {
  const std::string out = P("other_shard.jsonl");
  const std::string settings0 = Lines(Slurp(P("s0.jsonl")))[0];
  WriteText(out + ".partial", settings0 + "\n");
  ExpectOneLineError(kEval + " --seed 1 --shard 1/2 --out " + out, "other flags");
  EXPECT_EQ(Slurp(out + ".partial"), settings0 + "\n") << "left as it was";
  ExpectOneLineError(kEval + " --seed 1 --out " + out, "other flags");  // nor resumed unsharded
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(ShardCli, CollectShardsMergeToTheUnshardedDataset) {
  const wts::DatasetReader whole(P("whole.h5")), s0(P("s0.h5")), s1(P("s1.h5"));
  ASSERT_EQ(whole.NumScenes(), 3);
  ASSERT_EQ(s0.NumScenes(), 2);  // scenes 0, 2
  ASSERT_EQ(s1.NumScenes(), 1);  // scene 1
  EXPECT_EQ(wts::Fingerprint(s0.ReadScene(0)), wts::Fingerprint(whole.ReadScene(0)));
  EXPECT_EQ(wts::Fingerprint(s1.ReadScene(0)), wts::Fingerprint(whole.ReadScene(1)));
  EXPECT_EQ(wts::Fingerprint(s0.ReadScene(1)), wts::Fingerprint(whole.ReadScene(2)));
  EXPECT_EQ(Json::parse(s1.header().settings_json)["shard"], "1/2");
  EXPECT_EQ(LastLine(Run(5))["shard_scenes"], 2);

  const std::string merged = P("merged.h5");
  const Output m = Wts("merge --out " + merged + " " + P("s0.h5") + " " + P("s1.h5"));
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_FALSE(fs::exists(merged + ".partial"));
  const wts::DatasetReader r(merged);
  EXPECT_EQ(r.header(), whole.header()) << "settings_json without the shard, byte for byte";
  ASSERT_EQ(r.NumScenes(), 3);
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(wts::Fingerprint(r.ReadScene(k)), wts::Fingerprint(whole.ReadScene(k))) << k;
  EXPECT_EQ(wts::DatasetFingerprint(merged), wts::DatasetFingerprint(P("whole.h5")));
  const Json a = LastLine(Run(4)), b = LastLine(m);
  for (const char* key : {"skill", "env", "seed", "scenes", "configs_per_scene", "samples", "positives",
                          "negatives", "extra_negatives", "reasons", "fingerprint"})
    EXPECT_EQ(b[key], a[key]) << key;
  EXPECT_EQ(b["fingerprint"], Hex(wts::DatasetFingerprint(merged)));
}

TEST_F(ShardCli, CollectRefusesAPartialOfAnotherShard) {
  const std::string out = P("other_shard.h5");
  wts::DatasetHeader header = wts::DatasetReader(P("s0.h5")).header();
  { wts::DatasetWriter writer = wts::DatasetWriter::Create(out, header); }
  ExpectOneLineError(kCollect + " --seed 3 --shard 1/2 --out " + out, "settings_json");
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(ShardCli, BadShardValuesAreOneLineExitTwo) {
  const std::string res = P("bad.jsonl"), h5 = P("bad.h5");
  for (const std::string v : {"3/2", "a/b", "0/0", "-1/2", "1", "1/2/3", "2/2", "/2", "0x1/2"}) {
    ExpectOneLineError(kEval + " --seed 1 --shard=" + v + " --out " + res, "--shard " + v);
    ExpectOneLineError(kCollect + " --seed 3 --shard=" + v + " --out " + h5, "--shard " + v);
  }
  ExpectOneLineError(kEval + " --seed 1 --shard 4/5 --out " + res,
                     "--shard 4/5");  // 4 episodes: shard 4 has none
  ExpectOneLineError(kCollect + " --seed 3 --shard 3/4 --out " + h5, "--shard 3/4");
  EXPECT_FALSE(fs::exists(res + ".partial"));
  EXPECT_FALSE(fs::exists(h5 + ".partial"));
}

TEST_F(ShardCli, BadMergesAreOneLineExitTwo) {
  const std::string out = P("bad_merge.jsonl"), h5 = P("bad_merge.h5");
  const std::string s0 = P("s0.jsonl"), s1 = P("s1.jsonl");
  ExpectOneLineError("merge --out " + out + " " + s0, "shard 1/2 missing");
  ExpectOneLineError("merge --out " + out + " " + s0 + " " + s0 + " " + s1, "given twice");
  ExpectOneLineError("merge --out " + out + " " + s0 + " " + P("s1_seed2.jsonl"),
                     "\"seed\" is 2 here, 1 there");
  ExpectOneLineError("merge --out " + out + " " + P("whole.jsonl"), "not the output of wts eval --shard");
  // An unfinished shard: one episode line dropped, or a torn last line.
  const std::vector<std::string> lines = Lines(Slurp(s1));
  WriteText(P("short.jsonl"), lines[0] + "\n" + lines[1] + "\n");
  ExpectOneLineError("merge --out " + out + " " + s0 + " " + P("short.jsonl"), "not a finished run");
  WriteText(P("torn.jsonl"), lines[0] + "\n" + lines[1] + "\n" + lines[2].substr(0, 10));
  ExpectOneLineError("merge --out " + out + " " + s0 + " " + P("torn.jsonl"), "newline");
  ExpectOneLineError("merge --out " + out + " " + s0 + " " + P("nothing.jsonl"), "nothing.jsonl");
  // A settings line without a field the summary reports (found by fuzz_results: an exception escaped), and an
  // episode of 2^32 + 1 that must not narrow to episode 1.
  std::string no_validate = lines[0];
  no_validate.replace(no_validate.find("\"validate_scenes\""), std::string("\"validate_scenes\"").size(),
                      "\"validate_scenez\"");
  WriteText(P("s1_no_validate.jsonl"), no_validate + "\n");
  ExpectOneLineError("merge --out " + out + " " + P("s1_no_validate.jsonl"), "without \"validate_scenes\"");
  std::string huge = lines[1];
  const size_t at = huge.find("\"episode\":") + std::string("\"episode\":").size();
  huge.replace(at, huge.find_first_not_of("0123456789", at) - at, "4294967297");
  WriteText(P("s1_huge.jsonl"), lines[0] + "\n" + huge + "\n");
  ExpectOneLineError("merge --out " + out + " " + s0 + " " + P("s1_huge.jsonl"),
                     "episode 4294967297 is not one");
  ExpectOneLineError("merge --out " + P("x.txt") + " " + s0 + " " + s1, ".jsonl");
  ExpectOneLineError("merge --out " + out + " " + s0 + " " + P("s1.h5"), "s1.h5");
  WriteText(out, "keep\n");
  ExpectOneLineError("merge --out " + out + " " + s0 + " " + s1, "exists");
  EXPECT_EQ(Slurp(out), "keep\n");

  ExpectOneLineError("merge --out " + h5 + " " + P("s1.h5"), "shard 0/2 missing");
  ExpectOneLineError("merge --out " + h5 + " " + P("s0.h5") + " " + P("s0.h5"), "given twice");
  ExpectOneLineError("merge --out " + h5 + " " + P("s0.h5") + " " + P("s1_seed4.h5"),
                     "\"seed\" is 4 here, 3 there");
  ExpectOneLineError("merge --out " + h5 + " " + P("whole.h5"), "no \"shard\"");
  EXPECT_FALSE(fs::exists(h5));
  EXPECT_FALSE(fs::exists(h5 + ".partial"));
}

}  // namespace
