#include "robot/collision.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/rng.h"
#include "geometry/shapes.h"
#include "perception/observation.h"
#include "perception/occupancy.h"
#include "robot/kinematics.h"

namespace wts {
namespace {

// Two revolute joints: base (box, fixed), arm (cylinder r 0.04 over z 0.2..0.5 in W at q = 0) and tip (sphere
// r 0.05 at (0, 0, 0.6), box 6 x 4 x 8 cm at (0, 0, 0.7) at q = 0).
constexpr const char* kTinyUrdf = R"(<?xml version="1.0"?>
<robot name="tiny">
  <link name="base">
    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.2 0.2 0.1"/></geometry></collision>
  </link>
  <link name="arm">
    <inertial><mass value="1"/><origin xyz="0 0 0.2"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.25"/><geometry><cylinder radius="0.04" length="0.3"/></geometry></collision>
  </link>
  <link name="tip">
    <inertial><mass value="0.5"/><origin xyz="0 0 0.1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0 0 0.2"/><geometry><box size="0.06 0.04 0.08"/></geometry></collision>
  </link>
  <joint name="j0" type="revolute">
    <parent link="base"/><child link="arm"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <joint name="j1" type="revolute">
    <parent link="arm"/><child link="tip"/><origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/>
  </joint>
</robot>)";

RobotModel TinyRobot() {
  RobotOptions options;
  options.tool_frame = options.wrist_camera_frame = options.head_camera_frame = "";
  options.finger_links.clear();
  return RobotModel::FromUrdfString(kTinyUrdf, "tiny.urdf", options);
}

RobotModel ShippedAtBase(const std::string& name) {
  RobotModel model = RobotModel::Shipped(name);
  model.X_WB = RobotBasePose();
  return model;
}

SceneObject BoxObject(const std::string& name, const Vec3& size, const Isometry3& X_WO) {
  SceneObject object;
  object.name = name;
  object.kind = "box";
  object.X_WO = X_WO;
  object.model.mesh = MakeBox(size);
  object.model.parts.push_back(ConvexPart::FromHull(MakeBox(size)));
  return object;
}

Scene SceneOf(std::vector<SceneObject> objects) {
  Scene scene;
  scene.objects = std::move(objects);
  return scene;
}

Eigen::VectorXd Q(std::initializer_list<double> values) {
  Eigen::VectorXd q(static_cast<int>(values.size()));
  int i = 0;
  for (double v : values) q[i++] = v;
  return q;
}

Eigen::VectorXd RandomQ(const RobotModel& model, Rng& rng) {
  Eigen::VectorXd q(model.nq());
  for (int i = 0; i < model.nq(); ++i) q[i] = rng.Uniform(model.lower()[i], model.upper()[i]);
  return q;
}

// Whether p_W is within `pad` of one of the link's primitives (bounded by boxes/cylinders grown by pad).
bool LinkContains(const RobotModel& model, const RobotData& data, int link, const Vec3& p_W, double pad) {
  for (const LinkShape& shape : model.links()[link].shapes) {
    const Vec3 p = (data.X_WL[link] * shape.X_LS).inverse() * p_W;
    const double r = shape.size.x() + pad, half = 0.5 * shape.size.y() + pad;
    switch (shape.type) {
      case ShapeType::Sphere:
        if (p.norm() <= r) return true;
        break;
      case ShapeType::Cylinder:
        if (std::hypot(p.x(), p.y()) <= r && std::abs(p.z()) <= half) return true;
        break;
      case ShapeType::Capsule:
        if (Vec3(p.x(), p.y(), std::max(std::abs(p.z()) - half, 0.0)).norm() <= r) return true;
        break;
      case ShapeType::Box:
        if ((p.cwiseAbs() - 0.5 * shape.size).maxCoeff() <= pad) return true;
        break;
      case ShapeType::Convex:  // within pad of every face plane: a superset of the hull grown by pad
        if (shape.hull->PlaneDistance(p) <= pad) return true;
        break;
    }
  }
  return false;
}

// ---- tiny robot ----------------------------------------------------------------------------------------
TEST(CollisionTiny, BoxOnLinkCollidesAndNamesLinkAndObject) {
  const RobotModel model = TinyRobot();
  RobotData data(model);
  const CollisionWorld world = CollisionWorld::FromScene(
      SceneOf({BoxObject("obstacle_0", Vec3(0.06, 0.06, 0.06), YawPose(0, 0, 0.62, 0.3))}));
  ASSERT_EQ(world.NumObjects(), 1);
  EXPECT_EQ(world.ObjectName(0), "obstacle_0");
  RobotCollider collider(model, world);
  Contact contact;
  ASSERT_TRUE(collider.InCollision(&data, Q({0, 0}), &contact));
  EXPECT_EQ(contact.link, "tip");
  EXPECT_EQ(contact.object, "obstacle_0");
  EXPECT_FALSE(contact.self);
  // Tilting the tip away (j1 = 1.5 rad) frees it: the sphere drops to z <= 0.557 below the box (z >= 0.59).
  EXPECT_FALSE(collider.InCollision(&data, Q({0, 1.5}), &contact)) << contact.link;
}

TEST(CollisionTiny, FarAwayIsFreeAndMarginMakesNearMissCollide) {
  const RobotModel model = TinyRobot();
  RobotData data(model);
  // 1 cm gap between the tip sphere (x <= 0.05) and the box face at x = 0.06.
  const CollisionWorld world = CollisionWorld::FromScene(
      SceneOf({BoxObject("near", Vec3(0.1, 0.1, 0.1), YawPose(0.11, 0, 0.6, 0)),
               BoxObject("far", Vec3(0.3, 0.3, 0.3), YawPose(2.0, 1.0, 0.5, 0.7))}));
  ForwardKinematics(model, &data, Q({0, 0}));
  {
    RobotCollider exact(model, world);
    EXPECT_FALSE(exact.InCollision(data));
    Contact closest;
    EXPECT_NEAR(exact.MinDistance(data, &closest), 0.01, 1e-4);
    EXPECT_EQ(closest.link, "tip");
    EXPECT_EQ(closest.object, "near");
  }
  {
    CollisionOptions options;
    options.margin = 0.005;
    RobotCollider small(model, world, options);
    EXPECT_FALSE(small.InCollision(data));
    EXPECT_NEAR(small.MinDistance(data), 0.005, 1e-4);
  }
  {
    CollisionOptions options;
    options.margin = 0.02;
    RobotCollider large(model, world, options);
    Contact contact;
    EXPECT_TRUE(large.InCollision(data, &contact));
    EXPECT_EQ(contact.object, "near");
    EXPECT_LE(large.MinDistance(data), 0.0);
  }
}

TEST(CollisionTiny, MinDistanceMatchesAnalyticSphereBoxDistance) {
  const RobotModel model = TinyRobot();
  RobotData data(model);
  // Box [0.15, 0.25] x [0.05, 0.15] x [0.55, 0.65]: the tip sphere (centre (0, 0, 0.6), r 0.05) is closest,
  // at hypot(0.15, 0.05) - 0.05 (the tip box is 0.124 away, the arm 0.128).
  const CollisionWorld world =
      CollisionWorld::FromScene(SceneOf({BoxObject("box", Vec3(0.1, 0.1, 0.1), YawPose(0.2, 0.1, 0.6, 0))}));
  RobotCollider collider(model, world);
  ForwardKinematics(model, &data, Q({0, 0}));
  Contact closest;
  EXPECT_NEAR(collider.MinDistance(data, &closest), std::hypot(0.15, 0.05) - 0.05, 1e-4);
  EXPECT_EQ(closest.link, "tip");
  EXPECT_EQ(closest.object, "box");
  // Rotating j0 by 90 degrees turns the robot, not the (axisymmetric) sphere: same distance.
  ForwardKinematics(model, &data, Q({1.5707963267948966, 0}));
  EXPECT_NEAR(collider.MinDistance(data), std::hypot(0.15, 0.05) - 0.05, 1e-4);
}

TEST(CollisionTiny, IgnoredLinksAndObjectsAreNotReported) {
  const RobotModel model = TinyRobot();
  RobotData data(model);
  // "on_tip" overlaps only the tip sphere; "on_arm" only the arm cylinder (x 0.02..0.06 at z 0.3).
  const CollisionWorld world = CollisionWorld::FromScene(
      SceneOf({BoxObject("on_tip", Vec3(0.1, 0.1, 0.1), YawPose(0, 0, 0.6, 0)),
               BoxObject("on_arm", Vec3(0.04, 0.04, 0.04), YawPose(0.04, 0, 0.3, 0))}));
  ForwardKinematics(model, &data, Q({0, 0}));
  Contact contact;
  {
    CollisionOptions options;
    options.ignore_links = {"tip"};
    RobotCollider collider(model, world, options);
    ASSERT_TRUE(collider.InCollision(data, &contact));
    EXPECT_EQ(contact.link, "arm");
    EXPECT_EQ(contact.object, "on_arm");
  }
  {
    CollisionOptions options;
    options.ignore_objects = {"on_arm", "not_in_this_world"};
    RobotCollider collider(model, world, options);
    ASSERT_TRUE(collider.InCollision(data, &contact));
    EXPECT_EQ(contact.link, "tip");
    EXPECT_EQ(contact.object, "on_tip");
  }
  {
    CollisionOptions options;
    options.ignore_objects = {"on_arm"};
    options.ignore_links = {"tip"};
    RobotCollider collider(model, world, options);
    EXPECT_FALSE(collider.InCollision(data, &contact));
  }
  {
    CollisionOptions options;
    options.world = false;
    RobotCollider collider(model, world, options);
    EXPECT_FALSE(collider.InCollision(data, &contact));
  }
  CollisionOptions bad;
  bad.ignore_links = {"no_such_link"};
  EXPECT_THROW(RobotCollider(model, world, bad), InputError);
}

// The unseen region over a tall shelf (perception/observation.h UnseenAbove, the last cuboid) is named as one
// in the perceived collision world.
TEST(CollisionPerceived, ObservationWorldNamesTheUnseenRegion) {
  for (uint64_t seed : {1u, 2u}) {
    const Scene scene = GenerateScene(EnvSpec{.type = 5}, seed);
    const Raycaster raycaster(scene);
    ObserveOptions observe;
    observe.build_occupancy = false;
    const Observation obs = Observe(raycaster, {HeadCamera(848, 480)}, observe, 3);
    ASSERT_FALSE(obs.cuboids.empty()) << "seed " << seed;
    ASSERT_EQ(obs.cuboids.back().segment, 0) << "seed " << seed;
    const CollisionWorld world = CollisionWorld::FromObservation(obs.cuboids, nullptr);
    EXPECT_EQ(world.ObjectName(static_cast<int>(obs.cuboids.size()) - 1), "unseen_structure")
        << "seed " << seed;
  }
}

TEST(CollisionTiny, PerceivedWorldCuboidsAndOctree) {
  const RobotModel model = TinyRobot();
  RobotData data(model);
  // A cuboid (obstacle segment 3, y 0.22..0.32) beside the tip and a wall of points at x = 0.22 turned into
  // an OcTree.
  Cuboid cuboid;
  cuboid.X_WB = YawPose(0, 0.27, 0.6, 0);
  cuboid.half_extents = Vec3(0.05, 0.05, 0.05);
  cuboid.segment = 3;
  Cuboid table;
  table.X_WB = YawPose(0, 0, -0.3, 0);
  table.half_extents = Vec3(0.5, 0.5, 0.02);
  table.label = Role::Table;
  SensorView wall;
  for (int i = 0; i <= 60; ++i) {
    for (int j = 0; j <= 100; ++j) {
      wall.cloud.points.emplace_back(0.22f, -0.15f + 0.005f * i, 0.3f + 0.005f * j);
      wall.cloud.labels.push_back(Role::Obstacle);
      wall.cloud.segments.push_back(1);
    }
  }
  wall.origin_W = Vec3(-0.5, 0, 0.6);
  const auto tree = BuildOccupancy({wall});
  const CollisionWorld world = CollisionWorld::FromObservation({table, cuboid}, tree.get());
  ASSERT_EQ(world.NumObjects(), 3);
  EXPECT_EQ(world.ObjectName(0), "table");
  EXPECT_EQ(world.ObjectName(1), "obstacle_3");
  EXPECT_EQ(world.ObjectName(2), "octree");
  EXPECT_EQ(world.FindObject("octree"), 2);
  EXPECT_EQ(world.FindObject("obstacle_7"), -1);

  RobotCollider collider(model, world);
  Contact contact;
  EXPECT_FALSE(collider.InCollision(&data, Q({0, 0}), &contact)) << contact.link << " " << contact.object;
  // Tip toward +y (j0 = 90 deg turns the arm's x to +y; j1 = 1.2): the tip box reaches y = 0.234.
  ASSERT_TRUE(collider.InCollision(&data, Q({1.5707963267948966, 1.2}), &contact));
  EXPECT_EQ(contact.object, "obstacle_3");
  EXPECT_EQ(contact.link, "tip");
  // Tip toward +x (j1 = 1.5): the tip box reaches x = 0.24, through the wall.
  ASSERT_TRUE(collider.InCollision(&data, Q({0, 1.5}), &contact));
  EXPECT_EQ(contact.object, "octree");
  EXPECT_EQ(contact.link, "tip");
  // Same pose, tip toward -x: free.
  EXPECT_FALSE(collider.InCollision(&data, Q({0, -1.5})));
  // Cuboids only: the wall is gone.
  RobotCollider cuboids_only(model, CollisionWorld::FromObservation({table, cuboid}, nullptr));
  EXPECT_FALSE(cuboids_only.InCollision(&data, Q({0, 1.5})));
  // MinDistance: in collision with the wall -> <= 0; tip up -> the sphere (|x|, |y| <= 0.05) is 0.17 from
  // both the cuboid (y >= 0.22) and the wall's voxels (x >= 0.22), within the 1 cm voxel quantisation.
  ForwardKinematics(model, &data, Q({0, 1.5}));
  EXPECT_LE(collider.MinDistance(data), 0.0);
  ForwardKinematics(model, &data, Q({0, 0}));
  Contact closest;
  EXPECT_NEAR(collider.MinDistance(data, &closest), 0.22 - 0.05, 0.011);
  EXPECT_TRUE(closest.object == "obstacle_3" || closest.object == "octree") << closest.object;
}

TEST(CollisionTiny, EmptyWorldAndCopiesShareData) {
  const RobotModel model = TinyRobot();
  RobotData data(model);
  CollisionWorld empty;
  EXPECT_EQ(empty.NumObjects(), 0);
  RobotCollider collider(model, empty);
  ForwardKinematics(model, &data, Q({0, 0}));
  EXPECT_FALSE(collider.InCollision(data));
  EXPECT_TRUE(std::isinf(collider.MinDistance(data)));
  const CollisionWorld world =
      CollisionWorld::FromScene(SceneOf({BoxObject("box", Vec3(0.1, 0.1, 0.1), YawPose(0, 0, 0.6, 0))}));
  CollisionWorld copy = empty;
  copy = world;
  EXPECT_EQ(&copy.impl(), &world.impl());
  RobotCollider on_copy(model, copy);
  EXPECT_TRUE(on_copy.InCollision(data));
  EXPECT_THROW(world.ObjectName(1), InputError);
}

// ---- shipped robots --------------------------------------------------------------------------------------
class CollisionShipped : public ::testing::TestWithParam<const char*> {};

TEST_P(CollisionShipped, HomeIsFreeAndABoxOnEachLinkCollidesNamingIt) {
  const RobotModel model = ShippedAtBase(GetParam());
  RobotData data(model);
  ForwardKinematics(model, &data, model.Home());
  const CollisionWorld far =
      CollisionWorld::FromScene(SceneOf({BoxObject("far", Vec3(0.2, 0.2, 0.2), YawPose(3.0, 3.0, 0.5, 0))}));
  RobotCollider free_collider(model, far);
  Contact contact;
  EXPECT_FALSE(free_collider.InCollision(data, &contact)) << contact.link << " vs " << contact.object;
  int checked = 0;
  for (int l = 0; l < static_cast<int>(model.links().size()); ++l) {
    const RobotLink& link = model.links()[l];
    if (link.shapes.empty()) continue;
    const Vec3 p_W = data.X_WL[l] * link.shapes[0].X_LS.translation();
    const CollisionWorld world =
        CollisionWorld::FromScene(SceneOf({BoxObject("obstacle_1", Vec3(0.01, 0.01, 0.01), MakePose(p_W))}));
    RobotCollider collider(model, world);
    ASSERT_TRUE(collider.InCollision(data, &contact)) << link.name;
    EXPECT_EQ(contact.object, "obstacle_1");
    EXPECT_FALSE(contact.self);
    const int named = model.LinkIndex(contact.link);
    // Link shapes overlap at the joints: the reported link must reach the 1 cm box.
    EXPECT_TRUE(named == l || LinkContains(model, data, named, p_W, 0.009))
        << link.name << " reported as " << contact.link;
    CollisionOptions options;
    options.ignore_objects = {"obstacle_1"};
    RobotCollider ignoring(model, world, options);
    EXPECT_FALSE(ignoring.InCollision(data)) << link.name;
    ++checked;
  }
  EXPECT_GE(checked, 8);
}

TEST_P(CollisionShipped, ClosedFingersHitABoxBetweenOpenFingers) {
  RobotModel model = ShippedAtBase(GetParam());
  RobotData data(model);
  ForwardKinematics(model, &data, model.Home());
  // A 2 cm cube at the tool centre point: between the open fingers (the gap is wider than 2 cm).
  ASSERT_GT(model.max_finger_opening(), 0.03);
  const CollisionWorld world =
      CollisionWorld::FromScene(SceneOf({BoxObject("held", Vec3(0.02, 0.02, 0.02), ToolPose(model, data))}));
  RobotCollider open(model, world);
  Contact contact;
  EXPECT_FALSE(open.InCollision(data, &contact)) << contact.link;
  model.SetFingerOpening(0.0);
  RobotCollider closed(model, world);
  ASSERT_TRUE(closed.InCollision(data, &contact));
  EXPECT_TRUE(contact.link == "left_finger" || contact.link == "right_finger") << contact.link;
  CollisionOptions options;
  options.ignore_links = {"left_finger", "right_finger"};
  RobotCollider grasping(model, world, options);
  EXPECT_FALSE(grasping.InCollision(data));
}

INSTANTIATE_TEST_SUITE_P(CollisionRobots, CollisionShipped, ::testing::Values("sawyer", "panda"));

TEST(CollisionSawyer, FoldedArmSelfCollidesHomeDoesNot) {
  const RobotModel model = ShippedAtBase("sawyer");
  RobotData data(model);
  CollisionOptions options;
  options.world = false;
  RobotCollider collider(model, CollisionWorld(), options);
  Contact contact;
  EXPECT_FALSE(collider.InCollision(&data, model.Home(), &contact))
      << contact.link << " vs " << contact.object;
  // Elbow folded back (j3 near its limit) with the wrist bent onto the upper arm.
  Eigen::VectorXd folded = model.Home();
  folded[3] = -2.9;
  folded[5] = -2.9;
  ASSERT_TRUE(collider.InCollision(&data, folded, &contact));
  EXPECT_TRUE(contact.self);
  EXPECT_NE(contact.link, contact.object);
  CollisionOptions no_self = options;
  no_self.self_collision = false;
  RobotCollider without(model, CollisionWorld(), no_self);
  EXPECT_FALSE(without.InCollision(&data, folded));
}

// A self margin m: link pairs three or more actuated joints apart collide when closer than m. Along the
// straight joint path from home to the folded arm, the first colliding point with a 1 cm margin comes before
// the exact one, and the configurations between them are free for the exact check only. Pairs nearer in
// the chain keep the exact rule (the wrist's right_l5 and right_hand sit 5 mm apart at home).
TEST(CollisionSawyer, SelfMarginCollidesBeforeContact) {
  const RobotModel model = ShippedAtBase("sawyer");
  RobotData data(model);
  CollisionOptions exact;
  exact.world = false;
  CollisionOptions margin = exact;
  margin.self_margin = 0.01;  // home: right_l3 is 1-2 cm from the head's sphere
  RobotCollider touching(model, CollisionWorld(), exact), apart(model, CollisionWorld(), margin);
  Eigen::VectorXd folded = model.Home();
  folded[3] = -2.9;
  folded[5] = -2.9;
  auto at = [&](double t) -> Eigen::VectorXd { return (1 - t) * model.Home() + t * folded; };
  auto first_hit = [&](RobotCollider& c) {  // bisection on [0, 1]: free at 0, colliding at 1
    double lo = 0, hi = 1;
    EXPECT_FALSE(c.InCollision(&data, at(lo)));
    EXPECT_TRUE(c.InCollision(&data, at(hi)));
    for (int i = 0; i < 30; ++i) {
      const double mid = 0.5 * (lo + hi);
      (c.InCollision(&data, at(mid)) ? hi : lo) = mid;
    }
    return hi;
  };
  const double t_exact = first_hit(touching), t_margin = first_hit(apart);
  EXPECT_LT(t_margin, t_exact - 0.01);
  const Eigen::VectorXd between = at(0.5 * (t_margin + t_exact));
  Contact contact;
  EXPECT_FALSE(touching.InCollision(&data, between));
  ASSERT_TRUE(apart.InCollision(&data, between, &contact));
  EXPECT_TRUE(contact.self);
  CollisionOptions bad;
  bad.self_margin = -0.01;
  EXPECT_THROW(RobotCollider(model, CollisionWorld(), bad), InputError);
}

TEST(CollisionSawyer, TwoThreadsAgreeWithOneThread) {
  const RobotModel model = ShippedAtBase("sawyer");
  const CollisionWorld world = CollisionWorld::FromScene(GenerateScene(EnvSpec{.type = 6}, 11));
  Rng rng(5);
  std::vector<Eigen::VectorXd> qs;
  for (int i = 0; i < 1000; ++i) qs.push_back(RandomQ(model, rng));
  const auto run = [&](int begin, int end, std::vector<std::string>* out) {
    RobotData data(model);
    CollisionOptions options;
    options.margin = 0.01;
    RobotCollider collider(model, world, options);
    for (int i = begin; i < end; ++i) {
      Contact c;
      const bool hit = collider.InCollision(&data, qs[i], &c);
      const double d = collider.MinDistance(data);
      (*out)[i] = hit ? c.link + "|" + c.object + (c.self ? "|self" : "")
                      : "free " + std::to_string(std::max(d, 0.0));
    }
  };
  std::vector<std::string> serial(qs.size()), parallel(qs.size());
  run(0, static_cast<int>(qs.size()), &serial);
  std::thread a(run, 0, 500, &parallel), b(run, 500, 1000, &parallel);
  a.join();
  b.join();
  // Both threads over the same configurations too (maximum contention on the shared world).
  std::vector<std::string> again(qs.size());
  std::thread c(run, 0, 1000, &again), d(run, 0, 1000, &parallel);
  c.join();
  d.join();
  int hits = 0;
  for (size_t i = 0; i < qs.size(); ++i) {
    EXPECT_EQ(serial[i], parallel[i]) << i;
    EXPECT_EQ(serial[i], again[i]) << i;
    hits += serial[i].rfind("free", 0) != 0;
  }
  EXPECT_GT(hits, 50);  // both outcomes well represented
  EXPECT_LT(hits, 950);
}

// The occupancy as leaf boxes in the broadphase covers the same volume as fcl::OcTree: identical verdicts on
// configurations near an observed env-6 scene (FK + world only; self-collision off so the map decides).
TEST(CollisionSawyer, OccupancyAsLeafBoxesAgreesWithOcTree) {
  const RobotModel model = ShippedAtBase("sawyer");
  const Scene scene = GenerateScene(EnvSpec{.type = 6}, 2);
  const Raycaster raycaster(scene);
  ObserveOptions observe;
  const Observation obs = Observe(raycaster, {HeadCamera(320, 240)}, observe, 3);
  ASSERT_GT(obs.occupancy->getNumLeafNodes(), 100u);
  const CollisionWorld octree = CollisionWorld::FromObservation({}, obs.occupancy.get());
  const CollisionWorld boxes =
      CollisionWorld::FromObservation({}, obs.occupancy.get(), CollisionWorld::Occupancy::LeafBoxes);
  EXPECT_EQ(boxes.ObjectName(0), "octree");
  CollisionOptions options;
  options.self_collision = false;
  RobotCollider a(model, octree, options), b(model, boxes, options);
  RobotData data(model);
  Rng rng(9);
  int hits = 0, disagree = 0;
  for (int i = 0; i < 400; ++i) {
    ForwardKinematics(model, &data, RandomQ(model, rng));
    const bool ha = a.InCollision(data), hb = b.InCollision(data);
    hits += ha;
    disagree += ha != hb;
  }
  EXPECT_GT(hits, 20);
  EXPECT_EQ(disagree, 0);
}

}  // namespace
}  // namespace wts
