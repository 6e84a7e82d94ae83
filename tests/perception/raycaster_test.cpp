// Ray caster against closed-form depth (plane, sphere, oblique face), segment ids, packet borders, threads.
#include "perception/raycaster.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "geometry/shapes.h"

namespace wts {
namespace {

SceneObject MakeSceneObject(const std::string& name, Role role, TriMesh mesh, const Isometry3& X_WO) {
  SceneObject object;
  object.name = name;
  object.role = role;
  object.X_WO = X_WO;
  object.model.mesh = std::move(mesh);
  return object;
}

Scene OneObjectScene(TriMesh mesh, const Isometry3& X_WO, Role role = Role::Obstacle) {
  Scene scene;
  scene.objects.push_back(MakeSceneObject("object", role, std::move(mesh), X_WO));
  return scene;
}

TriMesh Shifted(TriMesh mesh, const Vec3& offset) {
  mesh.V.colwise() += offset;
  return mesh;
}

// Camera at the world origin looking along +x (image right = -y, image down = -z).
DepthCamera CameraAlongX(int width, int height) {
  DepthCamera camera;
  camera.name = "test";
  camera.K = D435Intrinsics(width, height);
  camera.X_WC = LookAt(Vec3::Zero(), Vec3::UnitX());
  camera.max_depth = 10.0;
  return camera;
}

Vec3 RayW(const DepthCamera& camera, int u, int v) {
  return camera.X_WC.linear() * camera.RayC(u, v);
}

// A wall: the face x = distance of a 2 cm thick, 20 m wide box, rotated by `yaw` about z around that face's
// centre. Returns the face's outward normal (towards the camera) in *n_W.
Scene WallScene(double distance, double yaw, Vec3* n_W = nullptr) {
  const Mat3 R = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  const Vec3 p_WFace(distance, 0, 0);
  if (n_W) *n_W = R * -Vec3::UnitX();
  return OneObjectScene(MakeBox(Vec3(0.02, 20, 20)), MakePose(p_WFace + R * Vec3(0.01, 0, 0), R));
}

// Table, target, and a two-board structure (boards side by side), all seen from above.
Scene SegmentScene() {
  Scene scene;
  scene.objects.push_back(
      MakeSceneObject("table", Role::Table, MakeBox(Vec3(1.0, 0.8, 0.04)), MakePose(Vec3(0, 0, -0.02))));
  scene.objects.push_back(
      MakeSceneObject("target", Role::Target, MakeBox(Vec3(0.06, 0.06, 0.06)), MakePose(Vec3(0, 0, 0.03))));
  SceneObject shelf = MakeSceneObject("shelf", Role::Structure, TriMesh(), MakePose(Vec3(0.3, 0, 0)));
  for (double y : {-0.25, 0.25}) {
    ConvexPart board;
    board.hull = Shifted(MakeBox(Vec3(0.2, 0.3, 0.02)), Vec3(0, y, 0.2));
    shelf.model.mesh.Append(board.hull);
    shelf.model.parts.push_back(board);
  }
  scene.objects.push_back(shelf);
  return scene;
}

DepthCamera CameraAbove(int width, int height) {
  DepthCamera camera = CameraAlongX(width, height);
  camera.X_WC = LookAt(Vec3(0, 0, 1.2), Vec3::Zero(), Vec3::UnitX());
  return camera;
}

void ExpectSameImage(const DepthImage& a, const DepthImage& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_TRUE(a.depth == b.depth);
  EXPECT_TRUE(a.segment == b.segment);
  EXPECT_TRUE(a.cos_incidence == b.cos_incidence);
}

TEST(RaycastTest, PlaneFacingCameraHasClosedFormDepth) {
  const Raycaster raycaster(WallScene(1.0, 0.0));
  const DepthCamera camera = CameraAlongX(64, 48);
  DepthImage image;
  raycaster.Render(camera, &image, 1);
  ASSERT_EQ(image.width, 64);
  ASSERT_EQ(image.height, 48);
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const size_t i = image.Index(u, v);
      // The face is the plane x = 1 and the ray's z (= world x) component is 1: z-depth 1 everywhere.
      EXPECT_NEAR(image.depth[i], 1.0, 1e-5) << u << "," << v;
      EXPECT_EQ(image.segment[i], 1);
      EXPECT_NEAR(image.cos_incidence[i], 1.0 / camera.RayC(u, v).norm(), 1e-5);
    }
  }
}

TEST(RaycastTest, ObliqueBoxFaceHasClosedFormDepth) {
  Vec3 n_W;
  const double distance = 1.0, yaw = 35.0 * M_PI / 180.0;
  const Raycaster raycaster(WallScene(distance, yaw, &n_W));
  const DepthCamera camera = CameraAlongX(80, 60);
  DepthImage image;
  raycaster.Render(camera, &image, 1);
  const Vec3 p_WFace(distance, 0, 0);
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const size_t i = image.Index(u, v);
      const Vec3 d = RayW(camera, u, v);
      const double t = n_W.dot(p_WFace) / n_W.dot(d);  // plane n.p = n.p_face along p = t d
      ASSERT_GT(t, 0.0);
      EXPECT_NEAR(image.depth[i], t, 1e-5) << u << "," << v;
      EXPECT_NEAR(image.cos_incidence[i], std::abs(n_W.dot(d)) / d.norm(), 1e-5);
    }
  }
}

TEST(RaycastTest, SphereMatchesRaySphereIntersection) {
  const double r = 0.1;
  const Vec3 c_W(0.5, 0.02, -0.01);
  const TriMesh sphere = MakeSphere(r, 6);
  // Largest gap between the inscribed mesh and the sphere: r minus the smallest face-plane distance.
  double gap = 0.0;
  for (int f = 0; f < sphere.NumFaces(); ++f) {
    const Vec3 a = sphere.V.col(sphere.F(0, f)), b = sphere.V.col(sphere.F(1, f)),
               c = sphere.V.col(sphere.F(2, f));
    gap = std::max(gap, r - std::abs((b - a).cross(c - a).normalized().dot(a)));
  }
  // Along a ray at incidence cos the depth error is at most ~gap / cos. At subdivision 6 the gap is ~7e-6 m
  // at the largest faces' centres (the mid-edge sag r (1 - cos(half edge angle)) is only ~4e-6), so the 1e-5
  // m closed-form check holds for cos >= 0.75; below that the per-pixel bound gap / cos is checked.
  ASSERT_LT(gap, 7.5e-6);

  const Raycaster raycaster(OneObjectScene(sphere, MakePose(c_W)));
  const DepthCamera camera = CameraAlongX(160, 120);
  DepthImage image;
  raycaster.Render(camera, &image, 1);
  int checked = 0;
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const size_t i = image.Index(u, v);
      const Vec3 d = RayW(camera, u, v);
      // |t d - c|^2 = r^2  ->  a t^2 - 2 b t + (|c|^2 - r^2) = 0
      const double a = d.squaredNorm(), b = d.dot(c_W), disc = b * b - a * (c_W.squaredNorm() - r * r);
      if (disc < 0) {  // the sphere is missed, so its inscribed mesh is too
        EXPECT_EQ(image.segment[i], 0) << u << "," << v;
        continue;
      }
      const double t = (b - std::sqrt(disc)) / a;
      if (image.segment[i] != 0) {
        EXPECT_GE(image.depth[i], t - 1e-6);  // the mesh is never in front
      }
      const double cos_true = std::abs((t * d - c_W).dot(d)) / (r * d.norm());
      if (cos_true < 0.3) continue;
      ASSERT_EQ(image.segment[i], 1) << u << "," << v;
      EXPECT_LE(image.depth[i], t + 1.05 * gap / cos_true + 1e-6) << u << "," << v;
      if (cos_true >= 0.75) {
        EXPECT_NEAR(image.depth[i], t, 1e-5) << u << "," << v;
      }
      EXPECT_NEAR(image.cos_incidence[i], cos_true, 0.02);
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
}

TEST(RaycastTest, SegmentIdsNameTableTargetAndEachStructurePart) {
  const Raycaster raycaster(SegmentScene());
  const std::vector<SegmentInfo>& segments = raycaster.Segments();
  ASSERT_EQ(segments.size(), 4u);
  const SegmentInfo expected[] = {
      {0, -1, Role::Table}, {1, -1, Role::Target}, {2, 0, Role::Structure}, {2, 1, Role::Structure}};
  for (size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(segments[k].object, expected[k].object) << k;
    EXPECT_EQ(segments[k].part, expected[k].part) << k;
    EXPECT_EQ(segments[k].role, expected[k].role) << k;
  }
  EXPECT_EQ(raycaster.NumTriangles(), 4u * 12u);

  struct Probe {
    double x, y;
    uint16_t segment;
    double height;  // of the hit surface
  };
  for (const Probe& p : {Probe{-0.3, 0.3, 1, 0.0}, Probe{0, 0, 2, 0.06}, Probe{0.3, -0.25, 3, 0.21},
                         Probe{0.3, 0.25, 4, 0.21}}) {
    uint16_t segment = 99;
    const double t = raycaster.CastRay(Vec3(p.x, p.y, 1.0), -Vec3::UnitZ(), &segment);
    EXPECT_EQ(segment, p.segment) << p.x << "," << p.y;
    EXPECT_NEAR(t, 1.0 - p.height, 1e-6);
  }
  uint16_t segment = 99;
  EXPECT_TRUE(std::isinf(raycaster.CastRay(Vec3(2, 2, 1), -Vec3::UnitZ(), &segment)));
  EXPECT_EQ(segment, 0);
  // t is in units of |dir|.
  EXPECT_NEAR(raycaster.CastRay(Vec3(0, 0, 1), Vec3(0, 0, -2)), 0.47, 1e-6);

  DepthImage image;
  raycaster.Render(CameraAbove(160, 120), &image);
  const std::set<uint16_t> seen(image.segment.begin(), image.segment.end());
  EXPECT_EQ(seen, (std::set<uint16_t>{0, 1, 2, 3, 4}));
}

TEST(RaycastTest, ThreadCountDoesNotChangeTheImage) {
  Scene scene = SegmentScene();
  scene.objects.push_back(
      MakeSceneObject("ball", Role::Obstacle, MakeSphere(0.05, 4), MakePose(Vec3(-0.2, 0.1, 0.05))));
  const Raycaster raycaster(scene);
  const DepthCamera camera = CameraAbove(160, 120);
  DepthImage one, two, all;
  raycaster.Render(camera, &one, 1);
  raycaster.Render(camera, &two, 2);
  raycaster.Render(camera, &all, 0);
  ExpectSameImage(one, two);
  ExpectSameImage(one, all);
  // Reusing an image across sizes gives the same result as a fresh one.
  raycaster.Render(CameraAbove(37, 23), &two, 2);
  raycaster.Render(camera, &two, 2);
  ExpectSameImage(one, two);
}

// Boards that overlap with their top faces in one plane, as a drawer's side board running up through the
// cabinet top: rays from above meet both faces at the same distance. The pixel goes to the smaller segment
// id, whichever order the objects are attached in and whichever board's triangles the traversal meets first.
TEST(RaycastTest, EqualDistanceHitsGoToTheSmallestSegmentId) {
  constexpr double kTop = 0.4021;
  // Top board 0.5 x 0.5 x 0.02; posts 0.08 x 0.08 and 0.4 m tall through it, rotated so that their
  // triangles cross the board's; and one board equal to the top board.
  std::vector<SceneObject> boards;
  boards.push_back(MakeSceneObject("top", Role::Obstacle, MakeBox(Vec3(0.5, 0.5, 0.02)),
                                   MakePose(Vec3(0, 0, kTop - 0.01))));
  for (int k = 0; k < 5; ++k) {
    const Mat3 R = Eigen::AngleAxisd(0.3 * k, Vec3::UnitZ()).toRotationMatrix();
    boards.push_back(MakeSceneObject("post" + std::to_string(k), Role::Obstacle,
                                     MakeBox(Vec3(0.08, 0.08, 0.4)),
                                     MakePose(Vec3(-0.16 + 0.08 * k, 0.04 * (k % 2), kTop - 0.2), R)));
  }
  boards.push_back(MakeSceneObject("copy", Role::Obstacle, MakeBox(Vec3(0.5, 0.5, 0.02)),
                                   MakePose(Vec3(0, 0, kTop - 0.01))));
  const DepthCamera camera = CameraAbove(96, 72);
  DepthImage image;
  for (const bool reversed : {false, true}) {
    Scene scene;
    scene.objects = boards;
    if (reversed) std::reverse(scene.objects.begin(), scene.objects.end());
    const Raycaster raycaster(scene);
    EXPECT_EQ(raycaster.NumTieProneSegments(), scene.objects.size());  // every top face overlaps another
    raycaster.Render(camera, &image, 1);
    int hits = 0;
    for (int v = 0; v < image.height; ++v) {
      for (int u = 0; u < image.width; ++u) {
        const size_t i = image.Index(u, v);
        if (image.segment[i] == 0) continue;
        ++hits;
        // Every board's top face is the plane z = kTop. The expected id is that of the first object in the
        // scene whose top face covers the pixel's point. Pixels within 0.1 mm of a face's edge are left out:
        // the test's own point is only float-accurate there.
        const Vec3 p_W = camera.X_WC.translation() + RayW(camera, u, v) * (1.2 - kTop);
        uint16_t expected = 0;
        bool near_edge = false;
        for (size_t o = 0; o < scene.objects.size() && expected == 0 && !near_edge; ++o) {
          const SceneObject& object = scene.objects[o];
          const Vec3 p_O = object.X_WO.inverse() * p_W;
          const double half = (object.name == "top" || object.name == "copy") ? 0.25 : 0.04;
          const double outside = std::max(std::abs(p_O.x()), std::abs(p_O.y())) - half;
          if (outside < -1e-4) expected = static_cast<uint16_t>(o + 1);
          near_edge = std::abs(outside) <= 1e-4;
        }
        if (near_edge) continue;
        EXPECT_NEAR(image.depth[i], 1.2 - kTop, 1e-5) << u << "," << v;
        EXPECT_EQ(image.segment[i], expected)
            << (reversed ? "reversed" : "in order") << " at " << u << "," << v;
        uint16_t single = 99;
        raycaster.CastRay(camera.X_WC.translation(), RayW(camera, u, v), &single);
        EXPECT_EQ(single, expected) << (reversed ? "reversed" : "in order") << " at " << u << "," << v;
      }
    }
    EXPECT_GT(hits, image.width * image.height / 8);
  }
}

// Only faces that share an area count as tie-prone: boards that abut edge to edge (a shelf's top on its
// sides), boards apart, and a box on a table (its bottom faces down, the table's top up) do not.
TEST(RaycastTest, AbuttingFacesAreNotTieProne) {
  Scene scene = SegmentScene();
  EXPECT_EQ(Raycaster(scene).NumTieProneSegments(), 0u);
  scene.objects.push_back(
      MakeSceneObject("left", Role::Obstacle, MakeBox(Vec3(0.2, 0.2, 0.02)), MakePose(Vec3(-0.3, 0.2, 0.3))));
  scene.objects.push_back(MakeSceneObject("right", Role::Obstacle, MakeBox(Vec3(0.2, 0.2, 0.02)),
                                          MakePose(Vec3(-0.1, 0.2, 0.3))));
  EXPECT_EQ(Raycaster(scene).NumTieProneSegments(), 0u);
  scene.objects.push_back(MakeSceneObject("over", Role::Obstacle, MakeBox(Vec3(0.2, 0.2, 0.02)),
                                          MakePose(Vec3(-0.2, 0.25, 0.3))));
  EXPECT_EQ(Raycaster(scene).NumTieProneSegments(), 3u);  // "over" shares area with both
}

TEST(RaycastTest, PartialTilesAtOddSizesMatchSingleRays) {
  Scene scene = SegmentScene();
  scene.objects.push_back(
      MakeSceneObject("ball", Role::Obstacle, MakeSphere(0.05, 4), MakePose(Vec3(-0.2, 0.1, 0.05))));
  const Raycaster raycaster(scene);
  for (auto [w, h] : {std::pair{37, 23}, std::pair{5, 3}, std::pair{1, 1}}) {
    const DepthCamera camera = CameraAbove(w, h);
    DepthImage image;
    raycaster.Render(camera, &image, 2);
    ASSERT_EQ(image.depth.size(), static_cast<size_t>(w * h));
    int hits = 0;
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        const size_t i = image.Index(u, v);
        uint16_t segment = 99;
        const double t = raycaster.CastRay(camera.X_WC.translation(), RayW(camera, u, v), &segment);
        EXPECT_EQ(image.segment[i], segment) << w << "x" << h << " at " << u << "," << v;
        EXPECT_NEAR(image.depth[i], std::isinf(t) ? 0.0 : t, 1e-5)
            << w << "x" << h << " at " << u << "," << v;
        hits += segment != 0;
      }
    }
    EXPECT_GT(hits, 0);
  }
}

TEST(RaycastTest, MinAndMaxDepth) {
  DepthCamera camera = CameraAlongX(24, 16);
  DepthImage image;
  // Closer than min_depth (0.17 m): no depth, but the segment is kept.
  Raycaster(WallScene(0.1, 0.0)).Render(camera, &image, 1);
  for (size_t i = 0; i < image.depth.size(); ++i) {
    EXPECT_EQ(image.depth[i], 0.0f);
    EXPECT_EQ(image.segment[i], 1);
  }
  // Beyond max_depth: nothing hit.
  camera.max_depth = 1.5;
  Raycaster(WallScene(2.0, 0.0)).Render(camera, &image, 1);
  for (size_t i = 0; i < image.depth.size(); ++i) {
    EXPECT_EQ(image.depth[i], 0.0f);
    EXPECT_EQ(image.segment[i], 0);
    EXPECT_EQ(image.cos_incidence[i], 0.0f);
  }
  // In range.
  Raycaster(WallScene(1.2, 0.0)).Render(camera, &image, 1);
  for (size_t i = 0; i < image.depth.size(); ++i) EXPECT_NEAR(image.depth[i], 1.2, 1e-5);
}

TEST(RaycastTest, EmptySceneRendersNothing) {
  const Raycaster raycaster{Scene()};
  EXPECT_TRUE(raycaster.Segments().empty());
  DepthImage image = DepthImage();
  image.Resize(24, 16);
  std::fill(image.segment.begin(), image.segment.end(), 7);  // stale content is overwritten
  raycaster.Render(CameraAlongX(24, 16), &image, 2);
  for (size_t i = 0; i < image.depth.size(); ++i) {
    EXPECT_EQ(image.depth[i], 0.0f);
    EXPECT_EQ(image.segment[i], 0);
  }
  EXPECT_TRUE(std::isinf(raycaster.CastRay(Vec3::Zero(), Vec3::UnitX())));
}

TEST(RaycastTest, RejectsBadInput) {
  const Raycaster raycaster(WallScene(1.0, 0.0));
  DepthImage image;
  DepthCamera camera = CameraAlongX(24, 16);
  EXPECT_THROW(raycaster.Render(camera, &image, -1), InputError);
  camera.max_depth = 0.1;  // below min_depth
  EXPECT_THROW(raycaster.Render(camera, &image), InputError);
  camera = CameraAlongX(24, 16);
  camera.K.fx = 0;
  EXPECT_THROW(raycaster.Render(camera, &image), InputError);
  EXPECT_THROW(raycaster.CastRay(Vec3::Zero(), Vec3::Zero()), InputError);

  TriMesh broken = MakeBox(Vec3(1, 1, 1));
  broken.F(0, 0) = 100;  // out of range
  EXPECT_THROW(Raycaster(OneObjectScene(broken, Isometry3::Identity())), InputError);
}

}  // namespace
}  // namespace wts
