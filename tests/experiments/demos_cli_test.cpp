// wts demos end to end: the file does not depend on --threads, an interrupted run resumes to the same file,
// shards are the unsharded run's demonstrations, and bad input is one line, exit 2. CI-sized: 3 grasp
// demonstrations on the open table.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "robot/robot_model.h"
#include "robot/robot_source.h"
#include "sim/demos.h"
#include "tests/test_folder.h"
#include "wts_cli.h"

namespace {
namespace fs = std::filesystem;
using wts_test::ExpectOneLineError;
using wts_test::LastLine;
using wts_test::Output;
using wts_test::Wts;

class DemosCli : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = wts_test::FreshTestFolder("wts_demos_cli"); }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

const std::string kArgs = "demos --skill grasp --count 3 --seed 5";

TEST_F(DemosCli, TheFileDoesNotDependOnThreadsAndResumes) {
  const fs::path one = dir_ / "one.h5", two = dir_ / "two.h5", resumed = dir_ / "resumed.h5";
  const Output a = Wts(kArgs + " --threads 1 --out " + one.string());
  ASSERT_EQ(a.code, 0) << a.err;
  const Output b = Wts(kArgs + " --threads 2 --out " + two.string());
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(wts::DemoFileFingerprint(one), wts::DemoFileFingerprint(two));
  const nlohmann::json s = LastLine(a);
  EXPECT_EQ(s["demonstrations"], 3);
  EXPECT_GE(s["successful"].get<int>(), 2) << a.out;

  // Demonstration 0 written by the library as the command would, then the process "dies" (no Finish).
  {
    const wts::RobotModel model = wts::LoadRobot(wts::RobotSource{});
    const wts::DemoOptions options = wts::DefaultDemoOptions(1, wts::Task::Grasp);
    wts::DemoHeader header;
    header.skill = "grasp";
    header.robot = model.name();
    header.nq = model.nq();
    header.joint_names = model.joint_names();
    header.settings_json = wts::DemoSettingsJson(options, 5, 3);
    wts::DemoWriter w = wts::DemoWriter::Open(resumed, header);
    w.Write(0, wts::CollectDemonstration(model, options, 5, 0));
  }
  const Output r = Wts(kArgs + " --threads 2 --out " + resumed.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(LastLine(r)["resumed"], 1) << r.out;
  EXPECT_EQ(LastLine(r)["steps"], s["steps"]) << "the summary covers the resumed demonstrations too";
  EXPECT_EQ(wts::DemoFileFingerprint(resumed), wts::DemoFileFingerprint(one));

  // Shard 1/2 holds demonstration 1 of the run, as the unsharded run recorded it.
  const fs::path shard = dir_ / "shard.h5";
  const Output h = Wts(kArgs + " --shard 1/2 --out " + shard.string());
  ASSERT_EQ(h.code, 0) << h.err;
  const wts::DemoReader whole(one), part(shard);
  ASSERT_EQ(part.NumDemos(), 1);
  EXPECT_EQ(wts::DemoFingerprint(part.header(), {part.Read(0)}),
            wts::DemoFingerprint(part.header(), {whole.Read(1)}));

  ExpectOneLineError(kArgs + " --out " + one.string(), "exists");
}

TEST_F(DemosCli, BadInputIsOneLineExitTwo) {
  const std::string out = (dir_ / "x.h5").string();
  ExpectOneLineError("demos --skill pour --count 1 --out " + out, "--skill: pour");
  ExpectOneLineError("demos --skill grasp --count 0 --out " + out, "--count");
  ExpectOneLineError("demos --skill grasp --count 1 --env 7 --out " + out, "--env");
  ExpectOneLineError("demos --skill grasp --count 1 --noise loud --out " + out, "--noise loud");
  ExpectOneLineError("demos --skill grasp --count 1 --shard 2/2 --out " + out, "--shard");
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
