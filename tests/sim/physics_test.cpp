// Bullet judges: lift tests of boxes and cans between the 2F-85 pads, drop tests into a bin.
#include "sim/physics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "geometry/objects.h"
#include "geometry/shapes.h"

namespace wts {
namespace {

// A table as geometry/scene_generator.cpp builds it: 1.0 x 1.4 x 0.04, top surface at world z = 0.
SceneObject Table() {
  SceneObject table;
  table.name = "table";
  table.role = Role::Table;
  table.kind = "table";
  table.model.mesh = MakeBox(Vec3(1.0, 1.4, 0.04)).Transformed(MakePose(Vec3(0, 0, 0.02)));
  table.model.parts.push_back(ConvexPart::FromHull(table.model.mesh));
  table.model.mass = 30.0;
  table.X_WO = MakePose(Vec3(0, 0, -0.04));
  return table;
}

// A box of the given size, frame O at the centre of its bottom face.
ObjectModel BoxModel(const Vec3& size, double density = 500.0) {
  ObjectModel model;
  model.kind = ObjectKind::Box;
  model.mesh = MakeBox(size).Transformed(MakePose(Vec3(0, 0, 0.5 * size.z())));
  model.parts.push_back(ConvexPart::FromHull(model.mesh));
  model.mass = density * size.prod();
  return model;
}

Scene SceneWith(const ObjectModel& model, const Isometry3& X_WO, Role role = Role::Target) {
  Scene scene;
  scene.objects.push_back(Table());
  SceneObject object;
  object.name = "target";
  object.role = role;
  object.kind = ToString(model.kind);
  object.X_WO = X_WO;
  object.model = model;
  scene.objects.push_back(object);
  scene.target = 1;
  return scene;
}

// Tool frame with its approach (z) pointing straight down, closing axis (y) along world y, at `p`.
Isometry3 TopDownTool(const Vec3& p) {
  Mat3 R;
  R.col(1) = Vec3::UnitY();   // closing
  R.col(2) = -Vec3::UnitZ();  // approach
  R.col(0) = R.col(1).cross(R.col(2));
  return MakePose(p, R);
}

constexpr double kBox = 0.05;

TEST(LiftTest, BoxBetweenPadsIsHeld) {
  const Scene scene = SceneWith(BoxModel(Vec3::Constant(kBox)), YawPose(0.3, 0.1, 0, 0));
  const LiftResult r = LiftTest(scene, 1, TopDownTool(Vec3(0.3, 0.1, 0.5 * kBox)));
  EXPECT_TRUE(r.held) << r.reason << " rise " << r.lift_distance;
  EXPECT_EQ(r.reason, "held");
  EXPECT_TRUE(r.touched_left);
  EXPECT_TRUE(r.touched_right);
  EXPECT_NEAR(r.lift_distance, 0.10, 0.01);
  EXPECT_NEAR(r.X_WO_final.translation().z(), 0.10, 0.01);
  EXPECT_NEAR(r.X_WO_final.translation().x(), 0.3, 0.01);
  // The pads stopped at the box and squeezed it a little: the gap is just under its width.
  EXPECT_LT(r.final_gap, kBox);
  EXPECT_GT(r.final_gap, kBox - 0.006);
}

TEST(LiftTest, PadsBesideTheBoxAreEmpty) {
  const Scene scene = SceneWith(BoxModel(Vec3::Constant(kBox)), YawPose(0.3, 0.1, 0, 0));
  // 3 cm beside the box along x (pads 22 mm long): nothing between them.
  const double x = 0.3 + 0.5 * kBox + 0.011 + 0.03;
  const LiftResult r = LiftTest(scene, 1, TopDownTool(Vec3(x, 0.1, 0.5 * kBox)));
  EXPECT_FALSE(r.held);
  EXPECT_EQ(r.reason, "empty_grasp");
  EXPECT_NEAR(r.final_gap, 0.0, 1e-9);
  EXPECT_NEAR(r.lift_distance, 0.0, 0.005);
}

TEST(LiftTest, SqueezedBoxSurvivesOpenFingersDropIt) {
  const Scene scene = SceneWith(BoxModel(Vec3::Constant(kBox)), YawPose(0, 0, 0, 0.4));
  const Isometry3 X_WT = YawPose(0, 0, 0.5 * kBox, 0.4) * TopDownTool(Vec3::Zero());
  const LiftResult closed = LiftTest(scene, 1, X_WT);
  EXPECT_TRUE(closed.held) << closed.reason;
  LiftOptions open;
  open.close = false;
  open.squeeze = 0.0;
  open.initial_opening = kBox + 0.004;  // fingers 2 mm clear of each side
  const LiftResult r = LiftTest(scene, 1, X_WT, {}, open);
  EXPECT_FALSE(r.held);
  EXPECT_LT(r.lift_distance, 0.005);
  EXPECT_NEAR(r.X_WO_final.translation().z(), 0.0, 0.003);
}

TEST(LiftTest, CanAcrossItsDiameterIsHeld) {
  Rng rng(42);
  const ObjectModel can = MakeObject(ObjectKind::Can, rng);
  const Eigen::AlignedBox3d b = can.mesh.Bounds();
  ASSERT_LT(b.sizes().y(), 0.085);
  const Scene scene = SceneWith(can, YawPose(0.2, -0.2, 0, 0));
  const LiftResult r = LiftTest(scene, 1, TopDownTool(Vec3(0.2, -0.2, 0.5 * b.sizes().z())));
  EXPECT_TRUE(r.held) << r.reason << " rise " << r.lift_distance;
  EXPECT_NEAR(r.lift_distance, 0.10, 0.015);
  EXPECT_LT(r.final_gap, b.sizes().y());
}

TEST(LiftTest, CansOfSeveralSeedsAreHeld) {
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    Rng rng(seed);
    const ObjectModel can = MakeObject(ObjectKind::Can, rng);
    const double h = can.mesh.Bounds().sizes().z();
    const Scene scene = SceneWith(can, YawPose(0.0, 0.2, 0, 0.1 * double(seed)));
    const LiftResult r = LiftTest(scene, 1, TopDownTool(Vec3(0.0, 0.2, std::min(0.5 * h, h - 0.019))));
    EXPECT_TRUE(r.held) << "seed " << seed << ": " << r.reason << " rise " << r.lift_distance;
  }
}

TEST(LiftTest, SideGraspOfTallBoxIsHeld) {
  // Approach horizontally along world x, closing along world y, at two thirds of the height.
  const Vec3 size(0.04, 0.06, 0.10);
  const Scene scene = SceneWith(BoxModel(size), YawPose(0.1, 0, 0, 0));
  Mat3 R;
  R.col(1) = Vec3::UnitY();
  R.col(2) = Vec3::UnitX();
  R.col(0) = R.col(1).cross(R.col(2));
  const LiftResult r = LiftTest(scene, 1, MakePose(Vec3(0.1, 0, 0.066), R));
  EXPECT_TRUE(r.held) << r.reason;
}

TEST(LiftTest, BoxesOfSeveralSizesAndYawsAreHeld) {
  // Widths across the pads 4-7.5 cm (the graspable range), heights 4-12 cm, a few yaws; grasped top-down at
  // mid-height (capped so the pads stay above the table).
  const double widths[] = {0.04, 0.06, 0.075};
  const double heights[] = {0.04, 0.08, 0.12};
  const double yaws[] = {0.0, 0.7, -1.2};
  int held = 0, total = 0;
  for (double w : widths) {
    for (double h : heights) {
      for (double yaw : yaws) {
        const Scene scene = SceneWith(BoxModel(Vec3(0.05, w, h)), YawPose(0.1, -0.1, 0, yaw));
        const Isometry3 X_WT =
            YawPose(0.1, -0.1, std::min(0.5 * h, h - 0.019), yaw) * TopDownTool(Vec3::Zero());
        const LiftResult r = LiftTest(scene, 1, X_WT);
        EXPECT_TRUE(r.held) << "w " << w << " h " << h << " yaw " << yaw << ": " << r.reason << " rise "
                            << r.lift_distance;
        held += r.held ? 1 : 0;
        ++total;
      }
    }
  }
  EXPECT_EQ(held, total);
}

TEST(LiftTest, ZeroFrictionSlips) {
  const Scene scene = SceneWith(BoxModel(Vec3::Constant(kBox)), YawPose(0.3, 0.1, 0, 0));
  LiftOptions slippery;
  slippery.physics.object_friction = 0.0;
  const LiftResult r = LiftTest(scene, 1, TopDownTool(Vec3(0.3, 0.1, 0.5 * kBox)), {}, slippery);
  EXPECT_FALSE(r.held);
  EXPECT_EQ(r.reason, "grasp_slipped");
  EXPECT_TRUE(r.touched_left && r.touched_right);
}

TEST(LiftTest, GeneratedScenesWithStructuresRunWithoutCrashing) {
  for (int type : {4, 6}) {
    EnvSpec spec;
    spec.type = type;
    const Scene scene = GenerateScene(spec, 5);
    const Isometry3 X_WO = scene.Target().X_WO;
    const double h = scene.Target().model.mesh.Bounds().sizes().z();
    const Isometry3 X_WT =
        X_WO * MakePose(Vec3(0, 0, std::min(0.5 * h, h - 0.019))) * TopDownTool(Vec3::Zero());
    const LiftResult r = LiftTest(scene, scene.target, X_WT);
    EXPECT_FALSE(r.reason.empty());
    EXPECT_TRUE(r.X_WO_final.matrix().allFinite());
  }
}

TEST(LiftTest, Deterministic) {
  Rng rng(7);
  const Scene scene = SceneWith(MakeObject(ObjectKind::Can, rng), YawPose(0.1, 0.1, 0, 0.2));
  const Isometry3 X_WT = TopDownTool(Vec3(0.1, 0.1, 0.04));
  const LiftResult a = LiftTest(scene, 1, X_WT);
  const LiftResult b = LiftTest(scene, 1, X_WT);
  EXPECT_EQ(a.reason, b.reason);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_TRUE(a.X_WO_final.matrix() == b.X_WO_final.matrix());
  EXPECT_EQ(a.lift_distance, b.lift_distance);
}

TEST(LiftTest, BadInputsThrow) {
  const Scene scene = SceneWith(BoxModel(Vec3::Constant(kBox)), Isometry3::Identity());
  const Isometry3 X_WT = TopDownTool(Vec3(0, 0, 0.025));
  EXPECT_THROW(LiftTest(scene, 2, X_WT), InputError);
  EXPECT_THROW(LiftTest(scene, -1, X_WT), InputError);
  EXPECT_THROW(LiftTest(scene, 0, X_WT), InputError);  // the table
  LiftOptions bad;
  bad.physics.time_step = 0.0;
  EXPECT_THROW(LiftTest(scene, 1, X_WT, {}, bad), InputError);
  LiftOptions wide;
  wide.initial_opening = 0.2;
  EXPECT_THROW(LiftTest(scene, 1, X_WT, {}, wide), InputError);
  GripperGeometry g;
  g.pad_height = -1;
  EXPECT_THROW(LiftTest(scene, 1, X_WT, g), InputError);
  Scene empty = scene;
  empty.objects[1].model.parts.clear();
  empty.objects[1].model.mesh = TriMesh{};
  EXPECT_THROW(LiftTest(empty, 1, X_WT), InputError);
}

TEST(LiftTest, DegenerateFlatObjectDoesNotCrash) {
  // A zero-thickness square: parts are flat, the mesh has no volume.
  ObjectModel flat;
  flat.mesh.V.resize(3, 4);
  flat.mesh.V << -0.02, 0.02, 0.02, -0.02, -0.02, -0.02, 0.02, 0.02, 0, 0, 0, 0;
  flat.mesh.F.resize(3, 2);
  flat.mesh.F << 0, 0, 1, 2, 2, 3;
  ConvexPart part;
  part.hull = flat.mesh;
  flat.parts.push_back(part);
  const Scene scene = SceneWith(flat, MakePose(Vec3(0, 0, 0.001)));
  const LiftResult r = LiftTest(scene, 1, TopDownTool(Vec3(0, 0, 0.01)));
  EXPECT_FALSE(r.reason.empty());
  EXPECT_TRUE(r.X_WO_final.matrix().allFinite());
  // Parts of one, two and three points, and a part with a non-finite vertex (skipped), also as obstacles.
  ObjectModel odd = BoxModel(Vec3::Constant(kBox));
  for (int n = 1; n <= 3; ++n) {
    ConvexPart tiny;
    tiny.hull.V = Eigen::Matrix3Xd::Constant(3, n, 0.01);
    for (int i = 0; i < n; ++i) tiny.hull.V(0, i) += 0.005 * i;
    odd.parts.push_back(tiny);
  }
  ConvexPart bad;
  bad.hull.V = Eigen::Matrix3Xd::Constant(3, 4, std::nan(""));
  odd.parts.push_back(bad);
  Scene with_obstacle = SceneWith(odd, Isometry3::Identity());
  SceneObject obstacle = with_obstacle.objects[1];
  obstacle.name = "obstacle_0";
  obstacle.role = Role::Obstacle;
  obstacle.X_WO = MakePose(Vec3(0.2, 0, 0));
  with_obstacle.objects.push_back(obstacle);
  const LiftResult o = LiftTest(with_obstacle, 1, TopDownTool(Vec3(0, 0, 0.025)));
  EXPECT_TRUE(o.X_WO_final.matrix().allFinite());
  EXPECT_EQ(o.reason, "held");
}

class DropTestFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    Rng rng(3);
    bin_ = MakeObject(ObjectKind::Bin, rng);
    ASSERT_TRUE(bin_.opening.has_value());
    scene_ = SceneWith(bin_, YawPose(0.2, 0.1, 0, 0.3), Role::Target);
    item_ = BoxModel(Vec3(0.04, 0.03, 0.03));
  }
  // Release pose: the item's bottom `height` above the bin's rim, offset `side` along world y.
  Isometry3 Above(double side, double height) const {
    const double rim = bin_.opening->rim_height;
    return YawPose(0.2, 0.1 + side, rim + height, 0.1);
  }
  ObjectModel bin_;
  Scene scene_;
  ObjectModel item_;
};

TEST_F(DropTestFixture, LandsInside) {
  const PlaceResult r = DropTest(scene_, 1, item_, Above(0, 0.05));
  EXPECT_TRUE(r.inside) << r.reason << " p_CM " << r.p_CM.transpose();
  EXPECT_EQ(r.reason, "inside");
  EXPECT_TRUE(r.at_rest);
  // Resting on the inner floor: centre 1.5 cm above it.
  EXPECT_NEAR(r.p_CM.z(), bin_.opening->floor_height + 0.015, 0.004);
  EXPECT_TRUE(r.in_opening);
  EXPECT_LT(r.final_speed, DropOptions{}.rest_linear_speed);
  EXPECT_EQ(ToJson(r).rfind("{\"reason\":\"inside\",\"in_opening\":true,\"final_speed\":", 0), 0u)
      << ToJson(r);
}

TEST_F(DropTestFixture, MissesToTheSide) {
  const PlaceResult r = DropTest(scene_, 1, item_, MakePose(Vec3(0.2, 0.1 + 0.20 + 0.15, 0.05)));
  EXPECT_FALSE(r.inside);
  EXPECT_EQ(r.reason, "missed_container");
  EXPECT_NEAR(r.X_WO_final.translation().z(), 0.0, 0.004);  // on the table
}

TEST_F(DropTestFixture, NotAtRestWithinAShortCap) {
  DropOptions quick;
  quick.max_time = 0.05;
  quick.rest_time = 0.05;
  const PlaceResult r = DropTest(scene_, 1, item_, Above(0, 0.05), quick);
  EXPECT_FALSE(r.inside);
  EXPECT_EQ(r.reason, "not_at_rest");
  // Still falling when the cap stops it: the detail says how fast, and that it is still above the opening's
  // rim (not yet in the opening).
  EXPECT_GT(r.final_speed, DropOptions{}.rest_linear_speed);
  EXPECT_FALSE(r.in_opening);
  EXPECT_NE(ToJson(r).find("\"reason\":\"not_at_rest\",\"in_opening\":false"), std::string::npos)
      << ToJson(r);
}

TEST_F(DropTestFixture, Deterministic) {
  const PlaceResult a = DropTest(scene_, 1, item_, Above(0.02, 0.08));
  const PlaceResult b = DropTest(scene_, 1, item_, Above(0.02, 0.08));
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_TRUE(a.X_WO_final.matrix() == b.X_WO_final.matrix());
}

TEST_F(DropTestFixture, BadInputsThrow) {
  EXPECT_THROW(DropTest(scene_, 5, item_, Above(0, 0.05)), InputError);
  EXPECT_THROW(DropTest(scene_, 0, item_, Above(0, 0.05)), InputError);  // the table has no opening
  DropOptions bad;
  bad.max_time = -1;
  EXPECT_THROW(DropTest(scene_, 1, item_, Above(0, 0.05), bad), InputError);
  ObjectModel massless = item_;
  massless.mass = 0;
  EXPECT_THROW(DropTest(scene_, 1, massless, Above(0, 0.05)), InputError);
}

TEST(DropTest, IntoARoundBowl) {
  Rng rng(11);
  const ObjectModel bowl = MakeObject(ObjectKind::Bowl, rng);
  ASSERT_TRUE(bowl.opening.has_value());
  ASSERT_TRUE(bowl.opening->round);
  const Scene scene = SceneWith(bowl, YawPose(-0.1, 0.0, 0, 0));
  const ObjectModel item = BoxModel(Vec3(0.03, 0.03, 0.03));
  const double z = bowl.opening->rim_height + 0.05;
  const PlaceResult in = DropTest(scene, 1, item, YawPose(-0.1, 0.0, z, 0.5));
  EXPECT_EQ(in.reason, "inside") << in.p_CM.transpose();
  const PlaceResult out = DropTest(scene, 1, item, YawPose(-0.1, 0.25, 0.05, 0.5));
  EXPECT_EQ(out.reason, "missed_container") << out.p_CM.transpose();
}

// A tall item standing on the floor of a shallow bowl is inside although its centre of mass is above the
// rim; a bar lying across the rim is not (its lowest point rests on the rim).
TEST(DropTest, TallItemInAShallowBowlAndABarAcrossIt) {
  Rng rng(11);
  const ObjectModel bowl = MakeObject(ObjectKind::Bowl, rng);
  ASSERT_TRUE(bowl.opening.has_value());
  const Scene scene = SceneWith(bowl, YawPose(-0.1, 0.0, 0, 0));
  const double rim = bowl.opening->rim_height, floor = bowl.opening->floor_height;
  const double tall = 2.0 * (rim - floor) + 0.02;  // its centre of mass 1 cm above the rim
  const ObjectModel item = BoxModel(Vec3(0.05, 0.05, tall));
  const PlaceResult in = DropTest(scene, 1, item, YawPose(-0.1, 0.0, floor + 0.01, 0.3));
  EXPECT_EQ(in.reason, "inside") << in.p_CM.transpose();
  EXPECT_GT(in.p_CM.z(), rim);
  EXPECT_LT(in.bottom_z, floor + 0.01);
  const double across = 2.0 * bowl.opening->half_extents.x() + 0.10;
  const ObjectModel bar = BoxModel(Vec3(across, 0.03, 0.02));
  const PlaceResult on = DropTest(scene, 1, bar, YawPose(-0.1, 0.0, rim + 0.01, 0.0));
  EXPECT_EQ(on.reason, "missed_container") << on.p_CM.transpose() << " bottom " << on.bottom_z;
  EXPECT_GT(on.bottom_z, rim - 0.01);
}

// 5 x 5 x 8 cm boxes released tilted 3-8 cm above random bowls (compounds of flat convex sector pieces):
// without rolling and spinning resistance a good share are still rocking or spinning, inside the opening,
// when the 3 s cap ends the test (Bullet has no such resistance by default); with the default resistance
// nearly all come to rest inside. (Here: 16 of 80 against 4 of 80. A sweep of 240 such drops into bowls,
// bins, baskets and pans gave not_at_rest 28 without, 4 with.)
TEST(DropTest, BoxesRockingInBowlsComeToRestWithRollingResistance) {
  DropOptions none;
  none.rolling_friction = 0.0;
  none.spinning_friction = 0.0;
  int rocking = 0, settled = 0, rocking_inside = 0;
  const int n = 80;
  for (int trial = 0; trial < n; ++trial) {
    Rng rng(500 + trial);
    const ObjectModel bowl = MakeObject(ObjectKind::Bowl, rng);
    const Scene scene = SceneWith(bowl, Isometry3::Identity());
    const ObjectModel item = BoxModel(Vec3(0.05, 0.05, 0.08));
    const double r = 0.6 * bowl.opening->half_extents.x();
    // One draw per statement: the order of draws must not depend on how a compiler orders arguments.
    const double ax = rng.Uniform(-1, 1);
    const double ay = rng.Uniform(-1, 1);
    const double x = rng.Uniform(-r, r);
    const double y = rng.Uniform(-r, r);
    const double drop = rng.Uniform(0.03, 0.08);
    const double tilt = rng.Uniform(-1.2, 1.2);
    const Vec3 axis = Vec3(ax, ay, 0.2).normalized();
    const Isometry3 X = MakePose(Vec3(x, y, bowl.opening->rim_height + drop + 0.04),
                                 Eigen::AngleAxisd(tilt, axis).toRotationMatrix()) *
                        MakePose(Vec3(0, 0, -0.04));  // tilted about the box's centre
    const PlaceResult a = DropTest(scene, 1, item, X, none);
    const PlaceResult b = DropTest(scene, 1, item, X);
    rocking += a.reason == "not_at_rest";
    rocking_inside += a.reason == "not_at_rest" && a.in_opening;
    settled += b.reason == "inside";
    EXPECT_NE(b.reason, "missed_container") << "trial " << trial;
  }
  std::printf("without resistance not_at_rest %d of %d (%d in the opening); with it inside %d\n", rocking, n,
              rocking_inside, settled);
  EXPECT_GE(rocking, 8);  // measured: 16 of 80
  EXPECT_EQ(rocking_inside, rocking);
  EXPECT_GE(settled, n - 5);  // measured: 76 of 80
  EXPECT_LT(2 * (n - settled), rocking);
}

TEST_F(DropTestFixture, RollingResistanceOutOfRangeThrows) {
  DropOptions bad;
  bad.rolling_friction = -0.001;
  EXPECT_THROW(DropTest(scene_, 1, item_, Above(0, 0.05), bad), InputError);
  bad.rolling_friction = 0.0;
  bad.spinning_friction = 0.5;
  EXPECT_THROW(DropTest(scene_, 1, item_, Above(0, 0.05), bad), InputError);
}

// Not a timing assertion: prints the cost of one call of each judge for the logs.
TEST_F(DropTestFixture, ReportsTimePerCall) {
  const Scene lift_scene = SceneWith(BoxModel(Vec3::Constant(kBox)), Isometry3::Identity());
  const int n = 5;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) EXPECT_TRUE(LiftTest(lift_scene, 1, TopDownTool(Vec3(0, 0, 0.025))).held);
  const auto t1 = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) EXPECT_TRUE(DropTest(scene_, 1, item_, Above(0, 0.05)).inside);
  const auto t2 = std::chrono::steady_clock::now();
  const auto ms = [n](auto d) { return std::chrono::duration<double, std::milli>(d).count() / n; };
  std::printf("LiftTest %.1f ms/call, DropTest %.1f ms/call\n", ms(t1 - t0), ms(t2 - t1));
}

}  // namespace
}  // namespace wts
