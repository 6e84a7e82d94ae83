// One run owns its output: a second wts eval or collect on the same --out while the first runs is refused
// (exit 2, naming the first run's pid) and the first finishes intact; a finished output that appears while a
// run works is never replaced by it; a killed run's .partial resumes, but one with an edited line or a line
// of another run is refused naming the line. CI-sized: 16 env-1 episodes (a few seconds at one thread),
// 6 env-1 scenes x 2 configurations.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sim/dataset.h"
#include "tests/test_folder.h"
#include "wts_cli.h"

extern char** environ;

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using wts_test::LastLine;
using wts_test::Lines;
using wts_test::Output;
using wts_test::Slurp;
using wts_test::WriteText;
using wts_test::Wts;

const std::string kEval = "eval --method naive --skill grasp --env 1 --episodes 16 --no-validate --threads 1";
const std::string kCollect = "collect --skill grasp --env 1 --scenes 6 --configs-per-scene 2 --threads 1";

// A `wts <args>` running in the background (its own pid: the shell execs it), output to files.
struct Running {
  pid_t pid = -1;
  fs::path out, err;
};

Running Start(const std::string& args, const fs::path& dir, const std::string& tag) {
  Running r{-1, dir / (tag + ".stdout"), dir / (tag + ".stderr")};
  const std::string command =
      "exec " + std::string(WTS_EXE) + " " + args + " >" + r.out.string() + " 2>" + r.err.string();
  const char* argv[] = {"/bin/sh", "-c", command.c_str(), nullptr};
  if (posix_spawn(&r.pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) r.pid = -1;
  return r;
}

// The exit code of a finished run (-1 if killed by a signal).
int Wait(const Running& r) {
  int status = 0;
  if (::waitpid(r.pid, &status, 0) != r.pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void Kill(const Running& r) {
  ::kill(r.pid, SIGKILL);
  Wait(r);
}

// Polls `ready` every 10 ms for up to a minute (the machine may be busy building).
bool WaitFor(const std::function<bool()>& ready) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < end) {
    if (ready()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// The complete (newline-terminated) lines of a file.
std::vector<std::string> CompleteLines(const fs::path& file) {
  std::string text = Slurp(file);
  text.erase(text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1);
  return Lines(text);
}

class OwnershipCli : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = wts_test::FreshTestFolder("wts_ownership"); }
  void TearDown() override { fs::remove_all(dir_); }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// The second run on an output is refused with one line naming the first's pid; the first is unaffected.
void ExpectRefusedWhileRunning(const Output& second, const std::string& out, const Running& first) {
  EXPECT_EQ(second.code, 2) << second.err;
  EXPECT_NE(second.err.find(out + ": another run (pid " + std::to_string(first.pid) + ") is writing it"),
            std::string::npos)
      << second.err;
  EXPECT_EQ(std::count(second.err.begin(), second.err.end(), '\n'), 1) << second.err;
}

TEST_F(OwnershipCli, SecondEvalOnOneOutputIsRefusedAndTheFirstFinishes) {
  const std::string out = P("results.jsonl");
  const Running first = Start(kEval + " --seed 1 --out " + out, dir_, "first");
  ASSERT_GT(first.pid, 0);
  ASSERT_TRUE(WaitFor([&] { return fs::exists(out + ".partial"); }));
  ExpectRefusedWhileRunning(Wts(kEval + " --seed 2 --out " + out), out, first);
  ExpectRefusedWhileRunning(Wts(kEval + " --seed 1 --out " + out), out, first);  // same flags too
  ASSERT_EQ(Wait(first), 0) << Slurp(first.err);

  const std::vector<std::string> lines = Lines(Slurp(out));
  ASSERT_EQ(lines.size(), 16u);
  for (int e = 0; e < 16; ++e) EXPECT_EQ(json::parse(lines[e])["episode"], e);
  EXPECT_EQ(json::parse(Lines(Slurp(first.out)).back())["seed"], 1);
  EXPECT_EQ(json::parse(Lines(Slurp(first.out)).back())["resumed_episodes"], 0);
  EXPECT_FALSE(fs::exists(out + ".partial"));
  EXPECT_FALSE(fs::exists(out + ".lock")) << "released and removed at the end";
}

TEST_F(OwnershipCli, SecondCollectOnOneOutputIsRefusedAndTheFirstFinishes) {
  const std::string out = P("data.h5");
  const Running first = Start(kCollect + " --seed 3 --out " + out, dir_, "first");
  ASSERT_GT(first.pid, 0);
  ASSERT_TRUE(WaitFor([&] { return fs::exists(out + ".partial"); }));
  ExpectRefusedWhileRunning(Wts(kCollect + " --seed 3 --out " + out), out, first);
  ASSERT_EQ(Wait(first), 0) << Slurp(first.err);
  EXPECT_EQ(wts::DatasetReader(out).NumScenes(), 6);
  EXPECT_FALSE(fs::exists(out + ".lock"));
}

TEST_F(OwnershipCli, AFinishedOutputIsNeverReplaced) {
  // Another program finishes <out> while the run works: the run refuses to replace it and keeps its results.
  const std::string out = P("results.jsonl");
  const Running run = Start(kEval + " --seed 1 --out " + out, dir_, "run");
  ASSERT_GT(run.pid, 0);
  ASSERT_TRUE(WaitFor([&] { return fs::exists(out + ".partial"); }));
  WriteText(out, "{}\n");
  EXPECT_EQ(Wait(run), 2) << Slurp(run.err);
  EXPECT_NE(Slurp(run.err).find(out + ": exists"), std::string::npos) << Slurp(run.err);
  EXPECT_EQ(Slurp(out), "{}\n");
  EXPECT_EQ(Lines(Slurp(out + ".partial")).size(), 17u) << "the settings line and every result, kept";
  EXPECT_FALSE(fs::exists(out + ".lock"));
  // And refused up front when it exists at the start (merge too).
  wts_test::ExpectOneLineError(kEval + " --seed 1 --out " + out, "exists");
  WriteText(P("shard.jsonl"), "{}\n");
  wts_test::ExpectOneLineError("merge --out " + out + " " + P("shard.jsonl"), "exists");
  EXPECT_EQ(Slurp(out), "{}\n");
}

TEST_F(OwnershipCli, AnEditedOrForeignPartialLineIsRefused) {
  // Two runs (seeds 1 and 2) killed after a few episodes: their .partials, checksummed lines and all.
  const std::string one = P("one.jsonl"), two = P("two.jsonl");
  const Running a = Start(kEval + " --seed 1 --out " + one, dir_, "one");
  const Running b = Start(kEval + " --seed 2 --out " + two, dir_, "two");
  ASSERT_GT(a.pid, 0);
  ASSERT_GT(b.pid, 0);
  const bool ready = WaitFor([&] {
    return CompleteLines(one + ".partial").size() >= 3 && CompleteLines(two + ".partial").size() >= 3;
  });
  Kill(a);
  Kill(b);
  ASSERT_TRUE(ready) << Slurp(a.err) << Slurp(b.err);
  const std::vector<std::string> p1 = CompleteLines(one + ".partial"), p2 = CompleteLines(two + ".partial");
  ASSERT_LT(p1.size(), 17u) << "killed before the end";

  // An edited result line (still valid JSON).
  std::string edited = p1[1];
  const size_t at = edited.find("\"scene_attempts\":");
  ASSERT_NE(at, std::string::npos) << edited;
  edited.insert(at + 17, "1");
  const std::string e = P("edited.jsonl");
  WriteText(e + ".partial", p1[0] + "\n" + edited + "\n" + p1[2] + "\n");
  wts_test::ExpectOneLineError(
      kEval + " --seed 1 --out " + e,
      e + ".partial: line 2: checksum does not match (edited or from another run): delete it to start over");
  // A line of the seed-2 run under the seed-1 run's settings line.
  const std::string f = P("foreign.jsonl");
  WriteText(f + ".partial", p1[0] + "\n" + p1[1] + "\n" + p2[2] + "\n");
  wts_test::ExpectOneLineError(kEval + " --seed 1 --out " + f,
                               f + ".partial: line 3: checksum does not match");
  EXPECT_FALSE(fs::exists(e));
  EXPECT_FALSE(fs::exists(f));

  // The killed run itself (its lock file left behind, perhaps a torn last line) resumes to the end.
  const Output r = Wts(kEval + " --seed 1 --out " + one);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(LastLine(r)["resumed_episodes"], static_cast<int>(p1.size()) - 1);
  const std::vector<std::string> lines = Lines(Slurp(one));
  ASSERT_EQ(lines.size(), 16u);
  for (size_t k = 1; k < p1.size(); ++k)
    EXPECT_EQ(lines[k - 1] + "\t", p1[k].substr(0, p1[k].size() - 16)) << "kept as written, without checksum";
  EXPECT_FALSE(fs::exists(one + ".lock"));
}

}  // namespace
