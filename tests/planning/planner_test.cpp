// PlanPath and TimeParameterize on the shipped Sawyer in hand-made perceived worlds (cuboids only).
// Every solved path is re-checked here with an independent collider (no margin) at a finer resolution
// than the planner's.
#include <cmath>
#include <limits>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <ompl/util/RandomNumbers.h>

#include "core/error.h"
#include "geometry/scene.h"
#include "planning/planner.h"
#include "robot/collision.h"
#include "robot/kinematics.h"
#include "robot/robot_source.h"

namespace wts {
namespace {

RobotModel Sawyer() {
  return LoadRobot(RobotSource{});  // the shipped Sawyer at RobotBasePose()
}

// An obstacle cuboid (named "obstacle_<segment>" in the perceived world).
Cuboid Box(const Isometry3& X_WB, const Vec3& half_extents, int segment) {
  Cuboid c;
  c.X_WB = X_WB;
  c.half_extents = half_extents;
  c.label = Role::Obstacle;
  c.segment = segment;
  return c;
}
Isometry3 At(const Vec3& p_W) {
  Isometry3 X = Isometry3::Identity();
  X.translation() = p_W;
  return X;
}

Eigen::VectorXd WithJoint(Eigen::VectorXd q, int joint, double value) {
  q[joint] = value;
  return q;
}

double Length(const std::vector<Eigen::VectorXd>& path) {
  double length = 0;
  for (size_t i = 1; i < path.size(); ++i) length += (path[i] - path[i - 1]).norm();
  return length;
}

// Independent check: every waypoint and every segment at `step` rad per joint, with its own collider.
// Returns an empty string when valid.
std::string CheckPath(const RobotModel& model, const CollisionWorld& world,
                      const std::vector<Eigen::VectorXd>& path, double step = 0.005) {
  RobotCollider collider(model, world, CollisionOptions{});  // margin 0
  RobotData data(model);
  Contact contact;
  for (size_t i = 0; i < path.size(); ++i) {
    if (!model.WithinLimits(path[i], 1e-12)) return "waypoint " + std::to_string(i) + " outside the limits";
    const int n =
        i == 0
            ? 1
            : std::max(1, static_cast<int>(std::ceil((path[i] - path[i - 1]).cwiseAbs().maxCoeff() / step)));
    for (int k = 1; k <= n; ++k) {
      const Eigen::VectorXd q =
          i == 0 ? path[0] : Eigen::VectorXd(path[i - 1] + (path[i] - path[i - 1]) * (double(k) / n));
      if (collider.InCollision(&data, q, &contact))
        return "segment " + std::to_string(i) + " step " + std::to_string(k) + ": " + contact.link +
               " with " + contact.object;
    }
  }
  return "";
}

bool Collides(const RobotModel& model, const CollisionWorld& world, const Eigen::VectorXd& q, double margin) {
  CollisionOptions options;
  options.margin = margin;
  RobotCollider collider(model, world, options);
  RobotData data(model);
  return collider.InCollision(&data, q);
}

// Start and goal swing the arm about j0 from one side to the other; a wall stands where the tool passes at
// j0 = 0 (radial in the base frame, so it blocks the straight joint-space segment).
struct WallProblem {
  CollisionWorld world;
  Eigen::VectorXd from, to;
};
WallProblem MakeWallProblem(const RobotModel& model) {
  const Eigen::VectorXd home = model.Home();
  RobotData data(model);
  ForwardKinematics(model, &data, home);
  const Vec3 p_WT = ToolPose(model, data).translation();
  const Vec3 p_WB = model.X_WB.translation();
  // Wall frame: x radial from the base axis through the tool, z up; thin along y. It spans radii 0.35..0.75 m
  // (the tool is at ~0.48) and heights from 2 cm below the tool to 25 cm above it.
  const Vec3 radial = Vec3(p_WT.x() - p_WB.x(), p_WT.y() - p_WB.y(), 0).normalized();
  Isometry3 X_WW = Isometry3::Identity();
  X_WW.linear().col(0) = radial;
  X_WW.linear().col(1) = Vec3::UnitZ().cross(radial);
  X_WW.linear().col(2) = Vec3::UnitZ();
  X_WW.translation() = Vec3(p_WB.x(), p_WB.y(), p_WT.z() + 0.115) + 0.55 * radial;
  WallProblem problem;
  problem.world = CollisionWorld::FromObservation({Box(X_WW, Vec3(0.20, 0.02, 0.135), 0)}, nullptr);
  problem.from = WithJoint(home, 0, home[0] - 0.9);
  problem.to = WithJoint(home, 0, home[0] + 0.9);
  return problem;
}

class PlannerTest : public ::testing::Test {
 protected:
  RobotModel model = Sawyer();
};

void ExpectWallAvoided(const RobotModel& model) {
  const WallProblem p = MakeWallProblem(model);
  PlanOptions options;
  // Preconditions that make the problem meaningful: both ends free, the straight segment blocked.
  ASSERT_FALSE(Collides(model, p.world, p.from, options.margin));
  ASSERT_FALSE(Collides(model, p.world, p.to, options.margin));
  ASSERT_FALSE(CheckPath(model, p.world, {p.from, p.to}).empty())
      << "the wall does not block the straight segment";

  const PlanResult r = PlanPath(model, p.world, p.from, p.to, options);
  ASSERT_EQ(r.status, PlanStatus::Solved) << r.reason;
  EXPECT_TRUE(r.reason.empty());
  ASSERT_GE(r.path.size(), 3u);
  EXPECT_EQ(r.path.front(), p.from);  // exactly the inputs
  EXPECT_EQ(r.path.back(), p.to);
  EXPECT_EQ(CheckPath(model, p.world, r.path), "");
  for (size_t i = 1; i < r.path.size(); ++i)
    EXPECT_LE((r.path[i] - r.path[i - 1]).cwiseAbs().maxCoeff(), options.max_step + 1e-12) << "segment " << i;
  EXPECT_GT(r.validity_checks, 0);
}

TEST_F(PlannerTest, WallIsAvoidedAndPathIsValidWhenRechecked) {
  ExpectWallAvoided(model);
}

// The planner is robot-agnostic: the same problem on the shipped Panda.
TEST(PlannerPanda, WallIsAvoidedAndPathIsValidWhenRechecked) {
  RobotModel panda = RobotModel::Shipped("panda");
  panda.X_WB = RobotBasePose();
  ExpectWallAvoided(panda);
}

TEST_F(PlannerTest, FreeSpaceIsTheStraightSegmentInterpolated) {
  const CollisionWorld empty = CollisionWorld::FromObservation({}, nullptr);
  const Eigen::VectorXd from = model.Home();
  const Eigen::VectorXd to = WithJoint(from, 0, from[0] + 0.33);
  PlanOptions options;
  options.max_step = 0.1;
  const PlanResult r = PlanPath(model, empty, from, to, options);
  ASSERT_EQ(r.status, PlanStatus::Solved) << r.reason;
  ASSERT_EQ(r.path.size(), 5u);  // ceil(0.33 / 0.1) = 4 segments
  EXPECT_NEAR((r.path[2] - (from + to) / 2).norm(), 0.0, 1e-12);
}

// A box on the tool at the start (or the goal): the status names the end, the link and the box.
void ExpectEndpointInCollision(const RobotModel& model, bool at_start) {
  const WallProblem p = MakeWallProblem(model);
  RobotData data(model);
  ForwardKinematics(model, &data, at_start ? p.from : p.to);
  const int segment = at_start ? 7 : 3;
  const CollisionWorld world = CollisionWorld::FromObservation(
      {Box(At(ToolPose(model, data).translation()), Vec3(0.05, 0.05, 0.05), segment)}, nullptr);
  const PlanResult r = PlanPath(model, world, p.from, p.to);
  EXPECT_EQ(r.status, at_start ? PlanStatus::InvalidStart : PlanStatus::InvalidGoal);
  std::smatch m;
  const std::string pattern = std::string(at_start ? "start" : "goal") +
                              " in collision: (\\S+) with obstacle_" + std::to_string(segment);
  ASSERT_TRUE(std::regex_match(r.reason, m, std::regex(pattern))) << r.reason;
  EXPECT_GE(model.FindLink(m[1].str()), 0) << r.reason;
  EXPECT_TRUE(r.path.empty());
}

TEST_F(PlannerTest, StartInCollisionNamesTheLinkAndObject) {
  ExpectEndpointInCollision(model, true);
}
TEST_F(PlannerTest, GoalInCollisionNamesTheLinkAndObject) {
  ExpectEndpointInCollision(model, false);
}

// Sawyer's own "neutral" pose (the hand low over the table), which the geometric set-ups below are built
// around.
Eigen::VectorXd Neutral() {
  return (Eigen::VectorXd(7) << 0, -1.18, 0, 2.18, 0, 0.57, 3.3161).finished();
}

TEST_F(PlannerTest, MarginMakesANearbyObstacleACollision) {
  const Eigen::VectorXd neutral = Neutral();
  // A box 5 mm below the tool's lowest shape is free with no margin and a collision with 1 cm.
  const CollisionWorld probe = CollisionWorld::FromObservation({}, nullptr);
  RobotCollider collider(model, probe);
  RobotData data(model);
  ForwardKinematics(model, &data, neutral);
  const Vec3 p_WT = ToolPose(model, data).translation();
  double free_z = p_WT.z();
  for (double z = p_WT.z(); z > p_WT.z() - 0.3; z -= 0.001) {  // highest top that does not touch at margin 0
    const CollisionWorld w = CollisionWorld::FromObservation(
        {Box(At(Vec3(p_WT.x(), p_WT.y(), z - 0.05)), Vec3(0.2, 0.2, 0.05), 0)}, nullptr);
    if (!Collides(model, w, neutral, 0.0)) {
      free_z = z - 0.005;
      break;
    }
  }
  const CollisionWorld world = CollisionWorld::FromObservation(
      {Box(At(Vec3(p_WT.x(), p_WT.y(), free_z - 0.05)), Vec3(0.2, 0.2, 0.05), 0)}, nullptr);
  const Eigen::VectorXd to = WithJoint(neutral, 0, 0.2);
  PlanOptions options;
  options.margin = 0.0;
  EXPECT_NE(PlanPath(model, world, neutral, to, options).status, PlanStatus::InvalidStart);
  options.margin = 0.01;
  EXPECT_EQ(PlanPath(model, world, neutral, to, options).status, PlanStatus::InvalidStart);
}

TEST_F(PlannerTest, OutsideJointLimitsIsAnInvalidEndpoint) {
  const CollisionWorld empty = CollisionWorld::FromObservation({}, nullptr);
  const Eigen::VectorXd home = model.Home();
  const Eigen::VectorXd out = WithJoint(home, 3, 3.2);
  PlanResult r = PlanPath(model, empty, out, home);
  EXPECT_EQ(r.status, PlanStatus::InvalidStart);
  EXPECT_EQ(r.reason, "start: joint right_j3 = 3.2 outside [-3.044, 3.044]");
  r = PlanPath(model, empty, home, WithJoint(home, 1, -4.0));
  EXPECT_EQ(r.status, PlanStatus::InvalidGoal);
  EXPECT_EQ(r.reason, "goal: joint right_j1 = -4 outside [-3.809, 2.274]");
}

TEST_F(PlannerTest, BadSizesNanAndOptionsThrowInputError) {
  const CollisionWorld empty = CollisionWorld::FromObservation({}, nullptr);
  const Eigen::VectorXd home = model.Home();
  EXPECT_THROW(PlanPath(model, empty, Eigen::VectorXd::Zero(6), home), InputError);
  EXPECT_THROW(PlanPath(model, empty, home, Eigen::VectorXd::Zero(8)), InputError);
  EXPECT_THROW(PlanPath(model, empty, WithJoint(home, 2, std::nan("")), home), InputError);
  PlanOptions bad;
  bad.timeout = 0;
  EXPECT_THROW(PlanPath(model, empty, home, home, bad), InputError);
  bad = PlanOptions{};
  bad.max_checks = 0;
  EXPECT_THROW(PlanPath(model, empty, home, home, bad), InputError);
  bad = PlanOptions{};
  bad.max_step = -1;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("max_step"), std::string::npos);
  EXPECT_TRUE(PlanOptions{}.IsValid(&why));
}

// The forearm (right_l4) threaded through a square ring of four cuboids whose hole is larger than the forearm
// but smaller than the links on either side (right_l3, right_l5): the goal is free but cannot be reached.
TEST_F(PlannerTest, GoalThroughAClosedRingTimesOut) {
  const Eigen::VectorXd neutral = Neutral();
  Eigen::VectorXd goal = neutral;
  goal[0] -= 1.5;
  RobotData data(model);
  ForwardKinematics(model, &data, goal);
  const Isometry3& X_WL4 = data.X_WL[model.LinkIndex("right_l4")];
  // In the l4 frame: the forearm is along z, its visual envelope r = 0.058 about (0, 0.005); ring at z =
  // 0.095.
  const double hole = 0.083, bar = 0.05, z = 0.095, thickness = 0.005;
  std::vector<Cuboid> ring;
  for (int side = 0; side < 4; ++side) {
    const double s = side % 2 == 0 ? 1.0 : -1.0;
    const bool along_x = side < 2;  // bars on +-y run along x, bars on +-x run along y
    const Vec3 centre =
        along_x ? Vec3(0, 0.005 + s * (hole + bar / 2), z) : Vec3(s * (hole + bar / 2), 0.005, z);
    const Vec3 half = along_x ? Vec3(hole + bar, bar / 2, thickness) : Vec3(bar / 2, hole + bar, thickness);
    Isometry3 X_LB = Isometry3::Identity();
    X_LB.translation() = centre;
    ring.push_back(Box(X_WL4 * X_LB, half, side));
  }
  const CollisionWorld world = CollisionWorld::FromObservation(ring, nullptr);
  PlanOptions options;
  options.max_checks = 4000;
  ASSERT_FALSE(Collides(model, world, goal, options.margin));
  ASSERT_FALSE(Collides(model, world, neutral, options.margin));
  const PlanResult r = PlanPath(model, world, neutral, goal, options);
  EXPECT_EQ(r.status, PlanStatus::Timeout) << r.reason;
  EXPECT_EQ(r.reason, "no path found within 4000 validity checks");
  EXPECT_TRUE(r.path.empty());
  EXPECT_GE(r.validity_checks, options.max_checks);

  // The budget is counted, not timed: the same run with another plan busy on a second thread spends exactly
  // the same checks (a wall-clock budget would not).
  PlanResult loaded;
  std::thread busy([&] {
    PlanOptions other = options;
    other.seed = 5;
    PlanPath(model, world, neutral, goal, other);
  });
  loaded = PlanPath(model, world, neutral, goal, options);
  busy.join();
  EXPECT_EQ(loaded.validity_checks, r.validity_checks);
  EXPECT_EQ(loaded.reason, r.reason);

  // The wall-clock safety net still ends a run whose budget is out of reach, and says so.
  options.max_checks = 1L << 40;
  options.timeout = 0.05;
  const PlanResult timed = PlanPath(model, world, neutral, goal, options);
  EXPECT_EQ(timed.status, PlanStatus::Timeout);
  EXPECT_NE(timed.reason.find("0.05 s safety limit"), std::string::npos) << timed.reason;
}

// ---- determinism ------------------------------------------------------------------------------------

TEST_F(PlannerTest, SameSeedSamePathWhateverRanBefore) {
  const WallProblem p = MakeWallProblem(model);
  PlanOptions options;
  options.seed = 11;
  const PlanResult first = PlanPath(model, p.world, p.from, p.to, options);
  ASSERT_EQ(first.status, PlanStatus::Solved) << first.reason;
  const PlanResult second = PlanPath(model, p.world, p.from, p.to, options);
  EXPECT_EQ(second.path, first.path);
  EXPECT_EQ(second.validity_checks, first.validity_checks);

  // Other planning work and draws from OMPL's process-wide seed generator in between.
  PlanOptions other = options;
  other.seed = 99;
  PlanPath(model, p.world, p.to, p.from, other);
  for (int i = 0; i < 5; ++i) ompl::RNG().uniform01();
  EXPECT_EQ(PlanPath(model, p.world, p.from, p.to, options).path, first.path);

  // Another thread, while this one plans something else.
  PlanResult threaded;
  std::thread worker([&] { threaded = PlanPath(model, p.world, p.from, p.to, options); });
  PlanPath(model, p.world, p.to, p.from, other);
  worker.join();
  EXPECT_EQ(threaded.path, first.path);
}

TEST_F(PlannerTest, SeedChangesTheTree) {
  const WallProblem p = MakeWallProblem(model);
  PlanOptions a;
  a.simplify = false;
  PlanOptions b = a;
  b.seed = 1234;
  const PlanResult ra = PlanPath(model, p.world, p.from, p.to, a);
  const PlanResult rb = PlanPath(model, p.world, p.from, p.to, b);
  ASSERT_EQ(ra.status, PlanStatus::Solved) << ra.reason;
  ASSERT_EQ(rb.status, PlanStatus::Solved) << rb.reason;
  EXPECT_NE(ra.path, rb.path);
}

TEST_F(PlannerTest, ShortcuttingNeverLengthensThePath) {
  const WallProblem p = MakeWallProblem(model);
  for (uint64_t seed = 0; seed < 4; ++seed) {
    PlanOptions raw;
    raw.seed = seed;
    raw.simplify = false;
    PlanOptions simplified = raw;
    simplified.simplify = true;
    const PlanResult r0 = PlanPath(model, p.world, p.from, p.to, raw);
    const PlanResult r1 = PlanPath(model, p.world, p.from, p.to, simplified);
    ASSERT_EQ(r0.status, PlanStatus::Solved) << r0.reason;
    ASSERT_EQ(r1.status, PlanStatus::Solved) << r1.reason;
    EXPECT_LE(Length(r1.path), Length(r0.path) + 1e-9) << "seed " << seed;
    EXPECT_EQ(CheckPath(model, p.world, r1.path), "") << "seed " << seed;
  }
}

// ---- time parameterisation ---------------------------------------------------------------------------

TEST_F(PlannerTest, TimeParameterizeRespectsVelocityLimitsExactly) {
  const Eigen::VectorXd a = model.Home();
  Eigen::VectorXd b = a, c = a;
  b[0] += 0.5;  // j0 limits this segment (0.5 / 1.74)
  b[6] += 0.3;
  c = b;
  c[4] -= 1.0;  // j4 (3.485 rad/s)
  const double scale = 0.5;
  const Trajectory tr = TimeParameterize(model, {a, b, c}, scale);
  const Eigen::VectorXd& vmax = model.velocity_limits();
  ASSERT_EQ(tr.t.size(), 3u);
  EXPECT_EQ(tr.t[0], 0.0);
  EXPECT_NEAR(tr.t[1], 0.5 / (scale * vmax[0]), 1e-12);
  EXPECT_NEAR(tr.t[2] - tr.t[1], 1.0 / (scale * vmax[4]), 1e-12);
  EXPECT_DOUBLE_EQ(tr.Duration(), tr.t[2]);
  for (size_t i = 1; i < tr.t.size(); ++i) {
    const Eigen::ArrayXd speed = (tr.q[i] - tr.q[i - 1]).cwiseAbs().array() / (tr.t[i] - tr.t[i - 1]);
    EXPECT_TRUE((speed <= scale * vmax.array() * (1 + 1e-12)).all()) << "segment " << i;
    EXPECT_NEAR((speed / (scale * vmax.array())).maxCoeff(), 1.0, 1e-12)
        << "segment " << i << " is not at the limit";
  }
  EXPECT_NEAR((tr.At(0.5 * tr.t[1]) - (a + b) / 2).norm(), 0.0, 1e-12);
  EXPECT_NEAR((tr.At(tr.t[1] + 0.25 * (tr.t[2] - tr.t[1])) - (0.75 * b + 0.25 * c)).norm(), 0.0, 1e-12);
  EXPECT_EQ(tr.At(-1.0), a);
  EXPECT_EQ(tr.At(tr.Duration() + 1.0), c);
  EXPECT_EQ(tr.At(tr.t[1]), b);
  EXPECT_THROW(TimeParameterize(model, {a, b}, 0.0), InputError);
  EXPECT_THROW(TimeParameterize(model, {a, Eigen::VectorXd::Zero(3)}), InputError);
  EXPECT_THROW(Trajectory{}.At(0.0), InputError);
}

TEST_F(PlannerTest, TimeParameterizedPlanKeepsItsWaypoints) {
  const WallProblem p = MakeWallProblem(model);
  const PlanResult r = PlanPath(model, p.world, p.from, p.to);
  ASSERT_EQ(r.status, PlanStatus::Solved) << r.reason;
  const Trajectory tr = TimeParameterize(model, r.path);
  ASSERT_EQ(tr.q.size(), r.path.size());
  for (size_t i = 1; i < tr.t.size(); ++i) EXPECT_GT(tr.t[i], tr.t[i - 1]);
  EXPECT_EQ(tr.At(tr.Duration()), p.to);
}

}  // namespace
}  // namespace wts
