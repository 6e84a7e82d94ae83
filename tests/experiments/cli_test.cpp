// End-to-end smoke test of the `wts` program: the scene command writes its files for every env type, and
// bad input exits non-zero with one clear line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/file_io.h"
#include "perception/image_io.h"
#include "wts_cli.h"

namespace {
namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("wts_cli_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

TEST(CliScene, WritesEveryFileForAllEnvTypes) {
  for (int env = 1; env <= 6; ++env) {
    const fs::path dir = TempDir("env" + std::to_string(env));
    const wts_test::Output r = wts_test::Wts("scene --env " + std::to_string(env) + " --seed 5 --out " +
                                             dir.string() + " --width 160 --height 120");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err, "") << "stderr is for errors only";  // OctoMap and others print progress if not muted
    for (const char* f : {"scene.json", "head_depth.png", "head_segments.png", "cloud.ply", "cuboids.json",
                          "occupancy.bt", "summary.json"})
      EXPECT_TRUE(fs::exists(dir / f)) << f;
    const auto summary = nlohmann::json::parse(wts::ReadFile(dir / "summary.json"));
    for (const char* key : {"env", "seed", "objects", "target_points", "obstacle_points", "render_ms"})
      EXPECT_TRUE(summary.contains(key)) << key;
    EXPECT_EQ(summary["env"], env);
    EXPECT_GT(summary["target_points"].get<int>(), 0);
    if (env == 2 || env == 4 || env == 6) {
      EXPECT_GT(summary["obstacle_points"].get<int>(), 0);
    }
    int w = 0, h = 0;
    const auto depth = wts::ReadPng16(dir / "head_depth.png", &w, &h);
    EXPECT_EQ(w, 160);
    EXPECT_EQ(h, 120);
    EXPECT_GT(*std::max_element(depth.begin(), depth.end()), 300);  // millimetres: the table is ~1 m away
    fs::remove_all(dir);
  }
}

void ExpectOneLineError(const std::string& args, const std::string& needle) {
  const wts_test::Output r = wts_test::Wts(args);
  EXPECT_NE(r.code, 0) << args;
  EXPECT_NE(r.err.find(needle), std::string::npos) << args << " -> " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST(CliScene, BadInputGivesOneClearLine) {
  const fs::path dir = TempDir("bad");
  ExpectOneLineError("scene --env 7 --out " + dir.string(), "env 7");
  ExpectOneLineError("scene --env 1 --out " + dir.string() + " --width 0", "resolution");
  ExpectOneLineError("scene --env 1 --out " + dir.string() + " --width 100000", "resolution");
  ExpectOneLineError("scene --env 1 --out " + dir.string() + " --noise fancy", "fancy");
  ExpectOneLineError("scene --env 1 --out /proc/wts_cannot_write_here", "/proc/wts_cannot_write_here");
  ExpectOneLineError("scene --env x --out " + dir.string(), "env");
  EXPECT_FALSE(fs::exists(dir / "summary.json"));
  fs::remove_all(dir);
}

}  // namespace
