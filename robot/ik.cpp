#include "robot/ik.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>

#include <Eigen/Cholesky>

#include "core/error.h"
#include "core/rng.h"

namespace wts {

const char* ToString(IkStatus status) {
  switch (status) {
    case IkStatus::Converged:
      return "converged";
    case IkStatus::MaxIterations:
      return "max_iterations";
    case IkStatus::JointLimits:
      return "joint_limits";
    case IkStatus::Unreachable:
      return "unreachable";
  }
  return "unknown";
}

bool IkOptions::IsValid(std::string* why) const {
  std::ostringstream msg;
  if (max_iterations <= 0) {
    msg << "max_iterations " << max_iterations << " must be positive";
  } else if (restarts < 0) {
    msg << "restarts " << restarts << " must be >= 0";
  } else if (!(position_tolerance > 0 && rotation_tolerance > 0)) {
    msg << "tolerances must be positive";
  } else if (!(damping > 0 && std::isfinite(damping))) {
    msg << "damping " << damping << " must be positive and finite";
  } else if (!(position_weight > 0 && rotation_weight > 0 && std::isfinite(position_weight) &&
               std::isfinite(rotation_weight))) {
    msg << "position_weight and rotation_weight must be positive and finite";
  } else {
    return true;
  }
  if (why) *why = msg.str();
  return false;
}

namespace {

struct IkProblem {
  const RobotModel& model;
  RobotData* data;
  int link;
  Isometry3 X_LF, X_WF_target;
  IkOptions options;
};

// Errors of the current FK state: e (6) = (position error; rotation error), both in W, such that a small
// step dq with J dq = e reduces them. Rotation: log map of R_target R^T; with free_roll the error rotates the
// frame's z onto the target's z (the component about z is zero).
struct PoseError {
  Eigen::Matrix<double, 6, 1> e = Eigen::Matrix<double, 6, 1>::Zero();
  double position = 0, rotation = 0;
};

PoseError ComputeError(const IkProblem& p) {
  PoseError out;
  const Isometry3 X_WF = p.data->X_WL[p.link] * p.X_LF;
  out.e.head<3>() = p.X_WF_target.translation() - X_WF.translation();
  out.position = out.e.head<3>().norm();
  if (p.options.free_roll) {
    const Vec3 z = X_WF.linear().col(2), z_target = p.X_WF_target.linear().col(2);
    const Vec3 c = z.cross(z_target);
    const double angle = std::atan2(c.norm(), z.dot(z_target));
    out.e.tail<3>() = c.norm() > 1e-15 ? Vec3(angle * c.normalized()) : Vec3(Vec3::Zero());
    if (c.norm() <= 1e-15 && z.dot(z_target) < 0) out.e.tail<3>() = std::numbers::pi * X_WF.linear().col(0);
  } else {
    const Eigen::AngleAxisd aa(p.X_WF_target.linear() * X_WF.linear().transpose());
    out.e.tail<3>() = aa.angle() * aa.axis();
  }
  out.rotation = out.e.tail<3>().norm();
  return out;
}

bool Converged(const IkProblem& p, const PoseError& err) {
  return err.position <= p.options.position_tolerance &&
         (!p.options.use_rotation || err.rotation <= p.options.rotation_tolerance);
}

// Weighted score for choosing the best attempt.
double Score(const IkProblem& p, const PoseError& err) {
  return p.options.position_weight * err.position +
         (p.options.use_rotation ? p.options.rotation_weight * err.rotation : 0.0);
}

// One damped least-squares descent from q (in place). Returns the final error.
PoseError Descend(const IkProblem& p, Eigen::VectorXd* q, int* iterations) {
  const RobotModel& model = p.model;
  const int nq = model.nq();
  const int rows = p.options.use_rotation ? 6 : 3;
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, nq);
  Eigen::MatrixXd A(rows, nq);
  Eigen::VectorXd b(rows);
  ForwardKinematics(model, p.data, *q);
  PoseError err = ComputeError(p);
  for (int it = 0; it < p.options.max_iterations && !Converged(p, err); ++it) {
    ++*iterations;
    PointJacobian(model, *p.data, p.link, p.X_LF.translation(), &J);
    A.topRows<3>() = p.options.position_weight * J.topRows<3>();
    b.head<3>() = p.options.position_weight * err.e.head<3>();
    if (rows == 6) {
      Eigen::Matrix3d P = Eigen::Matrix3d::Identity();
      if (p.options.free_roll) {  // only rotations that tilt z count
        const Vec3 z = (p.data->X_WL[p.link] * p.X_LF).linear().col(2);
        P -= z * z.transpose();
      }
      A.bottomRows<3>() = p.options.rotation_weight * P * J.bottomRows<3>();
      b.tail<3>() = p.options.rotation_weight * err.e.tail<3>();
    }
    // Levenberg-Marquardt step dq = A^T (A A^T + lambda I)^-1 b, lambda scaled by the squared error.
    const double lambda = p.options.damping * (b.squaredNorm() + 1e-6);
    Eigen::MatrixXd M = A * A.transpose();
    M.diagonal().array() += lambda;
    const Eigen::VectorXd dq = A.transpose() * M.ldlt().solve(b);
    const Eigen::VectorXd q_next = (*q + dq).cwiseMax(model.lower()).cwiseMin(model.upper());
    ForwardKinematics(model, p.data, q_next);
    const PoseError next = ComputeError(p);
    if ((q_next - *q).norm() < 1e-12) break;  // stuck (e.g. against the limits)
    *q = q_next;
    err = next;
  }
  return err;
}

// Upper bound on the distance from the first moving joint's origin to the frame origin: the distances between
// consecutive joint origins are fixed (each pair lies on one rigid link), plus prismatic travel.
double Reach(const IkProblem& p, Vec3* first_origin_W) {
  const std::vector<int>& support = p.model.support_joints(p.link);
  const Vec3 p_WF = p.data->X_WL[p.link] * p.X_LF.translation();
  if (support.empty()) {
    *first_origin_W = p_WF;
    return 0.0;
  }
  *first_origin_W = p.data->origin_W[support.front()];
  double reach = 0.0;
  for (size_t i = 0; i < support.size(); ++i) {
    const RobotJoint& joint = p.model.joints()[support[i]];
    const Vec3& next = i + 1 < support.size() ? p.data->origin_W[support[i + 1]] : p_WF;
    reach += (next - p.data->origin_W[support[i]]).norm();
    if (joint.type == JointType::Prismatic) reach += std::max(std::abs(joint.lower), std::abs(joint.upper));
  }
  return reach;
}

}  // namespace

IkResult SolveIk(const RobotModel& model, RobotData* data, int link, const Isometry3& X_LF,
                 const Isometry3& X_WF_target, const Eigen::VectorXd& q_seed, Rng& rng,
                 const IkOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("IkOptions: " + why);
  if (link < 0 || link >= static_cast<int>(model.links().size())) {
    throw InputError("SolveIk: link index " + std::to_string(link) + " out of range");
  }
  model.CheckConfiguration(q_seed);
  IkOptions opts = options;
  if (!opts.use_rotation) opts.free_roll = false;
  const IkProblem problem{model, data, link, X_LF, X_WF_target, opts};

  IkResult result;
  result.q = q_seed.cwiseMax(model.lower()).cwiseMin(model.upper());
  ForwardKinematics(model, data, result.q);
  Vec3 first_origin_W;
  const double reach = Reach(problem, &first_origin_W);
  PoseError best = ComputeError(problem);
  if ((X_WF_target.translation() - first_origin_W).norm() > reach + opts.position_tolerance) {
    result.status = IkStatus::Unreachable;
  } else {
    const int nq = model.nq();
    Eigen::VectorXd q(nq);
    double best_score = std::numeric_limits<double>::infinity();
    for (int attempt = 0; attempt <= opts.restarts; ++attempt) {
      if (attempt == 0) {
        q = result.q;
      } else {
        for (int i = 0; i < nq; ++i) q[i] = rng.Uniform(model.lower()[i], model.upper()[i]);
      }
      const PoseError err = Descend(problem, &q, &result.iterations);
      if (Score(problem, err) < best_score) {
        best_score = Score(problem, err);
        best = err;
        result.q = q;
      }
      if (Converged(problem, err)) break;
    }
    if (Converged(problem, best)) {
      result.status = IkStatus::Converged;
    } else {
      // Did the best attempt end pressed against a limit? Then the limits, not the iteration budget, stopped
      // it.
      const bool at_limit = ((result.q - model.lower()).array().abs() < 1e-9).any() ||
                            ((model.upper() - result.q).array().abs() < 1e-9).any();
      result.status = at_limit ? IkStatus::JointLimits : IkStatus::MaxIterations;
    }
  }
  ForwardKinematics(model, data, result.q);  // leave data at the returned solution
  result.position_error = best.position;
  result.rotation_error = opts.use_rotation ? best.rotation : 0.0;
  return result;
}

}  // namespace wts
