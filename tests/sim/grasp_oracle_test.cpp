// Privileged grasp and place oracles: antipodal grasps, arm feasibility, place poses, scene validation.
#include "sim/antipodal_grasps.h"
#include "sim/grasp_plan.h"
#include "sim/place_oracle.h"
#include "sim/scene_validation.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "geometry/objects.h"
#include "geometry/scene.h"
#include "geometry/shapes.h"
#include "robot/collision.h"
#include "robot/kinematics.h"

namespace wts {
namespace {

const RobotModel& Sawyer() {
  static const RobotModel model = [] {
    RobotModel m = RobotModel::Shipped("sawyer");
    m.X_WB = RobotBasePose();
    return m;
  }();
  return model;
}

// An env-1 scene's table with `model` as the target, resting at the usual place.
Scene SceneWithTarget(ObjectModel model, ObjectKind kind, double yaw = 0.3) {
  Scene scene = GenerateScene(EnvSpec{.type = 1}, 0);
  scene.objects.resize(2);
  SceneObject& t = scene.objects[1];
  t.kind = ToString(kind);
  t.model = std::move(model);
  t.X_WO = YawPose(-0.05, 0.02, 0.0, yaw);
  return scene;
}

SceneObject BoxObstacle(const std::string& name, const Vec3& size, const Vec3& base_W) {
  SceneObject o;
  o.name = name;
  o.role = Role::Obstacle;
  o.kind = "box";
  o.model = ObjectFromMesh(MakeBox(size));
  o.X_WO = MakePose(base_W);
  return o;
}

// Walls on four sides of the target and a lid on top, 1 cm away from its bounding box.
void Enclose(Scene* scene) {
  const SceneObject& t = scene->Target();
  const Eigen::AlignedBox3d b = t.model.mesh.Transformed(t.X_WO).Bounds();
  const double gap = 0.01, wall = 0.02, h = b.max().z() + 0.03;
  const Vec3 c = b.center();
  const Vec3 half = 0.5 * b.sizes() + Vec3(gap, gap, 0);
  const double span_x = 2 * (half.x() + wall), span_y = 2 * (half.y() + wall);
  std::vector<SceneObject> walls = {
      BoxObstacle("obstacle_0", Vec3(wall, span_y, h), Vec3(c.x() + half.x() + wall / 2, c.y(), 0)),
      BoxObstacle("obstacle_1", Vec3(wall, span_y, h), Vec3(c.x() - half.x() - wall / 2, c.y(), 0)),
      BoxObstacle("obstacle_2", Vec3(span_x, wall, h), Vec3(c.x(), c.y() + half.y() + wall / 2, 0)),
      BoxObstacle("obstacle_3", Vec3(span_x, wall, h), Vec3(c.x(), c.y() - half.y() - wall / 2, 0)),
      BoxObstacle("obstacle_4", Vec3(span_x, span_y, wall), Vec3(c.x(), c.y(), h)),
  };
  for (auto& w : walls) scene->objects.push_back(std::move(w));
}

TEST(GraspOracle, AntipodalGraspsOnEveryGraspableKind) {
  const RobotModel& model = Sawyer();
  const GraspOracleOptions options;
  const double cos_cone = std::cos(options.friction_cone_deg * 3.14159265358979 / 180.0);
  for (ObjectKind kind : GraspableKinds()) {
    for (uint64_t seed = 0; seed < 3; ++seed) {
      SCOPED_TRACE(std::string(ToString(kind)) + " seed " + std::to_string(seed));
      Rng object_rng({seed, 11});
      const Scene scene =
          SceneWithTarget(MakeObject(kind, object_rng), kind, 0.4 * static_cast<double>(seed));
      Rng rng({seed, 12});
      const std::vector<Grasp> grasps = FindAntipodalGrasps(scene, 1, model, options, rng);
      ASSERT_FALSE(grasps.empty());
      const SceneObject& t = scene.Target();
      const Eigen::AlignedBox3d bounds_O = t.model.mesh.Bounds();
      for (size_t i = 0; i < grasps.size(); ++i) {
        const Grasp& g = grasps[i];
        if (i > 0) {
          EXPECT_LE(g.score, grasps[i - 1].score);
        }
        EXPECT_LE(g.width, 0.085);
        EXPECT_LE(g.width, model.max_finger_opening() - 2 * options.clearance + 1e-9);
        const Vec3 axis = (g.p_W_contact[1] - g.p_W_contact[0]).normalized();
        EXPECT_NEAR((g.p_W_contact[1] - g.p_W_contact[0]).norm(), g.width, 1e-9);
        EXPECT_GE(g.n_W_contact[0].dot(-axis), cos_cone - 1e-9);
        EXPECT_GE(g.n_W_contact[1].dot(axis), cos_cone - 1e-9);
        EXPECT_LT(g.n_W_contact[0].dot(g.n_W_contact[1]), 0.0);
        // Tool frame: y along the contact axis, origin at the midpoint, z perpendicular.
        const Mat3 R = g.X_WT.linear();
        EXPECT_NEAR(std::abs(R.col(1).dot(axis)), 1.0, 1e-9);
        EXPECT_NEAR(R.col(2).dot(axis), 0.0, 1e-9);
        EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
        const Vec3 mid = 0.5 * (g.p_W_contact[0] + g.p_W_contact[1]);
        EXPECT_LT((g.X_WT.translation() - mid).norm(), 1e-9);
        EXPECT_TRUE(bounds_O.contains(t.X_WO.inverse() * mid));
        const double back = (g.X_WT.translation() - g.X_WT_pregrasp.translation()).norm();
        EXPECT_TRUE(std::abs(back - options.pregrasp_distance) < 1e-9 ||
                    std::abs(back - options.short_pregrasp_distance) < 1e-9)
            << back;
        EXPECT_NEAR((g.X_WT.inverse() * g.X_WT_pregrasp.translation()).z(), -back, 1e-9);  // back along -z
        std::string hit;
        EXPECT_FALSE(GripperInCollision(scene, model, g.X_WT, g.width + options.open_margin, options, &hit))
            << hit;
        EXPECT_FALSE(
            GripperInCollision(scene, model, g.X_WT_pregrasp, g.width + options.open_margin, options, &hit))
            << hit;
      }
    }
  }
}

TEST(GraspOracle, GripperCheckSeesTheTargetAndTheTable) {
  const RobotModel& model = Sawyer();
  Rng object_rng(3);
  const Scene scene = SceneWithTarget(MakeObject(ObjectKind::Can, object_rng), ObjectKind::Can);
  const Vec3 centre = scene.Target().X_WO * scene.Target().model.mesh.Bounds().center();
  std::string hit;
  Mat3 down = Mat3::Identity();
  down.col(0) = -Vec3::UnitX();
  down.col(2) = -Vec3::UnitZ();
  // From above with closed fingers in the middle of the can: the pads are inside it.
  EXPECT_TRUE(GripperInCollision(scene, model, MakePose(centre, down), 0.0, {}, &hit));
  EXPECT_EQ(hit, "target");
  // Far above everything: free.
  EXPECT_FALSE(GripperInCollision(scene, model, MakePose(centre + Vec3(0, 0, 0.6), down), 0.085, {}));
  // Pointing down into the table next to the can.
  EXPECT_TRUE(GripperInCollision(scene, model, MakePose(Vec3(0.3, 0.3, 0.0), down), 0.085, {}, &hit));
  EXPECT_EQ(hit, "table");
}

TEST(GraspOracle, TooWideForTheStroke) {
  const RobotModel& model = Sawyer();
  {
    // A 12 cm cube: no pair fits the 85 mm stroke.
    const Scene scene = SceneWithTarget(ObjectFromMesh(MakeBox(Vec3(0.12, 0.12, 0.12))), ObjectKind::Box);
    Rng rng(5);
    EXPECT_TRUE(FindAntipodalGrasps(scene, 1, model, {}, rng).empty());
  }
  {
    // 12 x 12 x 6 cm: only across the 6 cm height, never across the wide axes.
    const Scene scene = SceneWithTarget(ObjectFromMesh(MakeBox(Vec3(0.12, 0.12, 0.06))), ObjectKind::Box);
    Rng rng(6);
    for (const Grasp& g : FindAntipodalGrasps(scene, 1, model, {}, rng)) {
      EXPECT_GT(std::abs(g.X_WT.linear().col(1).z()), 0.95);
      EXPECT_NEAR(g.width, 0.06, 1e-6);
    }
  }
}

TEST(GraspOracle, Deterministic) {
  const RobotModel& model = Sawyer();
  const Scene scene = GenerateScene(EnvSpec{.type = 2}, 4);
  Rng a(99), b(99);
  const std::vector<Grasp> ga = FindAntipodalGrasps(scene, scene.target, model, {}, a);
  const std::vector<Grasp> gb = FindAntipodalGrasps(scene, scene.target, model, {}, b);
  ASSERT_EQ(ga.size(), gb.size());
  for (size_t i = 0; i < ga.size(); ++i) {
    EXPECT_TRUE(ga[i].X_WT.matrix() == gb[i].X_WT.matrix());
    EXPECT_EQ(ga[i].width, gb[i].width);
  }
  const OracleResult ra = ValidateScene(scene, model), rb = ValidateScene(scene, model);
  EXPECT_EQ(ra.feasible, rb.feasible);
  EXPECT_EQ(ra.reason, rb.reason);
  EXPECT_TRUE(ra.grasp_plan.q_grasp.isApprox(rb.grasp_plan.q_grasp) || ra.grasp_plan.q_grasp.size() == 0);
}

TEST(GraspOracle, InvalidInput) {
  const Scene scene = GenerateScene(EnvSpec{.type = 1}, 0);
  Rng rng(1);
  EXPECT_THROW(FindAntipodalGrasps(scene, 7, Sawyer(), {}, rng), InputError);
  GraspOracleOptions bad;
  bad.num_samples = 0;
  bad.num_directed_samples = 0;
  EXPECT_THROW(FindAntipodalGrasps(scene, 1, Sawyer(), bad, rng), InputError);
}

void ExpectMostFeasible(Task task) {
  const RobotModel& model = Sawyer();
  int feasible = 0;
  for (uint64_t seed = 0; seed < 10; ++seed) {
    const Scene scene = GenerateScene(EnvSpec{.type = 1, .task = task}, seed);
    const OracleResult r = ValidateScene(scene, model);
    if (r.feasible) {
      ++feasible;
      EXPECT_TRUE(r.reason.empty());
      RobotData data(model);
      if (task == Task::Grasp) {
        ForwardKinematics(model, &data, r.grasp_plan.q_grasp);
        EXPECT_LT((ToolPose(model, data).translation() - r.grasp_plan.grasp.X_WT.translation()).norm(), 1e-3);
        ForwardKinematics(model, &data, r.grasp_plan.q_lift);
        EXPECT_LT((ToolPose(model, data).translation() - r.grasp_plan.X_WT_lift.translation()).norm(), 1e-3);
        EXPECT_EQ(r.grasp_plan.lift, LiftKind::Up);  // nothing above an open table's target
        EXPECT_NEAR(ToolPose(model, data).translation().z() - r.grasp_plan.grasp.X_WT.translation().z(), 0.10,
                    1e-3);
      } else {
        ForwardKinematics(model, &data, r.place_plan.q);
        EXPECT_LT((ToolPose(model, data).translation() - r.place_plan.X_WT.translation()).norm(), 1e-3);
        const SceneObject& c = scene.Target();
        const double rim_W = (c.X_WO * Vec3(0, 0, c.model.opening->rim_height)).z();
        EXPECT_GE(r.place_plan.X_WH.translation().z() - rim_W, 0.03 - 1e-9);
        EXPECT_LE(r.place_plan.X_WH.translation().z() - rim_W, 0.05 + 1e-9);
        EXPECT_LT(ToolPose(model, data).linear().col(2).z(), -0.99);  // approach from above
      }
    } else {
      EXPECT_FALSE(r.reason.empty());
      std::printf("env 1 %s seed %d infeasible: %s\n", ToString(task), static_cast<int>(seed),
                  r.reason.c_str());
    }
  }
  EXPECT_GE(feasible, 8);
}

TEST(GraspOracle, Env1GraspScenesAreFeasible) {
  ExpectMostFeasible(Task::Grasp);
}
TEST(GraspOracle, Env1PlaceScenesAreFeasible) {
  ExpectMostFeasible(Task::Place);
}

TEST(GraspOracle, EnclosedTargetIsInfeasible) {
  const RobotModel& model = Sawyer();
  for (Task task : {Task::Grasp, Task::Place}) {
    Scene scene = GenerateScene(EnvSpec{.type = 1, .task = task}, 2);
    ASSERT_TRUE(ValidateScene(scene, model).feasible) << ToString(task);
    Enclose(&scene);
    const OracleResult r = ValidateScene(scene, model);
    EXPECT_FALSE(r.feasible) << ToString(task);
    EXPECT_FALSE(r.reason.empty());
    std::printf("enclosed %s: %s\n", ToString(task), r.reason.c_str());
  }
}

// Independent re-check of a feasible grasp plan on the TRUE world, from the public API only: the tool poses
// reached, the pre-grasp configuration free of everything, every configuration on (and between) the approach
// and lift polylines free with the gripper allowed to touch only the target, and the carried target, moved
// rigidly with the tool to the lift pose, clear of every other object.
void ExpectPlanCollisionFree(const Scene& scene, const RobotModel& model, const ArmGraspPlan& p,
                             const ArmOracleOptions& arm = {}) {
  ASSERT_TRUE(p.ok);
  ASSERT_GE(p.approach_path.size(), 2u);
  ASSERT_GE(p.lift_path.size(), 2u);
  EXPECT_TRUE(p.approach_path.front().isApprox(p.q_pregrasp));
  EXPECT_TRUE(p.approach_path.back().isApprox(p.q_grasp));
  EXPECT_TRUE(p.lift_path.front().isApprox(p.q_grasp));
  EXPECT_TRUE(p.lift_path.back().isApprox(p.q_lift));
  RobotData data(model);
  const auto expect_at = [&](const Eigen::VectorXd& q, const Isometry3& X_WT, const char* what) {
    ForwardKinematics(model, &data, q);
    const Isometry3 X = ToolPose(model, data);
    EXPECT_LT((X.translation() - X_WT.translation()).norm(), 1e-3) << what;
    EXPECT_LT((X.linear() - X_WT.linear()).norm(), 1e-2) << what;
  };
  expect_at(p.q_pregrasp, p.grasp.X_WT_pregrasp, "pregrasp");
  expect_at(p.q_grasp, p.grasp.X_WT, "grasp");
  expect_at(p.q_lift, p.X_WT_lift, "lift");

  const CollisionWorld world = CollisionWorld::FromScene(scene);
  RobotCollider all(model, world);
  CollisionOptions no_target_options;
  no_target_options.ignore_objects = {scene.Target().name};
  RobotCollider no_target(model, world, no_target_options);
  CollisionOptions arm_only_options;  // the links not rigidly attached to the tool, the target included
  arm_only_options.ignore_links = {"right_hand", "gripper_base", "left_finger", "right_finger",
                                   "wrist_camera"};
  arm_only_options.self_collision = false;
  RobotCollider arm_only(model, world, arm_only_options);
  Contact c;
  EXPECT_FALSE(all.InCollision(&data, p.q_pregrasp, &c)) << "pregrasp " << c.link << ":" << c.object;
  for (const auto* path : {&p.approach_path, &p.lift_path}) {
    for (size_t i = 0; i + 1 < path->size(); ++i) {
      for (int k = 0; k <= arm.interpolation_checks + 1; ++k) {
        const double s = static_cast<double>(k) / (arm.interpolation_checks + 1);
        const Eigen::VectorXd q = (1.0 - s) * (*path)[i] + s * (*path)[i + 1];
        EXPECT_FALSE(no_target.InCollision(&data, q, &c)) << c.link << ":" << c.object;
        EXPECT_FALSE(arm_only.InCollision(&data, q, &c)) << c.link << ":" << c.object;
      }
    }
  }
  // The lift: its kind's displacement, the orientation kept.
  const Vec3 d = p.X_WT_lift.translation() - p.grasp.X_WT.translation();
  EXPECT_LT((p.X_WT_lift.linear() - p.grasp.X_WT.linear()).norm(), 1e-9);
  switch (p.lift) {
    case LiftKind::Up:
      EXPECT_LT((d - Vec3(0, 0, arm.lift_height)).norm(), 1e-9);
      break;
    case LiftKind::ShortUp:
      EXPECT_LT(d.head<2>().norm(), 1e-9);
      EXPECT_GE(d.z(), arm.min_lift_height - 1e-9);
      EXPECT_LT(d.z(), arm.lift_height);
      break;
    case LiftKind::Retreat: {
      EXPECT_NEAR(d.z(), arm.min_lift_height, 1e-9);
      EXPECT_NEAR(d.head<2>().norm(), arm.retreat_distance, 1e-9);
      const Vec3 z = p.grasp.X_WT.linear().col(2);
      EXPECT_LT(d.head<2>().dot(z.head<2>()), 0.0);  // backing out
      break;
    }
  }
  SceneObject carried = scene.Target();
  carried.X_WO = p.X_WT_lift * p.grasp.X_WT.inverse() * carried.X_WO;
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    if (static_cast<int>(i) == scene.target) continue;
    EXPECT_GT(ObjectDistance(carried, scene.objects[i]), 0.0)
        << "carried target vs " << scene.objects[i].name;
  }
}

// Targets inside drawers and on shelf boards (env 3-6): most scenes are feasible, and every plan passes the
// independent re-check (whichever lift it uses).
TEST(GraspOracle, StructureScenesAreMostlyFeasibleAndPlansCollisionFree) {
  const RobotModel& model = Sawyer();
  int feasible = 0, scenes = 0;
  for (int env = 3; env <= 6; ++env) {
    for (uint64_t seed = 0; seed < 5; ++seed, ++scenes) {
      SCOPED_TRACE("env " + std::to_string(env) + " seed " + std::to_string(seed));
      const Scene scene = GenerateScene(EnvSpec{.type = env}, seed);
      const OracleResult r = ValidateScene(scene, model);
      if (!r.feasible) {
        EXPECT_FALSE(r.reason.empty());
        EXPECT_EQ(static_cast<int>(r.failures.size()), r.grasps_tried);
        std::printf("env %d seed %d infeasible: %s\n", env, static_cast<int>(seed), r.reason.c_str());
        continue;
      }
      ++feasible;
      EXPECT_TRUE(r.reason.empty());
      ExpectPlanCollisionFree(scene, model, r.grasp_plan);
    }
  }
  EXPECT_GE(feasible, 12) << "of " << scenes;
}

// Without the lift fallbacks only the full straight lift is accepted, and never one that pushes the carried
// target into a drawer top or the next shelf board (tall bottles in low compartments).
TEST(GraspOracle, FullLiftNeverPushesTheTargetIntoABoard) {
  const RobotModel& model = Sawyer();
  ValidateOptions options;
  options.arm.min_lift_height = 0.0;
  options.arm.retreat_distance = 0.0;
  for (int env : {3, 5}) {
    for (uint64_t seed = 10; seed < 20; ++seed) {
      SCOPED_TRACE("env " + std::to_string(env) + " seed " + std::to_string(seed));
      const Scene scene = GenerateScene(EnvSpec{.type = env}, seed);
      const OracleResult r = ValidateScene(scene, model, options);
      if (!r.feasible) continue;
      EXPECT_EQ(r.grasp_plan.lift, LiftKind::Up);
      ExpectPlanCollisionFree(scene, model, r.grasp_plan, options.arm);
    }
  }
}

// A hollow cup: pairs across its whole body (closing over the cavity) exist only with outer_pairs; without,
// the pairs are across its walls.
TEST(GraspOracle, OuterPairsCloseOverTheCavity) {
  const RobotModel& model = Sawyer();
  Rng object_rng(21);
  const Scene scene = SceneWithTarget(MakeObject(ObjectKind::Cup, object_rng), ObjectKind::Cup);
  const Eigen::AlignedBox3d b = scene.Target().model.mesh.Bounds();
  const double diameter = std::min(b.sizes().x(), b.sizes().y());
  for (const bool outer : {true, false}) {
    GraspOracleOptions options;
    options.outer_pairs = outer;
    Rng rng(22);
    int across = 0;
    for (const Grasp& g : FindAntipodalGrasps(scene, 1, model, options, rng))
      across += g.width > 0.5 * diameter;
    if (outer) {
      EXPECT_GT(across, 0);
    } else {
      EXPECT_EQ(across, 0);
    }
  }
}

TEST(GraspOracle, DeterministicInAStructure) {
  const RobotModel& model = Sawyer();
  const Scene scene = GenerateScene(EnvSpec{.type = 4}, 3);
  const OracleResult a = ValidateScene(scene, model), b = ValidateScene(scene, model);
  ASSERT_EQ(a.feasible, b.feasible);
  EXPECT_EQ(a.reason, b.reason);
  EXPECT_EQ(a.failures, b.failures);
  EXPECT_EQ(a.grasps_tried, b.grasps_tried);
  if (a.feasible) {
    EXPECT_TRUE(a.grasp_plan.q_grasp == b.grasp_plan.q_grasp);
    EXPECT_TRUE(a.grasp_plan.q_lift == b.grasp_plan.q_lift);
    EXPECT_EQ(a.grasp_plan.lift, b.grasp_plan.lift);
  }
}

TEST(GraspOracle, PlaceOnANonContainerIsAStatus) {
  const Scene scene = GenerateScene(EnvSpec{.type = 1}, 0);
  Rng rng(2);
  const PlacePlan p = PlacePose(scene, 1, Sawyer(), CollisionWorld::FromScene(scene), {}, {}, rng);
  EXPECT_FALSE(p.ok);
  EXPECT_EQ(p.reason, "not_a_container");
}

}  // namespace
}  // namespace wts
