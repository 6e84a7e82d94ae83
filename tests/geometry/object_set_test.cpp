// Object sets from mesh folders: the export of procedural objects, loading, the split, the roles, the
// fingerprint, the scene generator drawing from a set, and one-line errors for bad input.
#include "geometry/object_set.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "geometry/mesh_io.h"
#include "geometry/scene.h"
#include "geometry/shapes.h"
#include "tests/expect_input_error.h"
#include "tests/test_folder.h"

namespace wts {
namespace {
namespace fs = std::filesystem;

constexpr int kCount = 28;  // every procedural kind twice

void WriteText(const fs::path& p, const std::string& text) {
  FILE* f = std::fopen(p.c_str(), "wb");
  ASSERT_NE(f, nullptr) << p;
  std::fwrite(text.data(), 1, text.size(), f);
  std::fclose(f);
}

// A binary STL of one triangle with vertex (x, 0, 0), (0, 1, 0), (0, 0, 1): NaN for x is the one way to put a
// non-finite number in a mesh file (the text formats' readers refuse "nan" as a number).
std::string BinaryStl(float x) {
  std::string bytes(80, ' ');  // header, not starting with "solid"
  const uint32_t n = 1;
  bytes.append(reinterpret_cast<const char*>(&n), 4);
  const float values[12] = {0, 0, 1, x, 0, 0, 0, 1, 0, 0, 0, 1};
  bytes.append(reinterpret_cast<const char*>(values), sizeof values);
  bytes.append(2, '\0');
  return bytes;
}

// The procedural kind an exported name stands for ("07_convex_blob.off" -> convex_blob).
ObjectKind KindOf(const std::string& name) {
  std::string stem = name.substr(name.find('_') + 1);
  if (const size_t dot = stem.find('.'); dot != std::string::npos) stem.erase(dot);
  return ParseObjectKind(stem);
}

bool In(const std::vector<ObjectKind>& kinds, ObjectKind k) {
  return std::find(kinds.begin(), kinds.end(), k) != kinds.end();
}

// One exported set for the suite, loaded without a grasp check (the width test only).
class ObjectSetTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("wts_object_set_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    names_ = new std::vector<std::string>(ExportProceduralObjects(*dir_, kCount, 3));
    set_ = new std::shared_ptr<const ObjectSet>(std::make_shared<const ObjectSet>(LoadObjectSet(*dir_)));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete names_;
    delete set_;
  }
  void SetUp() override { scratch_ = wts_test::FreshTestFolder("wts_object_set_case"); }
  void TearDown() override { fs::remove_all(scratch_); }

  static const ObjectSet& Set() { return **set_; }
  static const ObjectSetEntry& Entry(const std::string& name) {
    for (const ObjectSetEntry& e : Set().objects)
      if (e.name == name) return e;
    throw std::runtime_error("no entry " + name);
  }

  static fs::path* dir_;
  static std::vector<std::string>* names_;
  static std::shared_ptr<const ObjectSet>* set_;
  fs::path scratch_;
};
fs::path* ObjectSetTest::dir_ = nullptr;
std::vector<std::string>* ObjectSetTest::names_ = nullptr;
std::shared_ptr<const ObjectSet>* ObjectSetTest::set_ = nullptr;

TEST_F(ObjectSetTest, ExportWritesEveryKindAndLoadsBack) {
  ASSERT_EQ(names_->size(), static_cast<size_t>(kCount));
  std::map<ObjectKind, int> kinds;
  for (const std::string& name : *names_) ++kinds[KindOf(name)];
  EXPECT_EQ(kinds.size(), 14u);
  for (const auto& [kind, n] : kinds) EXPECT_EQ(n, 2) << ToString(kind);

  ASSERT_EQ(Set().objects.size(), static_cast<size_t>(kCount));
  EXPECT_EQ(Set().total, kCount);
  for (const ObjectSetEntry& e : Set().objects) {
    SCOPED_TRACE(e.name);
    const ObjectKind kind = KindOf(e.name);
    EXPECT_EQ(e.model.kind, ObjectKind::Mesh);
    EXPECT_NEAR(e.model.mesh.V.row(2).minCoeff(), 0.0, 1e-12);  // rests on z = 0
    EXPECT_TRUE(e.closed);                                      // the procedural meshes are closed
    EXPECT_GT(e.volume, 0.0);
    EXPECT_GT(e.model.mass, 0.0);
    // A multi-part object is a sub-folder of its parts and mesh.off; a single-part one a file.
    Rng rng({0u});
    const bool several = MakeObject(kind, rng).parts.size() > 1;
    EXPECT_EQ(fs::is_directory(*dir_ / e.name), several);
    EXPECT_EQ(e.model.parts.size() > 1, several);
    EXPECT_EQ(e.files.size(), several ? e.model.parts.size() + 1 : 1u);
    EXPECT_EQ(e.reposed, kind == ObjectKind::Capsule);  // it lies on an edge of its 24-32 gon
    for (const std::string& f : e.files) EXPECT_TRUE(fs::is_regular_file(*dir_ / f)) << f;
    EXPECT_EQ(e.antipodal_grasps, -1);  // no grasp check given
  }
}

TEST_F(ObjectSetTest, RolesFollowTheProceduralKinds) {
  for (const ObjectSetEntry& e : Set().objects) {
    SCOPED_TRACE(e.name);
    const ObjectKind kind = KindOf(e.name);
    EXPECT_TRUE(e.resting.upright) << e.resting.upright_margin;
    EXPECT_GE(e.resting.stable, 1);
    // The containers (and only they) have an open top, found on their convex parts.
    EXPECT_EQ(e.model.opening.has_value(), In(ContainerKinds(), kind));
    EXPECT_EQ(e.place_target, In(ContainerKinds(), kind));
    // Every graspable kind fits the stroke (its promise); bowls and the large containers do not.
    if (In(GraspableKinds(), kind)) {
      EXPECT_TRUE(e.grasp_target);
    }
    if (In(ContainerKinds(), kind)) {
      EXPECT_FALSE(e.grasp_target);
    }
    // The obstacles are the procedural obstacle kinds' sizes: pans, bins and baskets are too large.
    const bool large = kind == ObjectKind::Pan || kind == ObjectKind::Bin || kind == ObjectKind::Basket;
    EXPECT_EQ(e.obstacle, !large);
  }
  EXPECT_GE(Set().grasp_targets.size(), 12u);
  EXPECT_EQ(Set().place_targets.size(), 8u);
}

TEST_F(ObjectSetTest, ContainerOpeningsMatchTheProceduralOnes) {
  // The same object made again (the export's stream is private): compare with the procedural openings of
  // the kind's ranges instead, and with the container's own parts.
  for (const ObjectSetEntry& e : Set().objects) {
    if (!e.model.opening) continue;
    SCOPED_TRACE(e.name);
    const ContainerOpening& o = *e.model.opening;
    const Eigen::AlignedBox3d box = e.model.mesh.Bounds();
    EXPECT_NEAR(o.rim_height, box.max().z(), KindOf(e.name) == ObjectKind::Basket ? 0.016 : 0.003);
    EXPECT_LT(o.floor_height, 0.01);  // the floors are 4-8 mm thick
    EXPECT_GE(o.half_extents.minCoeff(), 0.045);
    EXPECT_EQ(o.round, KindOf(e.name) == ObjectKind::Bowl || KindOf(e.name) == ObjectKind::Pan);
    // The opening is free of the convex parts: its centre half way down, and points at 90 % of its half
    // extents just under the rim (a bowl's opening is at its rim, as the procedural ones').
    std::vector<Vec3> free{Vec3(0, 0, 0.5 * (o.rim_height + o.floor_height))};
    for (double sx : {-0.9, 0.0, 0.9})
      for (double sy : {-0.9, 0.0, 0.9})
        if (!o.round || std::hypot(sx, sy) <= 0.9)
          free.emplace_back(sx * o.half_extents.x(), sy * o.half_extents.y(), o.rim_height - 0.006);
    for (const Vec3& p : free)
      for (const ConvexPart& part : e.model.parts) EXPECT_FALSE(part.Contains(p, 1e-4)) << p.transpose();
  }
}

TEST_F(ObjectSetTest, SplitIsDeterministicAndDisjoint) {
  const ObjectSet train = LoadObjectSet(*dir_, {.split = ObjectSplit::Train});
  const ObjectSet eval = LoadObjectSet(*dir_, {.split = ObjectSplit::Eval});
  std::set<std::string> a, b;
  for (const ObjectSetEntry& e : train.objects) a.insert(e.name);
  for (const ObjectSetEntry& e : eval.objects) b.insert(e.name);
  EXPECT_FALSE(a.empty());
  EXPECT_FALSE(b.empty());
  EXPECT_EQ(a.size() + b.size(), static_cast<size_t>(kCount));
  for (const std::string& n : b) EXPECT_EQ(a.count(n), 0u) << n;
  // The stated rule: 64-bit FNV-1a of the name, modulo 5, is 0 for the held-out objects.
  for (const std::string& name : *names_) {
    uint64_t h = 14695981039346656037ull;
    for (unsigned char c : name) h = (h ^ c) * 1099511628211ull;
    EXPECT_EQ(b.count(name), h % 5 == 0 ? 1u : 0u) << name;
    EXPECT_EQ(HeldOutForEvaluation(name), h % 5 == 0);
  }
  // Again: the same objects, the same fingerprints.
  const ObjectSet again = LoadObjectSet(*dir_, {.split = ObjectSplit::Eval, .threads = 1});
  ASSERT_EQ(again.objects.size(), eval.objects.size());
  for (size_t k = 0; k < eval.objects.size(); ++k) EXPECT_EQ(again.objects[k].name, eval.objects[k].name);
  EXPECT_EQ(again.fingerprint, eval.fingerprint);
  EXPECT_NE(train.fingerprint, eval.fingerprint);
  EXPECT_NE(train.fingerprint, Set().fingerprint);
}

TEST_F(ObjectSetTest, ListFilesDecideTheSplit) {
  for (const char* name : {"a.off", "b.off", "c.off"})
    WriteMesh(MakeBox(Vec3(0.05, 0.05, 0.08)), scratch_ / name);
  WriteText(scratch_ / "eval.txt", "# held out\n b.off \n\n");
  const ObjectSet eval = LoadObjectSet(scratch_, {.split = ObjectSplit::Eval});
  ASSERT_EQ(eval.objects.size(), 1u);
  EXPECT_EQ(eval.objects[0].name, "b.off");
  EXPECT_EQ(LoadObjectSet(scratch_, {.split = ObjectSplit::Train}).objects.size(), 2u);
  WriteText(scratch_ / "train.txt", "a.off\n");  // both lists: every object in exactly one
  wts_test::ExpectInputErrorNaming([&] { LoadObjectSet(scratch_); }, scratch_.string(), "c.off");
  WriteText(scratch_ / "train.txt", "a.off\nc.off\nb.off\n");
  wts_test::ExpectInputErrorNaming([&] { LoadObjectSet(scratch_); }, "eval.txt", "b.off");
  WriteText(scratch_ / "train.txt", "a.off\nteapot.stl\n");
  wts_test::ExpectInputErrorNaming([&] { LoadObjectSet(scratch_); }, "train.txt", "teapot.stl");
}

TEST_F(ObjectSetTest, FingerprintIsTheFilesContent) {
  // A copy elsewhere: the same fingerprint; one file changed: another.
  const fs::path copy = scratch_ / "copy";
  fs::copy(*dir_, copy, fs::copy_options::recursive);
  EXPECT_EQ(LoadObjectSet(copy).fingerprint, Set().fingerprint);
  const std::string first = Set().objects.front().files.front();
  WriteMesh(MakeBox(Vec3(0.05, 0.06, 0.07)), copy / first);
  EXPECT_NE(LoadObjectSet(copy).fingerprint, Set().fingerprint);
  // The scale is part of it too.
  EXPECT_NE(LoadObjectSet(*dir_, {.scale = 0.9}).fingerprint, Set().fingerprint);
  EXPECT_EQ(Set().FingerprintHex().size(), 16u);
}

TEST_F(ObjectSetTest, ScaleAndRolesFromObjectsJson) {
  WriteMesh(MakeBox(Vec3(50, 50, 80)), scratch_ / "mm.stl");  // millimetres
  WriteMesh(MakeBox(Vec3(0.05, 0.05, 0.08)), scratch_ / "box.off");
  WriteText(scratch_ / "objects.json",
            R"({"scale": 0.001, "objects": {"box.off": {"scale": 1, "role": "obstacle"}}})");
  const ObjectSet set = LoadObjectSet(scratch_);
  ASSERT_EQ(set.objects.size(), 2u);
  const ObjectSetEntry& box = set.objects[0];
  const ObjectSetEntry& mm = set.objects[1];
  EXPECT_EQ(box.name, "box.off");
  EXPECT_NEAR(box.model.mesh.Bounds().sizes().z(), 0.08, 1e-12);
  EXPECT_NEAR(mm.model.mesh.Bounds().sizes().z(), 0.08, 1e-12);
  EXPECT_EQ(box.role, ObjectRole::Obstacle);
  EXPECT_TRUE(box.obstacle);
  EXPECT_FALSE(box.grasp_target);  // declared an obstacle only
  EXPECT_TRUE(mm.grasp_target);
  EXPECT_TRUE(mm.obstacle);
  EXPECT_EQ(set.grasp_targets, std::vector<int>{1});
  // --objects-scale multiplies.
  EXPECT_NEAR(LoadObjectSet(scratch_, {.scale = 0.5}).objects[1].model.mesh.Bounds().sizes().z(), 0.04,
              1e-12);
}

TEST_F(ObjectSetTest, EveryMeshFormatAndOpenMeshesLoad) {
  const TriMesh box = MakeBox(Vec3(0.05, 0.06, 0.08)).Transformed(MakePose(Vec3(1, 2, 3)));
  for (const char* name : {"a.obj", "b.ply", "c.STL", "d.off"}) WriteMesh(box, scratch_ / name);
  // A box without its top: not watertight.
  TriMesh open = box;
  std::vector<int> kept;
  for (int f = 0; f < box.NumFaces(); ++f)
    if (box.V.row(2)(box.F(0, f)) + box.V.row(2)(box.F(1, f)) + box.V.row(2)(box.F(2, f)) < 9.1)
      kept.push_back(f);
  open.F.resize(3, static_cast<Eigen::Index>(kept.size()));
  for (size_t k = 0; k < kept.size(); ++k) open.F.col(static_cast<Eigen::Index>(k)) = box.F.col(kept[k]);
  ASSERT_EQ(open.NumFaces(), 10);
  WriteMesh(open, scratch_ / "e_open.off");
  const ObjectSet set = LoadObjectSet(scratch_);
  ASSERT_EQ(set.objects.size(), 5u);
  for (const ObjectSetEntry& e : set.objects) {
    SCOPED_TRACE(e.name);
    EXPECT_NEAR(e.model.mesh.Bounds().min().z(), 0.0, 1e-12);
    EXPECT_NEAR(e.model.mesh.Bounds().center().x(), 0.0, 1e-12);  // re-framed from (1, 2, 3)
    EXPECT_NEAR(e.volume, 0.05 * 0.06 * 0.08, 1e-9);              // an open mesh: its convex hull's
    EXPECT_EQ(e.closed, e.name != "e_open.off");
    EXPECT_TRUE(e.grasp_target && e.obstacle && e.resting.upright);
  }
}

TEST_F(ObjectSetTest, SceneGeneratorDrawsFromTheSet) {
  const std::set<std::string> names(names_->begin(), names_->end());
  for (Task task : {Task::Grasp, Task::Place}) {
    std::set<std::string> targets;
    for (int i : Set().Targets(task)) targets.insert("set:" + Set().objects[static_cast<size_t>(i)].name);
    std::set<std::string> obstacles;
    for (int i : Set().obstacles) obstacles.insert("set:" + Set().objects[static_cast<size_t>(i)].name);
    for (int env = 1; env <= 6; ++env) {
      for (uint64_t seed = 0; seed < 2; ++seed) {
        SCOPED_TRACE("env " + std::to_string(env) + " " + ToString(task) + " seed " + std::to_string(seed));
        EnvSpec spec{.type = env, .task = task};
        spec.objects = *set_;
        std::string why;
        ASSERT_TRUE(spec.IsValid(&why)) << why;
        const Scene scene = GenerateScene(spec, seed);
        EXPECT_EQ(targets.count(scene.Target().kind), 1u) << scene.Target().kind;
        EXPECT_EQ(scene.Target().model.kind, ObjectKind::Mesh);
        if (task == Task::Place) {
          EXPECT_TRUE(scene.Target().model.opening.has_value());
        }
        int set_obstacles = 0;
        for (const SceneObject& o : scene.objects) {
          if (o.role != Role::Obstacle) continue;
          EXPECT_EQ(obstacles.count(o.kind), 1u) << o.kind;
          ++set_obstacles;
        }
        EXPECT_EQ(set_obstacles > 0, spec.HasObstacles());
        // Reproducible from the seed; another seed, another scene.
        EXPECT_EQ(SceneJson(GenerateScene(spec, seed)), SceneJson(scene));
        EXPECT_NE(SceneJson(GenerateScene(spec, seed + 7)), SceneJson(scene));
      }
    }
  }
}

TEST_F(ObjectSetTest, SameObjectsAndScenesWhateverTheThreads) {
  auto one = std::make_shared<const ObjectSet>(LoadObjectSet(*dir_, {.threads = 1}));
  auto two = std::make_shared<const ObjectSet>(LoadObjectSet(*dir_, {.threads = 2}));
  ASSERT_EQ(one->objects.size(), two->objects.size());
  for (size_t k = 0; k < one->objects.size(); ++k) {
    const ObjectModel& a = one->objects[k].model;
    const ObjectModel& b = two->objects[k].model;
    EXPECT_TRUE(a.mesh.V == b.mesh.V && a.mesh.F == b.mesh.F) << one->objects[k].name;
    ASSERT_EQ(a.parts.size(), b.parts.size());
    for (size_t p = 0; p < a.parts.size(); ++p)
      EXPECT_TRUE(a.parts[p].hull.V == b.parts[p].hull.V && a.parts[p].hull.F == b.parts[p].hull.F);
  }
  EXPECT_EQ(one->fingerprint, two->fingerprint);
  EnvSpec spec{.type = 4};
  spec.objects = one;
  const std::string scene = SceneJson(GenerateScene(spec, 5));
  spec.objects = two;
  EXPECT_EQ(SceneJson(GenerateScene(spec, 5)), scene);
}

TEST_F(ObjectSetTest, SetCanProvideTargetsOnlyOrObstaclesOnly) {
  EnvSpec spec{.type = 2};
  spec.objects = *set_;
  spec.objects_use = ObjectSetUse::Targets;
  Scene scene = GenerateScene(spec, 4);
  EXPECT_EQ(scene.Target().kind.rfind("set:", 0), 0u);
  for (const SceneObject& o : scene.objects)
    if (o.role == Role::Obstacle) {
      EXPECT_NO_THROW(ParseObjectKind(o.kind)) << o.kind;
    }  // procedural
  spec.objects_use = ObjectSetUse::Obstacles;
  scene = GenerateScene(spec, 4);
  EXPECT_NO_THROW(ParseObjectKind(scene.Target().kind));
  EXPECT_NE(scene.Target().model.kind, ObjectKind::Mesh);
  int obstacles = 0;
  for (const SceneObject& o : scene.objects)
    if (o.role == Role::Obstacle) {
      EXPECT_EQ(o.kind.rfind("set:", 0), 0u) << o.kind;
      ++obstacles;
    }
  EXPECT_GT(obstacles, 0);
  EXPECT_EQ(ParseObjectSetUse("both"), ObjectSetUse::Both);
  EXPECT_THROW(ParseObjectSetUse("all"), InputError);
}

TEST_F(ObjectSetTest, RestingPosesOfSimpleShapes) {
  // A box rests on its 6 faces; a cone on its base only; a box tipped over an edge not upright.
  ObjectModel box = ObjectFromMesh(MakeBox(Vec3(0.05, 0.06, 0.08)));
  RestingPoses poses = FindRestingPoses(box, CentreOfMass(box, true));
  EXPECT_EQ(poses.faces, 6);
  EXPECT_EQ(poses.stable, 6);
  EXPECT_TRUE(poses.upright);
  EXPECT_NEAR(poses.upright_margin, 0.025, 1e-9);
  ObjectModel cone = ObjectFromMesh(MakeCone(0.04, 0.1, 32));
  poses = FindRestingPoses(cone, CentreOfMass(cone, true));
  EXPECT_GE(poses.stable, 1);
  EXPECT_TRUE(poses.upright);
  const ObjectModel tipped = ObjectFromMesh(
      MakeBox(Vec3(0.05, 0.06, 0.08))
          .Transformed(MakePose(Vec3::Zero(), Eigen::AngleAxisd(0.3, Vec3::UnitX()).toRotationMatrix())));
  poses = FindRestingPoses(tipped, CentreOfMass(tipped, true));
  EXPECT_FALSE(poses.upright);
  EXPECT_EQ(poses.stable, 6);
  EXPECT_NEAR(MinHorizontalWidth(box), 0.05, 1e-9);
}

// ---- bad input: one line naming the file and the problem
// ---------------------------------------------------
TEST_F(ObjectSetTest, BadFoldersAreOneLine) {
  wts_test::ExpectInputErrorNaming([&] { LoadObjectSet(scratch_); }, scratch_.string(), "no objects");
  wts_test::ExpectInputErrorNaming([&] { LoadObjectSet(scratch_ / "nope"); }, "nope", "no such folder");
  WriteText(scratch_ / "README.md", "not an object\n");  // ignored: still no objects
  wts_test::ExpectInputErrorNaming([&] { LoadObjectSet(scratch_); }, scratch_.string(), "no objects");
  fs::create_directories(scratch_ / "empty_part_folder");
  wts_test::ExpectInputErrorNaming([&] { LoadObjectSet(scratch_); }, "empty_part_folder", "no mesh files");
  fs::remove_all(scratch_ / "empty_part_folder");
  fs::create_directories(scratch_ / "two");
  WriteMesh(MakeBox(Vec3(0.05, 0.05, 0.05)), scratch_ / "two" / "mesh.off");
  WriteMesh(MakeBox(Vec3(0.05, 0.05, 0.05)), scratch_ / "two" / "mesh.stl");
  wts_test::ExpectInputErrorNaming([&] { LoadObjectSet(scratch_); }, "two", "mesh files");
  fs::remove_all(scratch_ / "two");
  WriteMesh(MakeBox(Vec3(0.05, 0.05, 0.05)), scratch_ / "box.off");
  wts_test::ExpectInputErrorNaming([&] { LoadObjectSet(scratch_, {.split = ObjectSplit::Eval}); },
                                   scratch_.string(), "no object in the eval split");
  wts_test::ExpectInputErrorNaming([&] { ParseObjectSplit("test"); }, "test", "expected train, eval or all");
}

TEST_F(ObjectSetTest, BadMeshesAreOneLine) {
  const fs::path sub = scratch_ / "set";
  auto expect = [&](const std::string& file, const std::string& text, const std::string& problem,
                    const ObjectSetOptions& options = {}) {
    fs::remove_all(sub);
    fs::create_directories(sub);
    WriteText(sub / file, text);
    wts_test::ExpectInputErrorNaming([&] { LoadObjectSet(sub, options); }, (sub / file).string(), problem);
  };
  expect("empty.stl", "", "empty.stl");
  expect("garbage.off", "this is not an OFF file\n", "garbage.off");
  expect("flat.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "flat.off");
  expect("nan.off", "OFF\n4 1 0\n0 0 0\nnan 0 0\n0 1 0\n0 0 1\n3 0 1 2\n", "nan.off");
  expect("nan.stl", BinaryStl(std::numeric_limits<float>::quiet_NaN()), "non-finite");
  // A 5 cm box at scale 0.1: 5 mm; at scale 20: 1 m.
  fs::remove_all(sub);
  fs::create_directories(sub);
  WriteMesh(MakeBox(Vec3(0.05, 0.05, 0.05)), sub / "box.off");
  wts_test::ExpectInputErrorNaming([&] { LoadObjectSet(sub, {.scale = 0.1}); }, "box.off", "too small");
  wts_test::ExpectInputErrorNaming([&] { LoadObjectSet(sub, {.scale = 20}); }, "box.off", "too large");
  WriteMesh(MakeBox(Vec3(0.05, 0.05, 0.001)), sub / "box.off");
  wts_test::ExpectInputErrorNaming([&] { LoadObjectSet(sub); }, "box.off", "too thin");
}

TEST_F(ObjectSetTest, BadObjectsJsonIsOneLine) {
  WriteMesh(MakeBox(Vec3(0.05, 0.05, 0.08)), scratch_ / "box.off");
  const std::string file = (scratch_ / "objects.json").string();
  auto expect = [&](const std::string& json, const std::string& field) {
    WriteText(file, json);
    wts_test::ExpectInputErrorNaming([&] { LoadObjectSet(scratch_); }, file, field);
  };
  expect("{", "not valid JSON");
  expect("[1]", "expected an object");
  expect(R"({"scale": -1})", "scale");
  expect(R"({"scale": "big"})", "scale: expected a number");
  expect(R"({"units": "mm"})", "units: unknown field");
  expect(R"({"objects": {"teapot.stl": {}}})", "objects.teapot.stl: no such object");
  expect(R"({"objects": {"box.off": {"role": "lamp"}}})", "objects.box.off.role: 'lamp'");
  expect(R"({"objects": {"box.off": {"scale": 0}}})", "objects.box.off.scale");
  expect(R"({"objects": {"box.off": {"mass": 1}}})", "objects.box.off.mass: unknown field");
}

TEST_F(ObjectSetTest, NoUsableTargetIsOneLine) {
  // A flat 30 x 30 cm slab: no grasp target (too wide), no container, not an obstacle (too large).
  WriteMesh(MakeBox(Vec3(0.3, 0.3, 0.05)), scratch_ / "slab.off");
  EnvSpec spec{.type = 2};
  spec.objects = std::make_shared<const ObjectSet>(LoadObjectSet(scratch_));
  const ObjectSetEntry& slab = spec.objects->objects[0];
  EXPECT_FALSE(slab.grasp_target || slab.place_target || slab.obstacle);
  EXPECT_FALSE(slab.notes.empty());
  std::string why;
  EXPECT_FALSE(spec.IsValid(&why));
  EXPECT_NE(why.find("no object usable as a grasp target"), std::string::npos) << why;
  EXPECT_NE(why.find(scratch_.string()), std::string::npos) << why;
  wts_test::ExpectInputErrorNaming([&] { GenerateScene(spec, 0); }, scratch_.string(), "grasp target");
  spec.objects_use = ObjectSetUse::Obstacles;
  EXPECT_FALSE(spec.IsValid(&why));
  EXPECT_NE(why.find("no object usable as an obstacle"), std::string::npos) << why;
  spec.type = 1;  // no obstacles in env 1: nothing is asked of the set
  EXPECT_TRUE(spec.IsValid(&why)) << why;
}

TEST_F(ObjectSetTest, ExportRefusesAFolderInUseAndBadArguments) {
  WriteText(scratch_ / "keep.txt", "x");
  wts_test::ExpectInputErrorNaming([&] { ExportProceduralObjects(scratch_, 3, 0); }, scratch_.string(),
                                   "not an empty folder");
  EXPECT_TRUE(fs::exists(scratch_ / "keep.txt"));
  wts_test::ExpectInputErrorNaming([&] { ExportProceduralObjects(scratch_ / "n", 0, 0); }, "count 0",
                                   "1..10000");
  wts_test::ExpectInputErrorNaming([&] { ExportProceduralObjects(scratch_ / "n", 1, 0, ".obj"); }, ".obj",
                                   "expected .off or .stl");
  // STL (unindexed) loads back as well.
  const std::vector<std::string> names = ExportProceduralObjects(scratch_ / "stl", 14, 1, ".stl");
  const ObjectSet set = LoadObjectSet(scratch_ / "stl");
  ASSERT_EQ(set.objects.size(), names.size());
  EXPECT_EQ(set.place_targets.size(), 4u);
}

}  // namespace
}  // namespace wts
