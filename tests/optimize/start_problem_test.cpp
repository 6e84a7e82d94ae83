// The start-configuration problem: constraint values against independent computations, every constraint
// Jacobian and the objective gradient against central finite differences (and the check failing on a
// deliberately wrong gradient), options and input errors.
#include "optimize/start_problem.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/rng.h"
#include "geometry/scene.h"
#include "optimize/synthetic_objectives.h"
#include "robot/collision.h"
#include "robot/robot_source.h"
#include "tests/finite_difference.h"

namespace wts {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

RobotModel Sawyer() {
  return LoadRobot(RobotSource{});  // the shipped Sawyer at RobotBasePose()
}

Cuboid Box(const Vec3& centre, const Vec3& half, double yaw = 0.0, PointLabel label = Role::Obstacle) {
  Cuboid c;
  c.X_WB = YawPose(centre.x(), centre.y(), centre.z(), yaw);
  c.half_extents = half;
  c.label = label;
  return c;
}

// The table top (W: top surface at z = 0) and two boxes on it.
std::vector<Cuboid> TableAndBoxes() {
  return {Box(Vec3(0, 0, -0.02), Vec3(0.5, 0.7, 0.02), 0.0, Role::Table),
          Box(Vec3(-0.1, 0.25, 0.1), Vec3(0.05, 0.06, 0.1), 0.4),
          Box(Vec3(0.1, -0.2, 0.06), Vec3(0.04, 0.08, 0.06))};
}

const Vec3 kTarget(0.0, 0.0, 0.05);

Eigen::VectorXd RandomConfiguration(const RobotModel& model, Rng& rng) {
  Eigen::VectorXd q(model.nq());
  for (int i = 0; i < model.nq(); ++i) q[i] = rng.Uniform(model.lower()[i] + 0.1, model.upper()[i] - 0.1);
  return q;
}

// Max over entries of |A - N| / max(1, |N|).
double RelativeError(const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& numeric) {
  return ((analytic - numeric).array().abs() / numeric.array().abs().max(1.0)).maxCoeff();
}

double ObjectiveGradientError(const StartObjective& objective, const Eigen::VectorXd& q) {
  Eigen::VectorXd grad;
  objective.Evaluate(q, &grad);
  const Eigen::VectorXd numeric =
      NumericalGradient([&](const Eigen::VectorXd& x) { return objective.Evaluate(x, nullptr); }, q);
  return RelativeError(grad, numeric);
}

double ConstraintJacobianError(const StartProblem& problem, const Eigen::VectorXd& q) {
  StartProblemData data(problem);
  problem.EvaluateConstraints(q, true, &data);
  const Eigen::MatrixXd analytic = data.dc_dq;
  StartProblemData scratch(problem);
  const Eigen::MatrixXd numeric = NumericalJacobian(
      [&](const Eigen::VectorXd& x) {
        problem.EvaluateConstraints(x, false, &scratch);
        return Eigen::VectorXd(scratch.c);
      },
      q);
  return RelativeError(analytic, numeric);
}

// ds/dq off by 1e-3 in one joint: the finite-difference check must catch it (Ceres' BadTestTerm idea).
class WrongGradientObjective final : public StartObjective {
 public:
  explicit WrongGradientObjective(const StartObjective& inner) : inner_(inner) {}
  double Evaluate(const Eigen::VectorXd& q, Eigen::VectorXd* grad) const override {
    const double s = inner_.Evaluate(q, grad);
    if (grad) (*grad)[3] += 1e-3;
    return s;
  }

 private:
  const StartObjective& inner_;
};

TEST(StartProblem, ConstraintJacobiansMatchFiniteDifferences) {
  const RobotModel model = Sawyer();
  const QuadraticObjective objective(model.Home());
  for (ClearanceAggregation aggregation :
       {ClearanceAggregation::PerPair, ClearanceAggregation::PerCuboidSoftMin}) {
    SCOPED_TRACE(ToString(aggregation));
    StartProblemOptions options;
    options.aggregation = aggregation;
    const StartProblem problem(model, objective, TableAndBoxes(), kTarget, options);
    EXPECT_EQ(problem.num_constraints(),
              (aggregation == ClearanceAggregation::PerPair ? static_cast<int>(problem.spheres().links.size())
                                                            : 1) *
                      3 +
                  static_cast<int>(problem.self_pairs().size()) + 3);
    EXPECT_GT(problem.self_pairs().size(), 0u);
    Rng rng(11);
    for (int trial = 0; trial < 6; ++trial) {
      const Eigen::VectorXd q = trial == 0 ? model.Home() : RandomConfiguration(model, rng);
      EXPECT_LT(ConstraintJacobianError(problem, q), 1e-6) << "q = " << q.transpose();
    }
  }
}

TEST(StartProblem, ObjectiveGradientsMatchFiniteDifferencesAndTheCheckCatchesAWrongOne) {
  const RobotModel model = Sawyer();
  const int tool = model.tool_link();
  const PointGoalObjective point(model, tool, Vec3(0.01, 0.02, 0.03), Vec3(0.2, 0.1, 0.3), 0.05);
  const KeypointFieldObjective field(model, {Vec3(0, 0, 0.05), Vec3(0.02, 0.01, 0.08)},
                                     {Vec3(-0.1, 0.25, 0.1), Vec3(0.1, -0.2, 0.1)}, {});
  const QuadraticObjective quadratic(model.Home());
  Rng rng(5);
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(model, rng);
    EXPECT_LT(ObjectiveGradientError(point, q), 1e-7);
    EXPECT_LT(ObjectiveGradientError(field, q), 1e-7);
    EXPECT_LT(ObjectiveGradientError(quadratic, q), 1e-7);
    EXPECT_GT(ObjectiveGradientError(WrongGradientObjective(point), q), 1e-4);
  }
}

TEST(StartProblem, CameraRowsAgreeWithTheViewingSampler) {
  const RobotModel model = Sawyer();
  const QuadraticObjective objective(model.Home());
  StartProblemOptions options;
  options.max_axis_angle_deg = 12.0;
  options.self_clearance = false;
  const StartProblem problem(model, objective, {}, kTarget, options);
  ASSERT_EQ(problem.num_constraints(), 3);
  StartProblemData data(problem);
  Rng rng(3);
  ViewingOptions viewing;
  viewing.min_in_image = 0.0;
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(model, rng);
    problem.EvaluateConstraints(q, false, &data);
    const ViewQuality view = EvaluateView(model, data.robot, {kTarget.cast<float>()}, viewing);
    EXPECT_NEAR(data.c[1], view.distance - options.min_distance, 1e-6);
    EXPECT_NEAR(data.c[2], options.max_distance - view.distance, 1e-6);
    // c_angle = (cos theta - cos theta_max) / sin theta_max (float target point: 1e-6 slack).
    EXPECT_NEAR(data.c[0],
                (std::cos(view.axis_angle_deg * kDeg) - std::cos(12.0 * kDeg)) / std::sin(12.0 * kDeg), 1e-5);
  }
}

// The self rows against the exact self-collision check (FCL on the links' shapes): a configuration whose
// distant links (three or more joints apart) touch has a negative row for that pair (the sphere cover
// contains the shapes, and the softmin is below the min), and one whose rows are all >= 0 has no such
// contact. Configurations are drawn over the whole joint range, where the arm often folds into itself.
TEST(StartProblem, SelfClearanceRowsAgreeWithTheSelfCollisionCheck) {
  const RobotModel model = Sawyer();
  const QuadraticObjective objective(model.Home());
  StartProblemOptions options;
  options.camera_constraints = false;
  options.self_clearance_margin = 0.0;
  const StartProblem problem(model, objective, {}, kTarget, options);
  ASSERT_EQ(problem.num_constraints(), static_cast<int>(problem.self_pairs().size()));
  StartProblemData data(problem);
  const CollisionWorld empty;
  CollisionOptions self_only;
  self_only.world = false;
  RobotCollider collider(model, empty, self_only);
  RobotData fk(model);
  Rng rng(17);
  int distant_contacts = 0, clear = 0;
  for (int trial = 0; trial < 400; ++trial) {
    Eigen::VectorXd q(model.nq());
    for (int i = 0; i < model.nq(); ++i) q[i] = rng.Uniform(model.lower()[i], model.upper()[i]);
    problem.EvaluateConstraints(q, false, &data);
    Contact contact;
    const bool hit = collider.InCollision(&fk, q, &contact);
    if (hit &&
        ActuatedJointsBetween(model, model.LinkIndex(contact.link), model.LinkIndex(contact.object)) >= 3) {
      ++distant_contacts;
      int row = -1;
      for (int r = 0; r < problem.num_constraints(); ++r) {
        const ConstraintInfo& info = problem.constraint_info()[r];
        const std::string a = model.links()[info.link].name, b = model.links()[info.other].name;
        if ((a == contact.link && b == contact.object) || (b == contact.link && a == contact.object)) row = r;
      }
      ASSERT_GE(row, 0) << contact.link << " / " << contact.object << " has no self row";
      EXPECT_LT(data.c[row], 0.0) << problem.ConstraintName(row) << " at q = " << q.transpose();
    }
    if (data.c.minCoeff() >= 0.0) {
      ++clear;
      EXPECT_FALSE(hit && ActuatedJointsBetween(model, model.LinkIndex(contact.link),
                                                model.LinkIndex(contact.object)) >= 3)
          << contact.link << " / " << contact.object << " touch with every self row >= 0";
    }
  }
  EXPECT_GT(distant_contacts, 10);  // the draw reaches both cases
  EXPECT_GT(clear, 10);
}

// BeginRun makes the self rows relative to the run's start: a pair whose covers overlap there (and only such
// a pair) is shifted so that the start is inside its row by the margin; the shift is a constant, so the
// Jacobian is unchanged; a fresh data has absolute rows again.
TEST(StartProblem, SelfRowsAreRelativeToTheRunsStart) {
  const RobotModel model = Sawyer();
  const QuadraticObjective objective(model.Home());
  StartProblemOptions options;
  options.camera_constraints = false;
  const StartProblem problem(model, objective, {}, kTarget, options);
  StartProblemData absolute(problem), relative(problem);
  const Eigen::VectorXd q = model.Home();  // the parked arm: its covers overlap the head's
  problem.EvaluateConstraints(q, false, &absolute);
  ASSERT_LT(absolute.c.minCoeff(), 0.0);
  problem.BeginRun(q, &relative);
  problem.EvaluateConstraints(q, false, &relative);
  for (int r = 0; r < problem.num_constraints(); ++r) {
    if (absolute.c[r] < 0.0) {
      EXPECT_NEAR(relative.c[r], options.self_clearance_margin, 1e-12) << problem.ConstraintName(r);
    } else {
      EXPECT_EQ(relative.c[r], absolute.c[r]) << problem.ConstraintName(r);
    }
  }
  const Eigen::VectorXd shift_at_start = relative.c - absolute.c;
  Rng rng(4);
  const Eigen::VectorXd other = RandomConfiguration(model, rng);
  problem.EvaluateConstraints(other, true, &absolute);
  problem.EvaluateConstraints(other, true, &relative);
  EXPECT_EQ(relative.dc_dq, absolute.dc_dq);
  // The same constant shift elsewhere: never stricter than the absolute rows.
  EXPECT_LT((relative.c - absolute.c - shift_at_start).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GE(shift_at_start.minCoeff(), 0.0);
}

TEST(StartProblem, SoftMinIsConservativeAndTight) {
  const RobotModel model = Sawyer();
  const QuadraticObjective objective(model.Home());
  StartProblemOptions pair_options, soft_options;
  pair_options.aggregation = ClearanceAggregation::PerPair;
  pair_options.camera_constraints = soft_options.camera_constraints = false;
  const StartProblem pairs(model, objective, TableAndBoxes(), kTarget, pair_options);
  const StartProblem soft(model, objective, TableAndBoxes(), kTarget, soft_options);
  StartProblemData pd(pairs), sd(soft);
  const int n_links = static_cast<int>(pairs.spheres().links.size());
  const int n_spheres = static_cast<int>(pairs.spheres().spheres.size());
  const double tau = soft_options.softmin_temperature;
  Rng rng(9);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(model, rng);
    pairs.EvaluateConstraints(q, false, &pd);
    soft.EvaluateConstraints(q, false, &sd);
    for (int j = 0; j < 3; ++j) {
      double hard = std::numeric_limits<double>::infinity();
      for (int k = 0; k < n_links; ++k) hard = std::min(hard, pd.c[k * 3 + j]);
      EXPECT_LE(sd.c[j], hard + 1e-12);
      EXPECT_GE(sd.c[j], hard - tau * std::log(n_spheres) - 1e-12);
    }
  }
}

TEST(StartProblem, ViolationCountsBoundsAndNamesTheWorstConstraint) {
  const RobotModel model = Sawyer();
  const QuadraticObjective objective(model.Home());
  StartProblemOptions options;
  options.camera_constraints = false;
  options.aggregation = ClearanceAggregation::PerPair;
  // A box around the whole robot: every link is deep inside it.
  const StartProblem problem(model, objective, {Box(Vec3(-0.75, 0, 0.5), Vec3(2, 2, 2))}, kTarget, options);
  StartProblemData data(problem);
  problem.EvaluateConstraints(model.Home(), false, &data);
  int worst = -2;
  const double v = problem.MaxViolation(model.Home(), data, &worst);
  EXPECT_GT(v, 0.5);
  ASSERT_GE(worst, 0);
  EXPECT_NE(problem.ConstraintName(worst).find("clearance"), std::string::npos);
  // Bounds: a joint 0.1 past its margin-shrunk limit, and no clearance rows.
  const StartProblem free(model, objective, {}, kTarget, options);
  StartProblemData free_data(free);
  Eigen::VectorXd q = model.Home();
  q[2] = free.upper()[2] + 0.1;
  free.EvaluateConstraints(q, false, &free_data);
  EXPECT_NEAR(free.MaxViolation(q, free_data, &worst), 0.1, 1e-12);
  EXPECT_EQ(worst, -1);
  EXPECT_EQ(free.ConstraintName(worst), "joint bounds");
  EXPECT_EQ(free.Clamp(q)[2], free.upper()[2]);
}

TEST(StartProblem, BadInputIsAClearError) {
  const RobotModel model = Sawyer();
  const QuadraticObjective objective(model.Home());
  auto expect_message = [&](const StartProblemOptions& options, const std::vector<Cuboid>& cuboids,
                            const Vec3& target, const std::string& part) {
    try {
      StartProblem problem(model, objective, cuboids, target, options);
      ADD_FAILURE() << "no exception, expected one naming " << part;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  StartProblemOptions options;
  options.joint_margin = -1;
  expect_message(options, {}, kTarget, "joint_margin");
  options = {};
  options.max_distance = 0.1;  // < min_distance
  expect_message(options, {}, kTarget, "distance");
  options = {};
  options.joint_margin = 10.0;
  expect_message(options, {}, kTarget, "narrower than twice joint_margin");
  options = {};
  options.start_radius = -0.1;
  expect_message(options, {}, kTarget, "start_radius");
  options.start_radius = std::nan("");
  expect_message(options, {}, kTarget, "start_radius");
  expect_message({}, {}, Vec3(0, std::nan(""), 0), "target centroid");
  expect_message({}, {Box(Vec3(0, 0, 0), Vec3(-1, 1, 1))}, kTarget, "cuboid 0");

  const StartProblem problem(model, objective, {}, kTarget);
  EXPECT_THROW(problem.CheckStart(Eigen::VectorXd::Zero(6)), InputError);
  Eigen::VectorXd q = model.Home();
  q[4] = std::nan("");
  try {
    problem.CheckStart(q);
    ADD_FAILURE() << "NaN start accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(model.joint_names()[4]), std::string::npos) << e.what();
  }
}

TEST(StartProblem, WithViewingCopiesTheSamplersRanges) {
  ViewingOptions viewing;
  viewing.min_distance = 0.3;
  viewing.max_distance = 0.45;
  viewing.max_axis_angle_deg = 7.0;
  const StartProblemOptions options = StartProblemOptions::WithViewing(viewing);
  EXPECT_EQ(options.min_distance, 0.3);
  EXPECT_EQ(options.max_distance, 0.45);
  EXPECT_EQ(options.max_axis_angle_deg, 7.0);
  const StartProblemOptions defaults;
  EXPECT_EQ(defaults.min_distance, ViewingOptions().min_distance);
  EXPECT_EQ(defaults.max_axis_angle_deg, ViewingOptions().max_axis_angle_deg);
}

}  // namespace
}  // namespace wts
