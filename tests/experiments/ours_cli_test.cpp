// wts eval --method ours end to end, with an untrained tiny affordance model written by SaveCheckpoint (as
// `wts train` writes them: header extra "skill" and "robot"): one JSON line per episode and the summary
// naming the method and its settings; a missing --model, a model of another skill and bad solver flags are
// one line, exit 2, and create no .partial. CI-sized: 2 env-2 episodes.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "learning/model.h"
#include "robot/robot_model.h"
#include "tests/vendor_urdf.h"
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
using wts_test::WriteTinyModel;
using wts_test::Wts;

class OursCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("wts_ours_cli_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    WriteTinyModel(dir_ / "tmp.wtsm", "grasp");
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(OursCli, EvalWritesOneLinePerEpisodeAndTheSummary) {
  const fs::path out = dir_ / "ours.jsonl";
  const Output o = Wts("eval --method ours --model " + (dir_ / "tmp.wtsm").string() +
                       " --skill grasp --env 2 --episodes 2 --seed 1 --threads 2 --out " + out.string());
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_FALSE(fs::exists(out.string() + ".partial"));
  const std::vector<std::string> lines = Lines(Slurp(out));
  ASSERT_EQ(lines.size(), 2u);
  for (int e = 0; e < 2; ++e) {
    const json j = json::parse(lines[e]);
    EXPECT_EQ(j["method"], "ours");
    EXPECT_EQ(j["episode"], e);
    EXPECT_EQ(j["env"], 2);
    ASSERT_TRUE(j["reason"].is_string());
    // A start was chosen (q_start filled) unless the episode failed before or at selection.
    const std::string reason = j["reason"];
    if (j["success"].get<bool>() || reason.rfind("plan_failed", 0) == 0 ||
        reason.rfind("path_collision", 0) == 0 || reason.rfind("skill_collision", 0) == 0) {
      EXPECT_EQ(j["q_start"].size(), 7u) << lines[e];
    }
  }
  const json s = LastLine(o);
  EXPECT_EQ(s["method"], "ours") << o.out;
  EXPECT_EQ(s["episodes"], 2);
  EXPECT_EQ(s["solver"], "ipopt");
  EXPECT_EQ(s["starts"], 3);
  EXPECT_EQ(s["start_radius"], 0.2);
  int failed = 0;
  for (const auto& [reason, n] : s["failures"].items()) failed += n.get<int>();
  EXPECT_EQ(failed + s["successes"].get<int>(), 2);
}

TEST_F(OursCli, BadInputIsOneLineExitTwo) {
  const std::string out = (dir_ / "x.jsonl").string(), model = (dir_ / "tmp.wtsm").string();
  const std::string base = "eval --method ours --skill grasp --env 2 --episodes 1 --seed 1 --out " + out;
  ExpectOneLineError(base, "--model");
  ExpectOneLineError(base + " --model " + (dir_ / "none.wtsm").string(), "no such file");
  WriteTinyModel(dir_ / "place.wtsm", "place");
  ExpectOneLineError(base + " --model " + (dir_ / "place.wtsm").string(), "skill place");
  ExpectOneLineError(base + " --model " + model + " --solver snopt", "snopt");
  ExpectOneLineError(base + " --model " + model + " --starts 0", "--starts: Value 0");
  ExpectOneLineError(base + " --model " + model + " --max-time 0", "--max-time");
  ExpectOneLineError(base + " --model " + model + " --start-radius -0.1", "--start-radius");
  ExpectOneLineError(
      "eval --method naive --skill grasp --env 2 --episodes 1 --model " + model + " --out " + out, "--model");
  EXPECT_FALSE(fs::exists(out + ".partial"));
  EXPECT_FALSE(fs::exists(out));
}

// Ours end to end on a vendor-style robot: the Panda of tests/vendor_urdf.h (every collision a package://
// mesh in millimetres) with its description file, through collect, train and eval at a tiny scale; the
// description's robot is the one every stage records and checks.
TEST_F(OursCli, EndToEndOnAVendorUrdfWithMeshesAndADescription) {
  const wts_test::VendorRobot vendor = wts_test::WriteVendorRobot("panda", dir_ / "src");
  // A vendor's description: MoveIt's SRDF for the pairs that never collide, the YAML for the rest.
  std::string srdf = "<?xml version=\"1.0\"?>\n<robot name=\"panda\">\n";
  for (const auto& [a, b] : std::vector<std::pair<int, int>>{
           {0, 2}, {0, 3}, {0, 4}, {1, 3}, {1, 4}, {2, 4}, {2, 6}, {3, 5}, {3, 6}, {3, 7}, {4, 6}, {4, 7}})
    srdf += "  <disable_collisions link1=\"panda_link" + std::to_string(a) + "\" link2=\"panda_link" +
            std::to_string(b) + "\" reason=\"Never\"/>\n";
  WriteText(dir_ / "panda.srdf", srdf + "</robot>\n");
  WriteText(dir_ / "panda.yaml",
            "format: wts-robot-1\n"
            "urdf: src/panda_description/urdf/panda.urdf\n"
            "srdf: panda.srdf\n"
            "package_paths: [src]\n"
            "tool_frame: tool_center_point\n"
            "wrist_camera_frame: wrist_camera_optical\n"
            "finger_links: [left_finger, right_finger]\n"
            "gripper: {max_opening: 0.08, pad_size: [0.021, 0.009, 0.027],\n"
            "          finger_half: [0.0105, 0.0135], palm_half: [0.045, 0.1],\n"
            "          palm_offset: 0.0184}\n"
            "home: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]\n");
  const std::string robot = " --robot-config " + (dir_ / "panda.yaml").string();
  const std::string data = (dir_ / "d.h5").string(), model = (dir_ / "m.wtsm").string();
  Output o =
      Wts("collect --skill grasp --env 1 --scenes 4 --configs-per-scene 4 --seed 1 --threads 2 --out " +
          data + robot);
  ASSERT_EQ(o.code, 0) << o.err;
  o = Wts("train --data " + data + " --model graph --epochs 1 --seed 1 --threads 2 --out " + model + robot);
  ASSERT_EQ(o.code, 0) << o.err;
  const fs::path out = dir_ / "ours.jsonl";
  o = Wts("eval --method ours --model " + model +
          " --skill grasp --env 2 --episodes 2 --seed 1 --threads 2 --out " + out.string() + robot);
  ASSERT_EQ(o.code, 0) << o.err;
  const std::vector<std::string> lines = Lines(Slurp(out));
  ASSERT_EQ(lines.size(), 2u);
  for (const std::string& line : lines) {
    const json j = json::parse(line);
    EXPECT_EQ(j["method"], "ours");
    if (j.contains("q_start") && j["q_start"].is_array()) {
      EXPECT_EQ(j["q_start"].size(), 7u) << line;
    }
  }
  EXPECT_EQ(LastLine(o)["episodes"], 2) << o.out;
  // The checkpoint is the Panda's: on the default robot (the shipped Sawyer) it is refused.
  ExpectOneLineError("eval --method ours --model " + model + " --skill grasp --env 2 --episodes 1 --out " +
                         (dir_ / "x.jsonl").string(),
                     "robot");
}

}  // namespace
