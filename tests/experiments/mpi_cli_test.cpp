// mpirun -n N wts collect | eval | train end to end against the single process: eval's episode lines equal
// apart from their timings, collect's dataset equal (every scene's record and the dataset fingerprint), the
// trained parameters bit-identical, for N = 2 and 3 (oversubscribed on a 2-core machine); a rank killed
// mid-run fails the run, and the rerun with another N resumes it and finishes with the same output.
// Skipped when wts was built without MPI (WTS_MPI off, or no Open MPI found).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "learning/model.h"
#include "sim/dataset.h"
#include "tests/sanitizer.h"
#include "wts_cli.h"

namespace {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using wts_test::LastLine;
using wts_test::Lines;
using wts_test::Output;
using wts_test::Slurp;
using wts_test::WriteText;
using wts_test::Wts;

#ifdef WTS_MPIRUN
constexpr bool kMpi = true;
const std::string kMpirun = WTS_MPIRUN;
#else
constexpr bool kMpi = false;
const std::string kMpirun;
#endif

const std::string kEval = "eval --method naive --skill grasp --env 1 --episodes 5 --no-validate --seed 1";
const std::string kCollect = "collect --skill grasp --env 2 --scenes 5 --configs-per-scene 3 --seed 3";

// Open MPI refuses to run as root unless told (CI containers run as root), and its shared-memory transport's
// single-copy mode needs ptrace rights containers often lack.
void AllowRoot() {
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  ::setenv("OMPI_MCA_btl_vader_single_copy_mechanism", "none", 0);
}

// The launcher's command. Under AddressSanitizer the ranks run without leak detection: Open MPI keeps blocks
// of its unloaded components at exit, which LeakSanitizer reports; wts's own code on these paths is checked
// for leaks by the single-process tests of the same commands.
std::string Launcher(int ranks) {
  std::string prefix;
  if (WTS_UNDER_ASAN) {
    const char* asan = std::getenv("ASAN_OPTIONS");
    prefix = "ASAN_OPTIONS='" + std::string(asan ? asan : "") + ":detect_leaks=0' ";
  }
  return prefix + kMpirun + " --oversubscribe -n " + std::to_string(ranks) + " ";
}

// `mpirun --oversubscribe -n ranks wts <args>`: exit code, stdout, stderr.
Output Mpi(int ranks, const std::string& args) {
  AllowRoot();
  const fs::path out = fs::temp_directory_path() / ("wts_mpi_out_" + std::to_string(::getpid()));
  const fs::path err = fs::temp_directory_path() / ("wts_mpi_err_" + std::to_string(::getpid()));
  const std::string command =
      Launcher(ranks) + WTS_EXE + " " + args + " >" + out.string() + " 2>" + err.string();
  const int status = std::system(command.c_str());
  Output o{WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(out), Slurp(err)};
  fs::remove(out);
  fs::remove(err);
  return o;
}

// An episode line without its timings, dumped in its own key order.
std::string WithoutTimings(const std::string& line) {
  Json j = Json::parse(line);
  j.erase("ms");
  return j.dump();
}

class MpiCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("wts_mpi_cli_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  void SetUp() override {
    if (!kMpi) GTEST_SKIP() << "wts built without MPI";
  }
  static std::string P(const std::string& name) { return (*dir_ / name).string(); }
  static fs::path* dir_;
};
fs::path* MpiCli::dir_ = nullptr;

void ExpectSameEval(const std::string& a, const std::string& b) {
  const std::vector<std::string> x = Lines(Slurp(a)), y = Lines(Slurp(b));
  ASSERT_EQ(x.size(), y.size()) << a << " vs " << b;
  for (size_t e = 0; e < x.size(); ++e)
    EXPECT_EQ(WithoutTimings(x[e]), WithoutTimings(y[e])) << "episode " << e;
}

TEST_F(MpiCli, EvalOnRanksEqualsTheSingleProcess) {
  const Output one = Wts(kEval + " --threads 1 --out " + P("one.jsonl"));
  ASSERT_EQ(one.code, 0) << one.err;
  for (int n : {2, 3}) {
    const std::string out = P("eval" + std::to_string(n) + ".jsonl");
    const Output r = Mpi(n, kEval + " --out " + out);
    ASSERT_EQ(r.code, 0) << r.err;
    ExpectSameEval(P("one.jsonl"), out);
    EXPECT_FALSE(fs::exists(out + ".parts")) << "the blocks are removed once merged";
    const Json a = LastLine(one), b = LastLine(r);  // one summary line, from rank 0
    EXPECT_EQ(Lines(r.out).size(), 1u) << r.out;
    for (const char* key : {"successes", "success_rate", "failures", "episodes"})
      EXPECT_EQ(a[key], b[key]) << key;
  }
}

TEST_F(MpiCli, CollectOnRanksEqualsTheSingleProcess) {
  const Output one = Wts(kCollect + " --threads 1 --out " + P("one.h5"));
  ASSERT_EQ(one.code, 0) << one.err;
  const Output r = Mpi(3, kCollect + " --out " + P("three.h5"));
  ASSERT_EQ(r.code, 0) << r.err;
  const wts::DatasetReader a(P("one.h5")), b(P("three.h5"));
  ASSERT_EQ(a.NumScenes(), 5);
  ASSERT_EQ(b.NumScenes(), 5);
  for (int k = 0; k < 5; ++k)
    EXPECT_EQ(wts::Fingerprint(b.ReadScene(k)), wts::Fingerprint(a.ReadScene(k))) << k;
  EXPECT_EQ(wts::DatasetFingerprint(P("three.h5")), wts::DatasetFingerprint(P("one.h5")));
  EXPECT_EQ(LastLine(r)["fingerprint"], LastLine(one)["fingerprint"]);
}

TEST_F(MpiCli, TrainOnRanksGivesTheSingleProcessParameters) {
  const std::string data = P("train.h5");
  const Output c = Wts(
      "collect --skill grasp --env 2 --scenes 8 --configs-per-scene 3 --seed 5 --threads 2 --out " + data);
  ASSERT_EQ(c.code, 0) << c.err;
  WriteText(P("tiny.yaml"),
            "preset: small\noverrides: {max1: 16, K1: 8, max2: 4, K2: 8, a: 8, b: 8, C: 16, G: 16}\n");
  // 6 training scenes of 3 samples in batches of 9 samples: 3 scenes a batch, whose order of summation
  // changes the float result (2 would commute), and a last batch smaller than 3 ranks.
  const std::string train =
      "train --data " + data + " --model graph --config " + P("tiny.yaml") +
      " --epochs 2 --batch 9 --seed 4 --lr 1e-2 --val-fraction 0.25 --pos-weight 1 --threads 1";
  const Output one = Wts(train + " --out " + P("one.wtsm"));
  ASSERT_EQ(one.code, 0) << one.err;
  const auto reference = wts::learning::LoadCheckpoint(P("one.wtsm"));
  for (int n : {2, 3}) {
    const std::string out = P("train" + std::to_string(n) + ".wtsm");
    const Output r = Mpi(n, train + " --out " + out);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto model = wts::learning::LoadCheckpoint(out);
    ASSERT_EQ(model->parameters().size(), reference->parameters().size());
    EXPECT_TRUE(model->parameters() == reference->parameters()) << n << " ranks: parameters differ";
    const Json a = LastLine(one), b = LastLine(r);
    EXPECT_EQ(a["best_epoch"], b["best_epoch"]);
    EXPECT_EQ(a["epochs"], b["epochs"]) << "every epoch's losses and validation metrics";
  }
}

// The pids of the processes whose parent is `pid`.
std::vector<pid_t> Children(pid_t pid) {
  std::vector<pid_t> out;
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string stat = Slurp(entry.path() / "stat");
    const size_t close = stat.rfind(')');
    if (close == std::string::npos) continue;
    char state = 0;
    int parent = 0;
    if (std::sscanf(stat.c_str() + close + 1, " %c %d", &state, &parent) == 2 && parent == pid)
      out.push_back(static_cast<pid_t>(std::stoi(name)));
  }
  return out;
}

TEST_F(MpiCli, KilledRankFailsTheRunAndTheRerunResumesWithOtherRanks) {
  const std::string args = "eval --method naive --skill grasp --env 1 --episodes 12 --no-validate --seed 2";
  const Output one = Wts(args + " --threads 1 --out " + P("whole.jsonl"));
  ASSERT_EQ(one.code, 0) << one.err;
  const std::string out = P("killed.jsonl"), parts = out + ".parts";
  AllowRoot();
  const std::string command = "exec env " + Launcher(2) + std::string(WTS_EXE) + " " + args + " --out " +
                              out + " >" + P("killed.out") + " 2>" + P("killed.err");
  const pid_t mpirun = ::fork();
  ASSERT_GE(mpirun, 0);
  if (mpirun == 0) {
    ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait for a finished block, then kill a rank.
  bool killed = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!killed && std::chrono::steady_clock::now() < deadline) {
    std::error_code ec;
    int finished = 0;
    if (fs::is_directory(parts, ec))
      for (const auto& f : fs::directory_iterator(parts, ec)) finished += f.path().extension() == ".jsonl";
    const std::vector<pid_t> ranks = Children(mpirun);
    if (finished >= 1 && !ranks.empty()) {
      ::kill(ranks.back(), SIGKILL);
      killed = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  int status = 0;
  ::waitpid(mpirun, &status, 0);
  ASSERT_TRUE(killed) << "no block finished in time: " << Slurp(P("killed.err"));
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_NE(WEXITSTATUS(status), 0) << "a killed rank must fail the run";
  EXPECT_NE(Slurp(P("killed.err")).find("exited on signal 9"), std::string::npos)
      << "the launcher names the killed process: " << Slurp(P("killed.err"));
  EXPECT_FALSE(fs::exists(out));
  ASSERT_TRUE(fs::is_directory(parts)) << "the finished and .partial blocks stay for the rerun";

  const Output rerun = Mpi(3, args + " --out " + out);
  ASSERT_EQ(rerun.code, 0) << rerun.err;
  EXPECT_NE(rerun.err.find("were finished already"), std::string::npos) << rerun.err;
  ExpectSameEval(P("whole.jsonl"), out);
}

TEST_F(MpiCli, CommandsThatDoNotSplitAreRefusedOnRanks) {
  const Output r = Mpi(2, "scene --env 1 --seed 1 --out " + P("scene"));
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("only collect, eval and train run on more than one process"), std::string::npos)
      << r.err;
  const Output s = Mpi(2, kEval + " --shard 0/2 --out " + P("shard.jsonl"));
  EXPECT_NE(s.code, 0);
  EXPECT_NE(s.err.find("--shard: not under mpirun"), std::string::npos) << s.err;
}

}  // namespace
