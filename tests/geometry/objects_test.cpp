// Procedural objects: valid closed meshes resting on z = 0, convex parts covering them, hollow containers.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include "core/error.h"
#include "geometry/mesh_io.h"
#include "geometry/objects.h"
#include "geometry/shapes.h"

namespace wts {
namespace {

constexpr int kSeeds = 20;

std::vector<ObjectKind> AllKinds() {
  std::vector<ObjectKind> kinds;
  for (int k = static_cast<int>(ObjectKind::Box); k <= static_cast<int>(ObjectKind::Basket); ++k) {
    kinds.push_back(static_cast<ObjectKind>(k));
  }
  return kinds;
}

ObjectModel Make(ObjectKind kind, uint64_t seed) {
  Rng rng({seed, static_cast<uint64_t>(kind)});
  return MakeObject(kind, rng);
}

// Smallest width of the vertices' projection onto a horizontal direction, over 180 directions.
double MinHorizontalWidth(const TriMesh& mesh) {
  double best = 1e9;
  for (int i = 0; i < 180; ++i) {
    const Eigen::Vector2d dir(std::cos(std::numbers::pi * i / 180), std::sin(std::numbers::pi * i / 180));
    const Eigen::VectorXd s = mesh.V.topRows<2>().transpose() * dir;
    best = std::min(best, s.maxCoeff() - s.minCoeff());
  }
  return best;
}

bool InsideAnyPart(const ObjectModel& model, const Vec3& p, double tolerance) {
  return std::any_of(model.parts.begin(), model.parts.end(),
                     [&](const ConvexPart& part) { return part.PlaneDistance(p) <= tolerance; });
}

TEST(ObjectTest, EveryKindIsValidClosedAndCoveredByConvexParts) {
  for (ObjectKind kind : AllKinds()) {
    for (uint64_t seed = 0; seed < kSeeds; ++seed) {
      const std::string what = std::string(ToString(kind)) + " seed " + std::to_string(seed);
      const ObjectModel model = Make(kind, seed);
      ASSERT_EQ(model.kind, kind);
      ASSERT_NO_THROW(CheckMeshValid(model.mesh, what));
      const MeshReport report = InspectMesh(model.mesh);
      EXPECT_TRUE(report.closed) << what;
      EXPECT_TRUE(report.outward) << what;  // every component (mug body, handle bars) encloses volume
      const Eigen::AlignedBox3d box = model.mesh.Bounds();
      EXPECT_NEAR(box.min().z(), 0.0, 1e-9) << what;
      EXPECT_GT(box.sizes().minCoeff(), 0.01) << what;
      EXPECT_LT(box.sizes().maxCoeff(), 0.6) << what;
      // Resting face centred: the origin lies within the footprint.
      EXPECT_TRUE(box.min().head<2>().maxCoeff() < 0.0 && box.max().head<2>().minCoeff() > 0.0) << what;
      EXPECT_GT(model.mass, 0.005) << what;
      EXPECT_LT(model.mass, 5.0) << what;

      ASSERT_FALSE(model.parts.empty()) << what;
      for (size_t i = 0; i < model.parts.size(); ++i) {
        const ConvexPart& part = model.parts[i];
        const MeshReport hull = InspectMesh(part.hull);
        EXPECT_TRUE(hull.closed && hull.outward) << what << " part " << i;
        ASSERT_GE(part.planes.cols(), 4) << what << " part " << i;
        for (int v = 0; v < part.hull.NumVertices(); ++v) {  // convex: no hull vertex beyond a face plane
          ASSERT_LE(part.PlaneDistance(part.hull.V.col(v)), 1e-9) << what << " part " << i;
        }
        EXPECT_GE(part.hull.Bounds().min().z(), -1e-9) << what << " part " << i;
      }
      for (int v = 0; v < model.mesh.NumVertices(); ++v) {
        ASSERT_TRUE(InsideAnyPart(model, model.mesh.V.col(v), 1e-6))
            << what << ": vertex " << v << " uncovered";
      }
    }
  }
}

TEST(ObjectTest, ContainersHaveOpeningsAndHollowInteriors) {
  for (ObjectKind kind : AllKinds()) {
    const bool container = std::count(ContainerKinds().begin(), ContainerKinds().end(), kind) > 0;
    for (uint64_t seed = 0; seed < kSeeds; ++seed) {
      const std::string what = std::string(ToString(kind)) + " seed " + std::to_string(seed);
      const ObjectModel model = Make(kind, seed);
      ASSERT_EQ(model.opening.has_value(), container) << what;
      if (!container) continue;
      const ContainerOpening& o = *model.opening;
      EXPECT_GT(o.floor_height, 0.0) << what;
      EXPECT_GT(o.rim_height, o.floor_height + 0.02) << what;
      EXPECT_NEAR(o.rim_height, model.mesh.Bounds().max().z(), 0.03) << what;
      EXPECT_GT(o.half_extents.minCoeff(), 0.04) << what;
      EXPECT_EQ(o.round, kind == ObjectKind::Bowl || kind == ObjectKind::Pan) << what;
      // The opening's centre just above the floor, and points half-way to the walls at mid height, are in
      // no convex part: a physics engine sees the container as hollow.
      EXPECT_FALSE(InsideAnyPart(model, Vec3(0, 0, o.floor_height + 0.002), 0.0)) << what;
      EXPECT_TRUE(InsideAnyPart(model, Vec3(0, 0, 0.5 * o.floor_height), 0.0)) << what << ": floor missing";
      const double z_mid = 0.5 * (o.floor_height + o.rim_height);
      for (double sx : {-0.5, 0.5}) {
        for (double sy : {-0.5, 0.5}) {
          EXPECT_FALSE(
              InsideAnyPart(model, Vec3(sx * o.half_extents.x(), sy * o.half_extents.y(), z_mid), 0.0))
              << what;
        }
      }
    }
  }
}

TEST(ObjectTest, CupsAndMugsAreHollowToo) {
  for (ObjectKind kind : {ObjectKind::Mug, ObjectKind::Cup}) {
    for (uint64_t seed = 0; seed < kSeeds; ++seed) {
      const ObjectModel model = Make(kind, seed);
      const double top = model.mesh.Bounds().max().z();
      EXPECT_FALSE(InsideAnyPart(model, Vec3(0, 0, 0.5 * top), 0.0)) << ToString(kind) << " seed " << seed;
      EXPECT_TRUE(InsideAnyPart(model, Vec3(0, 0, 0.001), 0.0)) << ToString(kind) << " seed " << seed;
    }
  }
}

TEST(ObjectTest, GraspablesFitTheGripperStroke) {
  for (ObjectKind kind : GraspableKinds()) {
    for (uint64_t seed = 0; seed < kSeeds; ++seed) {
      const ObjectModel model = Make(kind, seed);
      EXPECT_LE(MinHorizontalWidth(model.mesh), 0.075) << ToString(kind) << " seed " << seed;
      EXPECT_GE(model.mesh.Bounds().max().z(), 0.04) << ToString(kind) << " seed " << seed;
    }
  }
  EXPECT_EQ(std::count(GraspableKinds().begin(), GraspableKinds().end(), ObjectKind::Bowl), 0);
  for (ObjectKind kind : ContainerKinds()) {
    EXPECT_EQ(std::count(GraspableKinds().begin(), GraspableKinds().end(), kind), 0) << ToString(kind);
  }
  for (ObjectKind kind : {ObjectKind::Pan, ObjectKind::Bin, ObjectKind::Basket}) {
    EXPECT_EQ(std::count(ObstacleKinds().begin(), ObstacleKinds().end(), kind), 0) << ToString(kind);
  }
}

TEST(ObjectTest, SameSeedSameObjectDifferentSeedsDifferentDimensions) {
  for (ObjectKind kind : AllKinds()) {
    const ObjectModel a = Make(kind, 3), b = Make(kind, 3), c = Make(kind, 4);
    EXPECT_EQ(a.mesh.V, b.mesh.V) << ToString(kind);
    EXPECT_EQ(a.mesh.F, b.mesh.F) << ToString(kind);
    EXPECT_EQ(a.mass, b.mass) << ToString(kind);
    EXPECT_NE(a.mesh.Bounds().sizes(), c.mesh.Bounds().sizes()) << ToString(kind);
  }
}

TEST(ObjectTest, MeshesRoundTripThroughFilesExactly) {
  // Scenes are saved with their meshes as files: a reloaded object must be the same mesh, bit for bit.
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("wts_objects_test_" + std::to_string(getpid()) + ".off");
  for (ObjectKind kind : AllKinds()) {
    const ObjectModel model = Make(kind, 5);
    WriteMesh(model.mesh, file);
    const TriMesh back = ReadMesh(file);
    ASSERT_EQ(back.NumVertices(), model.mesh.NumVertices()) << ToString(kind);
    ASSERT_EQ(back.NumFaces(), model.mesh.NumFaces()) << ToString(kind);
    EXPECT_EQ(back.V, model.mesh.V) << ToString(kind);
    EXPECT_EQ(back.F, model.mesh.F) << ToString(kind);
  }
  std::filesystem::remove(file);
}

TEST(ObjectTest, KindNamesRoundTrip) {
  for (ObjectKind kind : AllKinds()) EXPECT_EQ(ParseObjectKind(ToString(kind)), kind);
  try {
    ParseObjectKind("teapot");
    FAIL() << "no throw";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("teapot"), std::string::npos) << message;
    EXPECT_NE(message.find("convex_blob"), std::string::npos) << message;
  }
}

TEST(ObjectTest, ObjectFromMeshReframesOntoTheGround) {
  const TriMesh mesh = MakeBox(Vec3(0.1, 0.2, 0.3)).Transformed(MakePose(Vec3(1, 2, 3)));
  const ObjectModel model = ObjectFromMesh(mesh, {}, 1000.0);
  const Eigen::AlignedBox3d box = model.mesh.Bounds();
  EXPECT_NEAR(box.min().z(), 0.0, 1e-12);
  EXPECT_NEAR(box.center().x(), 0.0, 1e-12);
  EXPECT_NEAR(box.center().y(), 0.0, 1e-12);
  ASSERT_EQ(model.parts.size(), 1u);
  EXPECT_NEAR(SignedVolume(model.parts[0].hull), 0.006, 1e-12);
  EXPECT_NEAR(model.mass, 6.0, 1e-9);
  for (int v = 0; v < model.mesh.NumVertices(); ++v)
    EXPECT_TRUE(model.parts[0].Contains(model.mesh.V.col(v), -1e-9));
  EXPECT_THROW(ObjectFromMesh(TriMesh()), InputError);
}

}  // namespace
}  // namespace wts
