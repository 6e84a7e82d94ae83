// Scene generation: determinism, the six environment types' invariants over 50 seeds each, save/load.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "core/error.h"
#include "core/file_io.h"
#include "geometry/scene.h"
#include "geometry/structures.h"

namespace wts {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("wts_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(SceneGenerate, SameSeedGivesByteIdenticalJson) {
  for (int env = 1; env <= 6; ++env) {
    const std::string a = SceneJson(GenerateScene(EnvSpec{.type = env}, 7));
    const std::string b = SceneJson(GenerateScene(EnvSpec{.type = env}, 7));
    EXPECT_EQ(a, b) << "env " << env;
    EXPECT_NE(a, SceneJson(GenerateScene(EnvSpec{.type = env}, 8))) << "env " << env;
  }
}

TEST(SceneGenerate, RejectsInvalidSpec) {
  EXPECT_THROW(GenerateScene(EnvSpec{.type = 7}, 0), InputError);
  EXPECT_THROW(GenerateScene(EnvSpec{.type = 0}, 0), InputError);
  EXPECT_THROW(GenerateScene(EnvSpec{.type = 2, .min_obstacles = 5, .max_obstacles = 2}, 0), InputError);
}

// Independent of the generator's FCL check: no vertex of one object lies inside a convex part of another
// (beyond 0.1 mm), except the face an object rests on.
int VerticesInside(const SceneObject& a, const SceneObject& b) {
  const Isometry3 X_BA = b.X_WO.inverse() * a.X_WO;
  int inside = 0;
  for (int i = 0; i < a.model.mesh.NumVertices(); ++i) {
    const Vec3 p_B = X_BA * Vec3(a.model.mesh.V.col(i));
    for (const ConvexPart& part : b.model.parts)
      if (part.Contains(p_B, 1e-4)) ++inside;
  }
  return inside;
}

bool InsideSupport(const Support& s, const Vec3& p_W, double tolerance) {
  const Vec3 p_S = s.X_WS.inverse() * p_W;
  return std::abs(p_S.x()) <= s.half_extents.x() + tolerance &&
         std::abs(p_S.y()) <= s.half_extents.y() + tolerance;
}

class SceneInvariants : public ::testing::TestWithParam<int> {};

TEST_P(SceneInvariants, FiftySeeds) {
  const int env = GetParam();
  int with_obstacles = 0;
  for (uint64_t seed = 0; seed < 50; ++seed) {
    SCOPED_TRACE("env " + std::to_string(env) + " seed " + std::to_string(seed));
    const Scene scene = GenerateScene(EnvSpec{.type = env}, seed);
    ASSERT_GE(scene.objects.size(), 2u);
    ASSERT_EQ(scene.objects[0].role, Role::Table);
    ASSERT_EQ(scene.target, 1);
    ASSERT_EQ(scene.Target().role, Role::Target);
    const SceneObject& target = scene.Target();

    // Pairwise: FCL distance non-negative and no vertex inside another object's parts.
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      for (size_t j = i + 1; j < scene.objects.size(); ++j) {
        const SceneObject& a = scene.objects[i];
        const SceneObject& b = scene.objects[j];
        EXPECT_EQ(VerticesInside(a, b), 0) << a.name << " in " << b.name;
        EXPECT_EQ(VerticesInside(b, a), 0) << b.name << " in " << a.name;
        // Pairs with the table or a structure touch where one rests on the other; the vertex test above
        // covers them. Every other pair must be apart.
        const bool rests = a.role == Role::Table || a.role == Role::Structure || b.role == Role::Table ||
                           b.role == Role::Structure;
        if (!rests) {
          EXPECT_GE(ObjectDistance(a, b), 0.0) << a.name << " / " << b.name;
        }
      }
    }

    // The target rests on its support: lowest vertex at the support height, centre inside the rectangle.
    const Support& s = scene.target_support;
    const double min_z = (target.X_WO * target.model.mesh.V.colwise().homogeneous()).row(2).minCoeff();
    EXPECT_NEAR(min_z, s.X_WS.translation().z(), 1e-9);
    EXPECT_TRUE(InsideSupport(s, target.X_WO.translation(), 0.0));
    if (env == 1 || env == 2) {
      EXPECT_EQ(s.object, 0);
    }
    if (env >= 3) {
      ASSERT_GE(s.object, 0);
      const SceneObject& structure = scene.objects[s.object];
      EXPECT_EQ(structure.role, Role::Structure);
      EXPECT_EQ(structure.kind, env <= 4 ? "drawer" : "shelf");
      // Inside: every target vertex within the structure's interior box above the support and below the
      // next board (clear height).
      const Isometry3 X_SW = s.X_WS.inverse();
      for (int v = 0; v < target.model.mesh.NumVertices(); ++v) {
        const Vec3 p_S = X_SW * (target.X_WO * Vec3(target.model.mesh.V.col(v)));
        ASSERT_LE(std::abs(p_S.x()), s.half_extents.x() + 1e-9);
        ASSERT_LE(std::abs(p_S.y()), s.half_extents.y() + 1e-9);
        ASSERT_LE(p_S.z(), s.clear_height);
      }
    }
    // Every object rests on some support at its height.
    for (const SceneObject& o : scene.objects) {
      if (o.role != Role::Obstacle) continue;
      const double z = (o.X_WO * o.model.mesh.V.colwise().homogeneous()).row(2).minCoeff();
      bool on_support = false;
      for (const Support& sup : scene.supports)
        on_support |=
            std::abs(sup.X_WS.translation().z() - z) < 1e-9 && InsideSupport(sup, o.X_WO.translation(), 0);
      EXPECT_TRUE(on_support) << o.name;
    }
    // Reachable in principle: inside the reach band from the shoulder.
    const Vec3 shoulder = RobotBasePose() * Vec3(0.081, 0, 0.317);
    const double reach = (target.X_WO.translation() - shoulder).head<2>().norm();
    EXPECT_GE(reach, kMinReach);
    EXPECT_LE(reach, kMaxReach);
    // Visibility from the head camera is checked with the real renderer in tests/perception.
    const int obstacles =
        static_cast<int>(std::count_if(scene.objects.begin(), scene.objects.end(),
                                       [](const SceneObject& o) { return o.role == Role::Obstacle; }));
    if (env == 1 || env == 3 || env == 5) {
      EXPECT_EQ(obstacles, 0);
    }
    with_obstacles += obstacles > 0;
  }
  if (env == 2 || env == 4 || env == 6) {
    EXPECT_GE(with_obstacles, 45);
  }
}

INSTANTIATE_TEST_SUITE_P(AllEnvs, SceneInvariants, ::testing::Range(1, 7));

// Place in a drawer (env 3, 4): the cabinet's top reaches forward over 30-80 % of the pulled-out part of the
// drawer (a desk top over an open drawer), so steep approaches to a container under it meet the board. Grasp
// drawers keep a flush top. In the drawer's frame +x points away from the robot: the drawer's front board is
// at the smallest x, the carcass front panel marks where the drawer leaves the cabinet.
TEST(SceneGenerate, PlaceDrawersHaveTheCabinetTopOverThePulledOutDrawer) {
  for (const Task task : {Task::Grasp, Task::Place}) {
    for (const int env : {3, 4}) {
      for (uint64_t seed = 0; seed < 10; ++seed) {
        SCOPED_TRACE(std::string(ToString(task)) + " env " + std::to_string(env) + " seed " +
                     std::to_string(seed));
        const Scene scene = GenerateScene(EnvSpec{.type = env, .task = task}, seed);
        const SceneObject& drawer = scene.objects[scene.target_support.object];
        ASSERT_EQ(drawer.kind, "drawer");
        ASSERT_EQ(drawer.model.parts.size(), size_t{kDrawerBoards});
        const auto& boards = drawer.model.parts;
        const double front = boards[kDrawerFront].hull.Bounds().min().x();
        const double carcass = boards[kCabinetFrontPanel].hull.Bounds().min().x();
        const double top = boards[kCabinetTop].hull.Bounds().min().x();
        const double exposed = carcass - front;
        ASSERT_GT(exposed, 0.05);
        const double over = (carcass - top) / exposed;
        if (task == Task::Grasp) {
          EXPECT_NEAR(over, 0.0, 1e-9);
        } else {
          EXPECT_GE(over, 0.3 - 1e-9);
          EXPECT_LE(over, 0.8 + 1e-9);
        }
        // Whatever the top, the target stands in the drawer below it.
        const Eigen::AlignedBox3d top_box = boards[kCabinetTop].hull.Transformed(drawer.X_WO).Bounds();
        const Eigen::AlignedBox3d target_box =
            scene.Target().model.mesh.Transformed(scene.Target().X_WO).Bounds();
        EXPECT_LT(target_box.max().z(), top_box.min().z());
      }
    }
  }
}

TEST(SceneIo, SaveLoadRoundTrip) {
  const fs::path dir = TempDir("scene_io");
  for (Task task : {Task::Grasp, Task::Place}) {
    const Scene scene = GenerateScene(EnvSpec{.type = 4, .task = task}, 11);
    SaveScene(scene, dir);
    const Scene loaded = LoadScene(dir);
    EXPECT_EQ(SceneJson(scene), SceneJson(loaded));
    ASSERT_EQ(loaded.objects.size(), scene.objects.size());
    for (size_t i = 0; i < scene.objects.size(); ++i)
      EXPECT_NEAR(SignedVolume(loaded.objects[i].model.mesh), SignedVolume(scene.objects[i].model.mesh),
                  1e-9);
    if (task == Task::Place) {
      EXPECT_TRUE(loaded.Target().model.opening.has_value());
    }
  }
  fs::remove_all(dir);
}

TEST(SceneIo, MalformedSceneNamesFileAndField) {
  const fs::path dir = TempDir("scene_bad");
  SaveScene(GenerateScene(EnvSpec{.type = 1}, 1), dir);
  std::string text = ReadFile(dir / "scene.json");
  const std::string good = text;
  text.replace(text.find("\"xyz\"", text.find("\"objects\"")), 5, "\"xyq\"");  // an object's pose
  WriteFileAtomic(dir / "scene.json", text);
  try {
    LoadScene(dir);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("scene.json"), std::string::npos) << msg;
    EXPECT_NE(msg.find("xyz"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  WriteFileAtomic(dir / "scene.json", "{ not json");
  EXPECT_THROW(LoadScene(dir), InputError);
  WriteFileAtomic(dir / "scene.json", good);
  WriteFileAtomic(dir / "meshes/target.off", "OFF\n3 1 0\n0 0 0\n");  // truncated mesh
  EXPECT_THROW(LoadScene(dir), InputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace wts
