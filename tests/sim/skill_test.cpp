// Skills, execution and episodes: behaviour on small hand-checked situations.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "geometry/objects.h"
#include "geometry/scene.h"
#include "geometry/shapes.h"
#include "robot/collision.h"
#include "robot/kinematics.h"
#include "robot/robot_source.h"
#include "robot/viewing.h"
#include "sim/episode.h"
#include "sim/execution.h"
#include "sim/skill.h"

namespace wts {
namespace {

RobotModel Sawyer() {
  return LoadRobot(RobotSource{});  // the shipped Sawyer at RobotBasePose()
}

std::vector<Eigen::Vector3f> TargetVertices(const Scene& scene) {
  std::vector<Eigen::Vector3f> out;
  const SceneObject& t = scene.objects[1];
  for (int i = 0; i < t.model.mesh.V.cols(); ++i)
    out.push_back((t.X_WO * Vec3(t.model.mesh.V.col(i))).cast<float>());
  return out;
}

// A thin horizontal bar obstacle centred at p, long axis normal to `line` and horizontal.
SceneObject Bar(const Vec3& p, const Vec3& line, double thickness) {
  SceneObject bar;
  bar.name = "bar";
  bar.role = Role::Obstacle;
  bar.kind = "box";
  bar.model = ObjectFromMesh(MakeBox(Vec3(0.30, thickness, thickness)));
  Vec3 x = line.cross(Vec3::UnitZ());
  if (x.norm() < 1e-6) x = Vec3::UnitX();
  x.normalize();
  Mat3 R;
  R.col(0) = x;
  R.col(2) = Vec3::UnitZ();
  R.col(1) = R.col(2).cross(x);
  bar.X_WO.linear() = R;
  bar.X_WO.translation() = p;
  return bar;
}

// A box of `size` (m) centred at p_W.
SceneObject BoxObject(const std::string& name, Role role, const Vec3& size, const Vec3& p_W = Vec3::Zero()) {
  SceneObject box;
  box.name = name;
  box.role = role;
  box.kind = "box";
  box.model = ObjectFromMesh(MakeBox(size));
  box.X_WO = MakePose(p_W);
  return box;
}

// Open-table grasp scene and start configurations facing the target (true world, true target points).
struct GraspSetup {
  RobotModel model = Sawyer();
  Scene scene;
  std::vector<Eigen::VectorXd> starts;
  explicit GraspSetup(uint64_t seed) {
    scene = GenerateScene(EnvSpec{.type = 1, .task = Task::Grasp}, seed);
    const CollisionWorld world = CollisionWorld::FromScene(scene);
    RobotCollider collider(model, world);
    Rng rng({seed, 77});
    starts = SampleViewingConfigurations(model, collider, TargetVertices(scene), 6, rng);
  }
};

TEST(GraspSkill, SucceedsFacingTheTargetAndCollidesWithABarAcrossItsApproach) {
  // Find a (seed, start) from which the skill succeeds on the open table...
  for (uint64_t seed = 0; seed < 6; ++seed) {
    GraspSetup s(seed);
    const TrueWorld world(s.scene);
    Executor executor(s.model, world, Task::Grasp, nullptr);
    const auto skill = MakeScriptedGraspSkill();
    for (const Eigen::VectorXd& q : s.starts) {
      const StageResult run = executor.RunSkill(*skill, q, 1);
      if (!run.ok) continue;
      EXPECT_EQ(run.reason, "success");
      EXPECT_GT(run.steps, 3);
      // ...then put a 1.5 cm bar across the line from the tool to the target, halfway: same skill, same
      // start.
      RobotData data(s.model);
      ForwardKinematics(s.model, &data, q);
      const Vec3 tcp = ToolPose(s.model, data).translation();
      const Vec3 target = s.scene.objects[1].X_WO * s.scene.objects[1].model.mesh.Bounds().center();
      Scene blocked = s.scene;
      blocked.objects.push_back(Bar(0.5 * (tcp + target), target - tcp, 0.015));
      const TrueWorld blocked_world(blocked);
      Executor blocked_executor(s.model, blocked_world, Task::Grasp, nullptr);
      if (!blocked_executor.Free(q, false)) continue;  // the bar touches the start pose itself: try another
      const StageResult hit = blocked_executor.RunSkill(*skill, q, 1);
      EXPECT_FALSE(hit.ok);
      EXPECT_EQ(hit.reason.rfind("skill_collision:", 0), 0u) << hit.reason;
      EXPECT_NE(hit.reason.find(":bar"), std::string::npos) << hit.reason;
      return;
    }
  }
  FAIL() << "no start on the open table from which the grasp skill succeeds (6 scenes x 6 starts)";
}

// The robot's gripper, where its description gives one, is the judges' and the skill's: the Panda's Franka
// Hand (robot/models/panda.yaml), the Sawyer's 2F-85 (the options' defaults, its description gives none).
TEST(GraspSkill, TheGripperIsTheRobotsDescriptions) {
  const ExecutionOptions defaults;
  const ExecutionOptions sawyer = WithRobotGripper(RobotModel::Shipped("sawyer"), defaults);
  EXPECT_EQ(sawyer.gripper.max_opening, defaults.gripper.max_opening);
  EXPECT_EQ(sawyer.gripper.pad_height, defaults.gripper.pad_height);
  const RobotModel panda = RobotModel::Shipped("panda");
  const ExecutionOptions hand = WithRobotGripper(panda, defaults);
  EXPECT_EQ(hand.gripper.max_opening, 0.08);
  EXPECT_EQ(hand.gripper.pad_length, 0.021);
  EXPECT_EQ(hand.gripper.pad_thickness, 0.009);
  EXPECT_EQ(hand.gripper.pad_height, 0.027);
  EXPECT_LE(*panda.gripper().max_opening, panda.max_finger_opening() + 1e-12)
      << "the URDF's fingers open as far";
  const ScriptedSkillOptions skill_defaults;
  const ScriptedSkillOptions sawyer_skill = WithRobotGripper(RobotModel::Shipped("sawyer"), skill_defaults);
  EXPECT_EQ(sawyer_skill.max_opening, skill_defaults.max_opening);
  EXPECT_EQ(sawyer_skill.palm_offset, skill_defaults.palm_offset);
  EXPECT_FALSE(sawyer_skill.gripper_points_T.empty()) << "the body's corners from the collision shapes";
  const ScriptedSkillOptions hand_skill = WithRobotGripper(panda, skill_defaults);
  EXPECT_EQ(hand_skill.max_opening, 0.08);
  EXPECT_EQ(hand_skill.palm_offset, *panda.gripper().palm_offset);
}

// With its own gripper the Panda grasps on the open table from some drawn start (as the Sawyer above).
TEST(GraspSkill, ThePandaGraspsOnTheOpenTable) {
  RobotModel panda = RobotModel::Shipped("panda");
  panda.X_WB = RobotBasePose();
  EpisodeOptions options = DefaultEpisodeOptions(1, Task::Grasp);
  int successes = 0, runs = 0;
  for (uint64_t seed = 0; seed < 4 && successes == 0; ++seed) {
    const Scene scene = GenerateScene(EnvSpec{.type = 1, .task = Task::Grasp}, seed);
    const CollisionWorld cworld = CollisionWorld::FromScene(scene);
    RobotCollider collider(panda, cworld);
    Rng rng({seed, 77});
    const TrueWorld world(scene);
    Executor executor(panda, world, Task::Grasp, nullptr, options.execution);
    for (const Eigen::VectorXd& q :
         SampleViewingConfigurations(panda, collider, TargetVertices(scene), 4, rng)) {
      const auto skill = MakeScriptedSkill(panda, options, HeldObject{});
      const StageResult run = executor.RunSkill(*skill, q, 1);
      ++runs;
      successes += run.ok;
    }
  }
  EXPECT_GT(successes, 0) << "no success in " << runs << " runs";
}

TEST(Executor, MotionCheckCatchesABoardThinnerThanTheResolutionStep) {
  // Two free configurations whose straight motion sweeps the hand through a 5 mm board between them.
  const RobotModel model = Sawyer();
  Scene scene = GenerateScene(EnvSpec{.type = 1, .task = Task::Grasp}, 3);
  Eigen::VectorXd a = model.Home(), b = model.Home();
  a[0] -= 0.4;
  b[0] += 0.4;
  RobotData data(model);
  ForwardKinematics(model, &data, model.Home());
  // The gripper body's centre (the tool centre point itself lies in the gap between the open fingers).
  const Vec3 hand = data.X_WL[model.LinkIndex("gripper_base")] * Vec3(0, 0, 0.0435);
  SceneObject board;
  board.name = "board";
  board.role = Role::Obstacle;
  board.kind = "box";
  board.model = ObjectFromMesh(MakeBox(Vec3(0.005, 0.02, 0.02)));  // 5 mm thin, 2 cm square
  // Put it on the hand's arc at home, normal to the motion (the arc about the base z axis).
  const Vec3 radial = (hand - model.X_WB.translation()).normalized();
  Mat3 R;
  R.col(0) = Vec3::UnitZ().cross(radial).normalized();  // thin axis along the motion
  R.col(2) = Vec3::UnitZ();
  R.col(1) = R.col(2).cross(R.col(0));
  board.X_WO.linear() = R;
  board.X_WO.translation() = hand;
  scene.objects.push_back(board);
  const TrueWorld world(scene);
  Executor executor(model, world, Task::Grasp, nullptr);
  ASSERT_TRUE(executor.Free(a, false));
  ASSERT_TRUE(executor.Free(b, false));
  Contact contact;
  EXPECT_FALSE(executor.MotionFree(a, b, false, &contact));
  EXPECT_EQ(contact.object, "board");
  // A coarse check (one step for the whole motion) steps straight over it: the subdivision is what finds it.
  ExecutionOptions coarse;
  coarse.check_resolution = 10.0;
  Executor coarse_executor(model, world, Task::Grasp, nullptr, coarse);
  EXPECT_TRUE(coarse_executor.MotionFree(a, b, false));
  // The subdivision bound: every lever arm is positive and they shrink towards the wrist.
  const Eigen::VectorXd& lever = executor.lever_arms();
  ASSERT_EQ(lever.size(), model.nq());
  for (int i = 0; i + 1 < lever.size(); ++i) EXPECT_GE(lever[i], lever[i + 1]);
  EXPECT_GT(lever[lever.size() - 1], 0.1);
}

TEST(Executor, PathIntoTheTableIsAPathCollisionNamingIt) {
  const RobotModel model = Sawyer();
  const Scene scene = GenerateScene(EnvSpec{.type = 1, .task = Task::Grasp}, 2);
  const TrueWorld world(scene);
  Executor executor(model, world, Task::Grasp, nullptr);
  ASSERT_TRUE(executor.Free(model.Home(), false));
  // The shoulder swung down until the arm is in the table (or the robot in itself): the path must stop there.
  Eigen::VectorXd down = model.Home();
  Contact at_goal;
  for (double delta : {1.2, -1.2, 1.6, -1.6}) {
    down = model.Home();
    down[1] = std::clamp(down[1] + delta, model.lower()[1], model.upper()[1]);
    if (!executor.Free(down, false, &at_goal)) break;
  }
  ASSERT_FALSE(executor.Free(down, false));
  const StageResult r = executor.ExecutePath({model.Home(), down});
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(r.reason.rfind("path_collision:", 0) == 0 || r.reason.rfind("self_collision:", 0) == 0)
      << r.reason;
  EXPECT_NE(r.reason.find(":" + r.contact.object), std::string::npos) << r.reason;
  EXPECT_THROW(executor.ExecutePath({}), InputError);
  EXPECT_THROW(executor.RunSkill(*MakeScriptedGraspSkill(), Eigen::VectorXd::Zero(3), 0), InputError);
}

TEST(PlaceSkill, ReleasesInsideAnOpenTableContainerFromSomeStart) {
  const RobotModel base = Sawyer();
  const HeldObject held = DefaultHeld();
  RobotModel model = base;
  model.SetFingerOpening(held.width);
  ScriptedSkillOptions options;
  options.held_bounds_T = HeldBoundsT(held);
  const auto skill = MakeScriptedPlaceSkill(options);
  int successes = 0, runs = 0;
  for (uint64_t seed = 0; seed < 3; ++seed) {
    const Scene scene = GenerateScene(EnvSpec{.type = 1, .task = Task::Place}, seed);
    const TrueWorld world(scene);
    RobotCollider collider(model, world.collision());
    Rng rng({seed, 78});
    Executor executor(model, world, Task::Place, &held);
    for (const auto& q : SampleViewingConfigurations(model, collider, TargetVertices(scene), 3, rng)) {
      const StageResult r = executor.RunSkill(*skill, q, seed);
      ++runs;
      successes += r.ok;
      if (r.ok) {
        EXPECT_EQ(r.reason, "success");
      }
    }
  }
  EXPECT_GE(successes, 1) << runs << " runs";
  ScriptedSkillOptions no_held;
  EXPECT_THROW(MakeScriptedPlaceSkill(no_held), InputError);
}

// The place skill on its own, its twist integrated on a free tool (no arm): a container rim (a ring of
// points) seen from above is released into straight down; seen from the side, along the starting view
// direction, clamped to min_release_elevation. Either way the held box's lowest corner ends drop_height over
// the rim, its centre over the rim's centre.
Isometry3 RunPlaceOnAFreeTool(const ScriptedSkillOptions& options, const Vec3& start, const Vec3& rim_centre,
                              double rim_z, int* steps) {
  std::vector<Eigen::Vector3f> ring;
  for (int k = 0; k < 90; ++k)
    for (double dz : {0.0, -0.01}) {
      const double phi = k * 2.0 * std::numbers::pi / 90;
      const Vec3 p(rim_centre.x() + 0.08 * std::cos(phi), rim_centre.y() + 0.08 * std::sin(phi), rim_z + dz);
      ring.push_back(p.cast<float>());
    }
  const auto skill = MakeScriptedPlaceSkill(options);
  skill->Reset();
  Isometry3 X_WT = Isometry3::Identity();
  const Vec3 z = (rim_centre - start).normalized();  // the tool (and camera) look at the container
  Vec3 x = z.cross(Vec3::UnitZ()).normalized();
  X_WT.linear() << x, z.cross(x), z;
  X_WT.translation() = start;
  const double dt = 1.0 / 30.0;
  for (*steps = 0; *steps < 600; ++*steps) {
    SkillObservation obs;
    obs.target_points_W = &ring;
    obs.X_WT = X_WT;
    obs.X_WC = X_WT;
    obs.time = *steps * dt;
    const SkillAction a = skill->Act(obs);
    EXPECT_FALSE(a.give_up) << a.reason;
    if (a.gripper == GripperCommand::Open || a.give_up) break;
    X_WT.translation() += dt * a.twist_W.head<3>();
    const Vec3 w = dt * a.twist_W.tail<3>();
    if (w.norm() > 0)
      X_WT.linear() = (Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * X_WT.linear()).eval();
  }
  return X_WT;
}

TEST(PlaceSkill, ReleaseApproachFollowsTheStartingViewClampedAndDropsOverTheRim) {
  ScriptedSkillOptions options;
  options.held_bounds_T = HeldBoundsT(DefaultHeld());
  options.freeze_distance = 0.0;  // the synthetic rim stays visible all the way
  const Vec3 rim_centre(0.7, 0.1, 0.06);
  const double rim_z = 0.10;
  auto check_drop = [&](const Isometry3& X_WT) {
    double lowest = 1e9;
    for (int k = 0; k < 8; ++k)
      lowest = std::min(
          lowest, (X_WT * options.held_bounds_T.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k))).z());
    EXPECT_NEAR(lowest, rim_z + options.drop_height, 0.015);
    const Vec3 c = X_WT * options.held_bounds_T.center();
    EXPECT_LT((c - rim_centre).head<2>().norm(), 0.015);
  };
  int steps = 0;
  // From straight above: the tool ends pointing down.
  const Isometry3 above =
      RunPlaceOnAFreeTool(options, rim_centre + Vec3(0.01, 0, 0.45), rim_centre, rim_z, &steps);
  EXPECT_LT(steps, 600);
  EXPECT_GT(-above.linear().col(2).z(), std::cos(0.1));
  check_drop(above);
  // From the side, 15 degrees above the container: the approach is tilted, clamped at 35 degrees.
  const Vec3 side = rim_centre + Vec3(-0.4 * std::cos(0.26), 0.0, 0.4 * std::sin(0.26));
  const Isometry3 tilted = RunPlaceOnAFreeTool(options, side, rim_centre, rim_z, &steps);
  EXPECT_LT(steps, 600);
  const Vec3 z = tilted.linear().col(2);
  EXPECT_NEAR(std::atan2(-z.z(), z.head<2>().norm()), options.min_release_elevation, 0.06);
  EXPECT_GT(z.x(), 0.5);  // still pointing away from where it started, toward the container
  check_drop(tilted);
}

// A plan that fails says why in the episode's line: here the method's start is past a joint limit.
TEST(Episode, FailedPlanCarriesThePlannersReason) {
  const RobotModel model = Sawyer();
  const StartSelector past_limit = [](const MethodInput& in) {
    StartChoice c;
    c.ok = true;
    c.q = in.q_home;
    c.q[0] = in.model.upper()[0] + 0.5;
    return c;
  };
  const EpisodeResult r =
      RunEpisode("past_limit", past_limit, model, DefaultEpisodeOptions(1, Task::Grasp), 5, 0);
  EXPECT_EQ(r.reason, "plan_failed:invalid_goal");
  EXPECT_NE(r.plan_detail.find("goal"), std::string::npos) << r.plan_detail;
  EXPECT_NE(r.ToJson().find("\"plan_detail\":\"goal"), std::string::npos) << r.ToJson();
  const StartSelector at_home = [](const MethodInput& in) {
    StartChoice c;
    c.ok = true;
    c.q = in.q_home;
    return c;
  };
  const EpisodeResult planned =
      RunEpisode("at_home", at_home, model, DefaultEpisodeOptions(1, Task::Grasp), 5, 0);
  EXPECT_NE(planned.reason.rfind("plan_failed", 0), 0u) << planned.reason;  // home -> home plans
  EXPECT_TRUE(planned.plan_detail.empty()) << planned.plan_detail;
  EXPECT_EQ(planned.ToJson().find("plan_detail"), std::string::npos);
}

// The planner's robot for place carries the held object's box on the tool: it collides with a block just
// below the fingers that the bare task robot misses, never with its own gripper; for grasp it is the task
// robot.
TEST(Episode, PlanningModelCarriesTheHeldObjectForPlace) {
  const RobotModel model = Sawyer();
  const HeldObject held = DefaultHeld();
  const RobotModel grasp = PlanningModel(model, Task::Grasp, held);
  const RobotModel place = PlanningModel(model, Task::Place, held);
  const int tool = model.tool_link();
  EXPECT_EQ(grasp.links()[tool].shapes.size(), model.links()[tool].shapes.size());
  ASSERT_EQ(place.links()[tool].shapes.size(), model.links()[tool].shapes.size() + 1);
  const LinkShape& box = place.links()[tool].shapes.back();
  EXPECT_EQ(box.type, ShapeType::Box);
  const Eigen::AlignedBox3d bounds = HeldBoundsT(held);
  EXPECT_TRUE(box.size.isApprox(bounds.sizes()));
  for (int g : model.gripper_links()) {
    if (g == tool) continue;
    const std::pair<int, int> pair(std::min(g, tool), std::max(g, tool));
    EXPECT_TRUE(
        std::binary_search(place.allowed_collisions().begin(), place.allowed_collisions().end(), pair))
        << model.links()[g].name;
  }

  // At home: no self-collision (the box rests against the gripper only).
  const CollisionWorld empty = CollisionWorld::FromScene(Scene{});
  RobotCollider self(place, empty);
  RobotData data(place);
  Contact contact;
  EXPECT_FALSE(self.InCollision(&data, place.Home(), &contact)) << contact.link << " " << contact.object;

  // A 2 cm cube at the held box's far end (in the tool frame), placed in the world at home.
  RobotData home(model);
  ForwardKinematics(model, &home, model.Home());
  // The centre of the box face farthest from the tool origin, pushed 5 mm out: the cube overlaps the box
  // there.
  int k = 0;
  bounds.center().cwiseAbs().maxCoeff(&k);
  Vec3 far_T = bounds.center();
  far_T[k] = bounds.center()[k] > 0 ? bounds.max()[k] + 0.005 : bounds.min()[k] - 0.005;
  Scene scene;
  scene.objects.push_back(BoxObject("cube", Role::Obstacle, Vec3(0.02, 0.02, 0.02), home.X_WL[tool] * far_T));
  const CollisionWorld world = CollisionWorld::FromScene(scene);
  CollisionOptions no_self;
  no_self.self_collision = false;
  const RobotModel closed = TaskModel(model, Task::Place, held);  // fingers closed, nothing attached
  RobotCollider bare(closed, world, no_self), carrying(place, world, no_self);
  RobotData d1(model), d2(place);
  EXPECT_FALSE(bare.InCollision(&d1, model.Home()));
  ASSERT_TRUE(carrying.InCollision(&d2, place.Home(), &contact));
  EXPECT_EQ(contact.link, model.links()[tool].name);
  EXPECT_EQ(contact.object, "cube");
}

// Evaluation scenes keep home_clearance between the parked robot and everything: a block backed off 2 cm
// from touching the arm at home is clear just below its measured gap and not just above it, nor at 3 cm.
TEST(Episode, HomeClearanceMeasuresTheGapToTheParkedArm) {
  const RobotModel model = Sawyer();
  RobotData home(model);
  ForwardKinematics(model, &home, model.Home());
  Scene scene;
  scene.objects.push_back(BoxObject("block", Role::Structure, Vec3(0.05, 0.05, 0.05)));
  // Slide the block along +x from far away until it first touches the robot (to 1 mm), then back it off 2 cm.
  const Vec3 start = home.X_WL[model.LinkIndex("right_l4")].translation() + Vec3(0.5, 0, 0);
  double lo = 0.0, hi = 0.5;  // hi: in collision, lo: free (distance moved toward the robot)
  auto at = [&](double s) {
    Scene moved = scene;
    moved.objects[0].X_WO = MakePose(start - Vec3(s, 0, 0));
    return moved;
  };
  ASSERT_TRUE(HomeIsClear(model, at(lo), 0.0));
  ASSERT_FALSE(HomeIsClear(model, at(hi), 0.0));
  while (hi - lo > 1e-3) {
    const double mid = 0.5 * (lo + hi);
    (HomeIsClear(model, at(mid), 0.0) ? lo : hi) = mid;
  }
  const Scene near = at(lo - 0.02);
  const CollisionWorld world = CollisionWorld::FromScene(near);
  CollisionOptions no_self;
  no_self.self_collision = false;
  RobotCollider collider(model, world, no_self);
  const double gap = collider.MinDistance(home);  // at most 2 cm (less where the touching faces are slanted)
  ASSERT_GT(gap, 0.008);
  ASSERT_LE(gap, 0.0201);
  EXPECT_TRUE(HomeIsClear(model, near, gap - 0.003));
  EXPECT_FALSE(HomeIsClear(model, near, gap + 0.003));
  EXPECT_FALSE(HomeIsClear(model, near, EpisodeOptions{}.home_clearance));
  EpisodeOptions options = DefaultEpisodeOptions(5, Task::Grasp);
  std::string why;
  options.home_clearance = std::nan("");
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("home_clearance"), std::string::npos) << why;
}

// The parked robot is known free space: an unseen region (segment 0) it reaches into is cut back from the
// robot's side until the robot is clear of it by the margin, its far face kept; other cuboids are kept as
// they are, and so is a region the robot does not touch.
TEST(Episode, UnseenRegionsAreCutBackFromTheParkedRobot) {
  const RobotModel model = Sawyer();
  RobotData home(model);
  ForwardKinematics(model, &home, model.Home());
  const Vec3 l5 = home.X_WL[model.LinkIndex("right_l5")].translation();
  auto box = [](const Vec3& centre, const Vec3& half, int segment) {
    Cuboid c;
    c.X_WB = MakePose(centre);
    c.half_extents = half;
    c.label = Role::Structure;
    c.segment = segment;
    return c;
  };
  // A region 40 cm deep (along x, away from the base) whose near face lies 10 cm behind the wrist link.
  const Cuboid region = box(l5 + Vec3(0.1, 0, 0), Vec3(0.2, 0.3, 0.3), 0);
  const Cuboid board = box(l5 + Vec3(0.1, 0, 0), Vec3(0.2, 0.3, 0.3), 7);
  const Cuboid far = box(l5 + Vec3(0.6, 0, 0), Vec3(0.1, 0.1, 0.1), 0);
  std::vector<Cuboid> cuboids = {board, region, far};
  const double margin = 0.01;
  EXPECT_EQ(ClearUnseenAroundRobot(model, model.Home(), margin, &cuboids), 1);
  ASSERT_EQ(cuboids.size(), 3u);
  EXPECT_TRUE(cuboids[0].X_WB.isApprox(board.X_WB) && cuboids[0].half_extents == board.half_extents);
  EXPECT_TRUE(cuboids[2].X_WB.isApprox(far.X_WB) && cuboids[2].half_extents == far.half_extents);
  const Cuboid& cut = cuboids[1];
  const double far_face = region.X_WB.translation().x() + region.half_extents.x();
  EXPECT_NEAR(cut.X_WB.translation().x() + cut.half_extents.x(), far_face, 1e-9);
  EXPECT_LT(cut.half_extents.x(), region.half_extents.x() - 0.05);  // the near face moved past the wrist
  EXPECT_EQ(cut.half_extents.y(), region.half_extents.y());
  CollisionOptions options;
  options.self_collision = false;
  options.margin = margin;
  const CollisionWorld before = CollisionWorld::FromObservation({region}, nullptr);
  const CollisionWorld after = CollisionWorld::FromObservation({cut}, nullptr);
  RobotCollider b(model, before, options), a(model, after, options);
  EXPECT_TRUE(b.InCollision(home));
  EXPECT_FALSE(a.InCollision(home));
  // ... and no more than needed: one step (1 cm) back towards the robot, it is within margin + 1 cm again.
  Cuboid grown = cut;
  grown.half_extents.x() += 0.005;
  grown.X_WB.translation().x() -= 0.005;
  const CollisionWorld again = CollisionWorld::FromObservation({grown}, nullptr);
  options.margin = margin + 0.01;
  RobotCollider g(model, again, options), c(model, after, options);
  EXPECT_TRUE(g.InCollision(home));
  EXPECT_FALSE(c.InCollision(home));
  // A region the robot stands inside all the way to its far face is dropped.
  std::vector<Cuboid> around = {box(l5, Vec3(0.01, 0.3, 0.3), 0)};
  EXPECT_EQ(ClearUnseenAroundRobot(model, model.Home(), margin, &around), 1);
  EXPECT_TRUE(around.empty());
}

CollectOptions GraspCollectOptions(int env, int configs_per_scene, double extra_negative_fraction) {
  CollectOptions options;
  options.episode = DefaultEpisodeOptions(env, Task::Grasp);
  options.configs_per_scene = configs_per_scene;
  options.extra_negative_fraction = extra_negative_fraction;
  return options;
}

TEST(Collect, SceneRecordHasLabelledStartsAndFacingAwayNegatives) {
  const RobotModel model = Sawyer();
  const CollectOptions options = GraspCollectOptions(1, 4, 0.5);
  const SceneRecord r = CollectScene(model, options, 3, 0);
  std::string why;
  EXPECT_TRUE(IsValidRecord(r, model.nq(), 0, &why)) << why;
  EXPECT_FALSE(r.target_points.empty());
  EXPECT_TRUE(r.obstacle_points.empty());  // env 1: nothing but the target on the table
  int away = 0;
  for (const Sample& s : r.samples) {
    if (s.reason == "facing_away") {
      ++away;
      EXPECT_EQ(s.label, 0);
    }
    if (s.label == 1) {
      EXPECT_EQ(s.reason, "");
    }
  }
  EXPECT_EQ(away, 2);
  EXPECT_EQ(static_cast<int>(r.samples.size()), 6);
  EXPECT_EQ(Fingerprint(r), Fingerprint(CollectScene(model, options, 3, 0)));
}

// --skill-noise-salt: the same scenes, clouds and starts, other wrist noise for the skill. Over two cluttered
// scenes (20 rollouts) some outcome changes with it; salt 0 is the datasets' collection exactly.
TEST(Collect, SkillNoiseSaltChangesOnlyTheSkillsWristNoise) {
  const RobotModel model = Sawyer();
  const CollectOptions options = GraspCollectOptions(2, 10, 0.0);
  CollectOptions salted = options;
  salted.skill_noise_salt = 7;
  int changed = 0;
  for (int scene = 0; scene < 2; ++scene) {
    const SceneRecord a = CollectScene(model, options, 5, scene), b = CollectScene(model, salted, 5, scene);
    ASSERT_EQ(a.samples.size(), b.samples.size());
    EXPECT_EQ(a.target_points, b.target_points);
    EXPECT_EQ(a.obstacle_points, b.obstacle_points);
    for (size_t i = 0; i < a.samples.size(); ++i) {
      EXPECT_EQ(a.samples[i].q, b.samples[i].q);
      changed += a.samples[i].reason != b.samples[i].reason;
    }
  }
  EXPECT_GT(changed, 0);
  EXPECT_EQ(CollectSettingsJson(options, 5, 2).find("salt"), std::string::npos);
  EXPECT_NE(CollectSettingsJson(salted, 5, 2).find("\"skill_noise_salt\":7"), std::string::npos);
}

}  // namespace
}  // namespace wts
