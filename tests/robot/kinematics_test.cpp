// Forward kinematics against the robots' known poses (Sawyer at zero and at "neutral", Panda at zero), every
// Jacobian against central finite differences, FK and Jacobians against Orocos KDL (peer), and inverse
// kinematics.
#include "robot/kinematics.h"
#include "robot/ik.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include <console_bridge/console.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "core/error.h"
#include "core/rng.h"
#include "tests/finite_difference.h"

namespace wts {
namespace {

Eigen::VectorXd RandomQ(const RobotModel& model, Rng& rng) {
  Eigen::VectorXd q(model.nq());
  for (int i = 0; i < model.nq(); ++i) q[i] = rng.Uniform(model.lower()[i], model.upper()[i]);
  return q;
}

// Max abs difference between an analytic Jacobian and central differences of f.
double JacobianError(const Eigen::MatrixXd& analytic,
                     const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f,
                     const Eigen::VectorXd& q) {
  return (analytic - NumericalJacobian(f, q)).cwiseAbs().maxCoeff();
}

// Position and orientation of a point frame on `link`, as a function of q, for the finite differences. The
// orientation part is the rotation vector of R(q) R(q0)^T, whose derivative at q0 is the angular velocity.
struct PoseFunction {
  const RobotModel& model;
  int link;
  Vec3 p_L;
  Mat3 R0;
  Eigen::VectorXd operator()(const Eigen::VectorXd& q) const {
    RobotData data(model);
    ForwardKinematics(model, &data, q);
    const Eigen::AngleAxisd aa(data.X_WL[link].linear() * R0.transpose());
    Eigen::VectorXd out(6);
    out << data.X_WL[link] * p_L, aa.angle() * aa.axis();
    return out;
  }
};

const char* const kRobots[] = {"sawyer", "panda"};

TEST(KinematicsTest, SawyerCheckValues) {
  const RobotModel model = RobotModel::Shipped("sawyer");
  RobotData data(model);
  const int hand = model.LinkIndex("right_hand");
  ForwardKinematics(model, &data, Eigen::VectorXd::Zero(7));
  EXPECT_LT((data.X_WL[hand].translation() - Vec3(1.0155, 0.1603, 0.3170)).cwiseAbs().maxCoeff(), 1e-3);
  Mat3 R;
  R << 0, 0, 1, -0.9848, -0.1736, 0, 0.1736, -0.9848, 0;
  EXPECT_LT((data.X_WL[hand].linear() - R).cwiseAbs().maxCoeff(), 1e-3) << data.X_WL[hand].linear();
  ForwardKinematics(model, &data,
                    (Eigen::VectorXd(7) << 0, -1.18, 0, 2.18, 0, 0.57, 3.3161).finished());  // neutral
  EXPECT_LT((data.X_WL[hand].translation() - Vec3(0.4496, 0.1603, 0.2158)).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((data.X_WL[hand].linear().col(2) - Vec3(0.0008, 0, -1.0)).cwiseAbs().maxCoeff(), 1e-3);
  // The tool is 0.135 m beyond the flange along the approach direction; key point 7 is the gripper COM.
  const Isometry3 X_HT = data.X_WL[hand].inverse() * data.X_WL[model.tool_link()];
  EXPECT_TRUE(X_HT.translation().isApprox(Vec3(0, 0, 0.135), 1e-12));
  EXPECT_TRUE(data.keypoints_W.col(7).isApprox(data.X_WL[hand] * Vec3(0, 0, 0.05), 1e-12));
}

// Panda at q = 0 (FK does not check limits): flange at (0.088, 0, 0.926) = (0.0825 - 0.0825 + 0.088,
// 0, 0.333 + 0.316 + 0.384 - 0.107), pointing down, R = diag(1, -1, -1); the hand is yawed by -pi/4.
TEST(KinematicsTest, PandaCheckValues) {
  const RobotModel model = RobotModel::Shipped("panda");
  RobotData data(model);
  ForwardKinematics(model, &data, Eigen::VectorXd::Zero(7));
  const Isometry3& X_F = data.X_WL[model.LinkIndex("panda_link8")];
  EXPECT_LT((X_F.translation() - Vec3(0.088, 0, 0.926)).norm(), 1e-12);
  EXPECT_TRUE(X_F.linear().isApprox(Vec3(1, -1, -1).asDiagonal().toDenseMatrix(), 1e-12)) << X_F.linear();
  EXPECT_LT((ToolPose(model, data).translation() - Vec3(0.088, 0, 0.926 - 0.1034)).norm(), 1e-12);
}

TEST(KinematicsTest, PointJacobianMatchesFiniteDifferences) {
  for (const char* name : kRobots) {
    const RobotModel model = RobotModel::Shipped(name);
    RobotData data(model);
    Rng rng({7, 1});
    const std::vector<int> links = {model.tool_link(), model.wrist_camera_link(),
                                    model.LinkIndex("left_finger"), model.keypoints()[2].link,
                                    model.LinkIndex("head_camera_optical")};
    double worst = 0;
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::VectorXd q = RandomQ(model, rng);
      ForwardKinematics(model, &data, q);
      for (int link : links) {
        const Vec3 p_L(rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1), rng.Uniform(-0.1, 0.1));
        PointJacobian(model, data, link, p_L, &data.J);
        worst = std::max(worst,
                         JacobianError(data.J, PoseFunction{model, link, p_L, data.X_WL[link].linear()}, q));
      }
    }
    EXPECT_LT(worst, 1e-6) << name;
  }
}

TEST(KinematicsTest, KeypointJacobiansMatchFiniteDifferences) {
  for (const char* name : kRobots) {
    for (const bool gripper : {false, true}) {  // with the gripper-pose key points too (tool link, offset)
      RobotOptions options;
      options.gripper_keypoints = gripper;
      const RobotModel model = RobotModel::Shipped(name, options);
      RobotData data(model);
      Rng rng({7, 2});
      const auto keypoints = [&](const Eigen::VectorXd& q) {
        RobotData d(model);
        ForwardKinematics(model, &d, q);
        return Eigen::VectorXd(d.keypoints_W.reshaped());
      };
      for (int trial = 0; trial < 20; ++trial) {
        const Eigen::VectorXd q = RandomQ(model, rng);
        ForwardKinematics(model, &data, q);
        ComputeKeypointJacobians(model, &data);
        ASSERT_EQ(data.keypoint_jacobians.rows(), gripper ? 33 : 24);
        EXPECT_LT(JacobianError(data.keypoint_jacobians, keypoints, q), 1e-6)
            << name << " gripper " << gripper;
      }
    }
  }
}

// J qdot is the velocity of the point along q(t) = q + t qdot.
TEST(KinematicsTest, JacobianTimesJointVelocity) {
  const RobotModel model = RobotModel::Shipped("sawyer");
  RobotData data(model);
  Rng rng({7, 3});
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = RandomQ(model, rng);
    Eigen::VectorXd qdot(7);
    for (int i = 0; i < 7; ++i) qdot[i] = rng.Uniform(-1, 1) * model.velocity_limits()[i];
    ForwardKinematics(model, &data, q);
    PointJacobian(model, data, model.tool_link(), Vec3::Zero(), &data.J);
    const Eigen::VectorXd v = data.J * qdot;
    const PoseFunction f{model, model.tool_link(), Vec3::Zero(), data.X_WL[model.tool_link()].linear()};
    const double h = 1e-6;
    const Eigen::VectorXd fd = (f(q + h * qdot) - f(q - h * qdot)) / (2 * h);
    EXPECT_LT((v - fd).cwiseAbs().maxCoeff(), 1e-6);
  }
}

// The checker itself: a deliberately wrong Jacobian (one column off, or a sign flip) is caught.
TEST(KinematicsTest, FiniteDifferenceCheckerCatchesWrongJacobian) {
  const RobotModel model = RobotModel::Shipped("sawyer");
  RobotData data(model);
  Rng rng({7, 4});
  const Eigen::VectorXd q = RandomQ(model, rng);
  ForwardKinematics(model, &data, q);
  PointJacobian(model, data, model.tool_link(), Vec3::Zero(), &data.J);
  const PoseFunction f{model, model.tool_link(), Vec3::Zero(), data.X_WL[model.tool_link()].linear()};
  ASSERT_LT(JacobianError(data.J, f, q), 1e-6);
  Eigen::MatrixXd wrong = data.J;
  wrong.col(3) *= -1;
  EXPECT_GT(JacobianError(wrong, f, q), 1e-3);
  wrong = data.J;
  wrong.col(5).swap(wrong.col(6));
  EXPECT_GT(JacobianError(wrong, f, q), 1e-3);
}

TEST(KinematicsTest, WorldFrameAndBadInput) {
  RobotModel model = RobotModel::Shipped("sawyer");
  RobotData data(model);
  ForwardKinematics(model, &data, model.Home());
  const Isometry3 X_BT = ToolPose(model, data);
  model.X_WB = YawPose(-0.75, 0.2, 0.1, 0.3);
  ForwardKinematics(model, &data, model.Home());
  EXPECT_TRUE(ToolPose(model, data).isApprox(model.X_WB * X_BT, 1e-12));
  EXPECT_TRUE(data.X_WL[model.root_link()].isApprox(model.X_WB));
  EXPECT_THROW(ForwardKinematics(model, &data, Eigen::VectorXd::Zero(6)), InputError);
  // Joint quantities: fixed joints have zero axes; axis_W of right_j0 is the base z.
  EXPECT_TRUE(data.axis_W[model.actuated()[0]].isApprox(model.X_WB.linear().col(2)));
  EXPECT_TRUE(data.axis_W[model.links()[model.LinkIndex("pedestal")].parent_joint].isZero());
}

// ---- peer: Orocos KDL ------------------------------------------------------------------------------------

struct KdlChain {
  int link;
  KDL::Chain chain;
};

TEST(KdlPeerTest, FkAndJacobiansMatchKdl) {
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_ERROR);  // KDL's root-inertia warning
  for (const char* name : kRobots) {
    const RobotModel model = RobotModel::Shipped(name);
    KDL::Tree tree;
    ASSERT_TRUE(kdl_parser::treeFromString(RobotModel::ShippedUrdf(name), tree)) << name;
    const std::string root = model.links()[model.root_link()].name;
    std::vector<KdlChain> chains;
    std::vector<int> links = {model.tool_link(), model.wrist_camera_link(), model.LinkIndex("right_finger")};
    for (const KeyPoint& k : model.keypoints()) links.push_back(k.link);
    for (int link : links) {
      KdlChain c{link, {}};
      ASSERT_TRUE(tree.getChain(root, model.links()[link].name, c.chain)) << model.links()[link].name;
      ASSERT_EQ(static_cast<size_t>(c.chain.getNrOfJoints()), model.support_joints(link).size());
      chains.push_back(c);
    }
    RobotData data(model);
    Rng rng({7, 5});
    double fk_error = 0, jac_error = 0;
    for (int trial = 0; trial < 1000; ++trial) {
      const Eigen::VectorXd q = RandomQ(model, rng);
      ForwardKinematics(model, &data, q);
      for (const KdlChain& c : chains) {
        const std::vector<int>& support = model.support_joints(c.link);
        KDL::JntArray q_chain(c.chain.getNrOfJoints());
        for (size_t i = 0; i < support.size(); ++i) q_chain(i) = q[model.joints()[support[i]].q_index];
        KDL::Frame frame;
        KDL::ChainFkSolverPos_recursive(c.chain).JntToCart(q_chain, frame);
        KDL::Jacobian jac(c.chain.getNrOfJoints());
        KDL::ChainJntToJacSolver(c.chain).JntToJac(q_chain, jac);
        const Isometry3& X = data.X_WL[c.link];
        for (int r = 0; r < 3; ++r) {
          fk_error = std::max(fk_error, std::abs(X.translation()[r] - frame.p(r)));
          for (int s = 0; s < 3; ++s)
            fk_error = std::max(fk_error, std::abs(X.linear()(r, s) - frame.M(r, s)));
        }
        // KDL's reference point is the tip origin, expressed in the base: ours with p_L = 0 (X_WB =
        // identity).
        PointJacobian(model, data, c.link, Vec3::Zero(), &data.J);
        Eigen::MatrixXd ours = data.J;
        for (size_t i = 0; i < support.size(); ++i) {
          const int col = model.joints()[support[i]].q_index;
          jac_error = std::max(
              jac_error, (ours.col(col) - jac.data.col(static_cast<Eigen::Index>(i))).cwiseAbs().maxCoeff());
          ours.col(col).setZero();
        }
        EXPECT_TRUE(ours.isZero(0.0));  // columns of joints that do not move the link
      }
    }
    EXPECT_LT(fk_error, 1e-9) << name;
    EXPECT_LT(jac_error, 1e-9) << name;
  }
}

// ---- inverse kinematics
// ------------------------------------------------------------------------------------

TEST(IkTest, ConvergesToReachablePoses) {
  for (const char* name : kRobots) {
    const RobotModel model = RobotModel::Shipped(name);
    RobotData data(model);
    Rng rng({7, 6});
    int converged = 0;
    const int trials = 25;
    for (int trial = 0; trial < trials; ++trial) {
      ForwardKinematics(model, &data, RandomQ(model, rng));
      const Isometry3 target = ToolPose(model, data);
      const IkResult r =
          SolveIk(model, &data, model.tool_link(), Isometry3::Identity(), target, model.Home(), rng);
      EXPECT_TRUE(model.WithinLimits(r.q, 1e-12)) << name;
      if (r.status != IkStatus::Converged) continue;
      ++converged;
      ForwardKinematics(model, &data, r.q);
      const Isometry3 X = ToolPose(model, data);
      EXPECT_LT((X.translation() - target.translation()).norm(), 1e-4) << name;
      EXPECT_LT(Eigen::AngleAxisd(X.linear() * target.linear().transpose()).angle(), 1e-3) << name;
      EXPECT_NEAR(r.position_error, (X.translation() - target.translation()).norm(), 1e-12);
    }
    EXPECT_GE(converged, trials - 1) << name;
  }
}

TEST(IkTest, PositionOnlyAndFreeRoll) {
  const RobotModel model = RobotModel::Shipped("sawyer");
  RobotData data(model);
  Rng rng({7, 7});
  ForwardKinematics(model, &data, RandomQ(model, rng));
  const Isometry3 target = WristCameraPose(model, data);
  IkOptions options;
  options.use_rotation = false;
  IkResult r = SolveIk(model, &data, model.wrist_camera_link(), Isometry3::Identity(), target, model.Home(),
                       rng, options);
  ASSERT_EQ(r.status, IkStatus::Converged) << ToString(r.status);
  EXPECT_LT((WristCameraPose(model, data).translation() - target.translation()).norm(), 1e-4);
  // Free roll: the optical axis matches, the roll about it may not.
  options = {};
  options.free_roll = true;
  Isometry3 rolled = target;
  rolled.linear() = target.linear() * Eigen::AngleAxisd(1.0, Vec3::UnitZ()).toRotationMatrix();
  r = SolveIk(model, &data, model.wrist_camera_link(), Isometry3::Identity(), rolled, model.Home(), rng,
              options);
  ASSERT_EQ(r.status, IkStatus::Converged) << ToString(r.status);
  const Isometry3 X = WristCameraPose(model, data);
  EXPECT_LT((X.translation() - target.translation()).norm(), 1e-4);
  EXPECT_GT(X.linear().col(2).dot(target.linear().col(2)), std::cos(1e-3));
}

TEST(IkTest, FarPoseIsNotConverged) {
  for (const char* name : kRobots) {
    const RobotModel model = RobotModel::Shipped(name);
    RobotData data(model);
    Rng rng({7, 8});
    const Isometry3 target = MakePose(Vec3(3.0, 0.0, 0.5));
    const IkResult r =
        SolveIk(model, &data, model.tool_link(), Isometry3::Identity(), target, model.Home(), rng);
    EXPECT_TRUE(r.status == IkStatus::Unreachable || r.status == IkStatus::MaxIterations)
        << ToString(r.status);
    EXPECT_GT(r.position_error, 1.5);
    EXPECT_TRUE(model.WithinLimits(r.q));
  }
}

TEST(IkTest, InvalidOptions) {
  const RobotModel model = RobotModel::Shipped("sawyer");
  RobotData data(model);
  Rng rng(1);
  IkOptions options;
  options.max_iterations = 0;
  std::string why;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("max_iterations"), std::string::npos);
  EXPECT_THROW(SolveIk(model, &data, model.tool_link(), Isometry3::Identity(), Isometry3::Identity(),
                       model.Home(), rng, options),
               InputError);
  EXPECT_THROW(SolveIk(model, &data, model.tool_link(), Isometry3::Identity(), Isometry3::Identity(),
                       Eigen::VectorXd::Zero(3), rng),
               InputError);
  EXPECT_STREQ(ToString(IkStatus::Unreachable), "unreachable");
}

// The symmetry behind `wts train --yaw-augmentation`: the shipped arms' first joint turns every key point
// about the base z axis. A base moved off the world origin or tilted breaks it, and the check says so.
TEST(FirstJointTurnsAboutBaseZ, TrueForTheShippedArmsFalseOffTheAxis) {
  for (const char* name : {"sawyer", "panda"}) {
    RobotModel model = RobotModel::Shipped(name);
    model.X_WB = Isometry3::Identity();
    EXPECT_TRUE(FirstJointTurnsAboutBaseZ(model)) << name;
    model.X_WB.translation() = Vec3(0.3, 0.0, 0.0);
    EXPECT_FALSE(FirstJointTurnsAboutBaseZ(model)) << name << " moved off the axis";
    model.X_WB = Isometry3::Identity();
    model.X_WB.linear() = Eigen::AngleAxisd(0.2, Vec3::UnitX()).toRotationMatrix();
    EXPECT_FALSE(FirstJointTurnsAboutBaseZ(model)) << name << " tilted";
  }
}

}  // namespace
}  // namespace wts
