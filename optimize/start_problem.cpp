// The start-configuration problem's constraints and their Jacobians (see start_problem.h).
#include "optimize/start_problem.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "core/error.h"
#include "robot/collision.h"

namespace wts {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

bool Finite(double v) {
  return std::isfinite(v);
}

}  // namespace

const char* ToString(ClearanceAggregation aggregation) {
  switch (aggregation) {
    case ClearanceAggregation::PerPair:
      return "per_pair";
    case ClearanceAggregation::PerCuboidSoftMin:
      return "per_cuboid_softmin";
  }
  return "unknown";
}

const char* ToString(ConstraintKind kind) {
  switch (kind) {
    case ConstraintKind::Clearance:
      return "clearance";
    case ConstraintKind::SelfClearance:
      return "self_clearance";
    case ConstraintKind::CameraAngle:
      return "camera_angle";
    case ConstraintKind::CameraMinDistance:
      return "camera_min_distance";
    case ConstraintKind::CameraMaxDistance:
      return "camera_max_distance";
  }
  return "unknown";
}

StartProblemOptions StartProblemOptions::WithViewing(const ViewingOptions& viewing) {
  StartProblemOptions options;
  options.min_distance = viewing.min_distance;
  options.max_distance = viewing.max_distance;
  options.max_axis_angle_deg = viewing.max_axis_angle_deg;
  return options;
}

bool StartProblemOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(joint_margin >= 0 && Finite(joint_margin))) return fail("joint_margin must be finite and >= 0");
  if (!Finite(clearance_margin)) return fail("clearance_margin must be finite");
  if (!(softmin_temperature > 0 && Finite(softmin_temperature)))
    return fail("softmin_temperature must be > 0");
  if (!(sphere_overshoot > 0 && Finite(sphere_overshoot))) return fail("sphere_overshoot must be > 0");
  if (!Finite(self_clearance_margin)) return fail("self_clearance_margin must be finite");
  if (!(min_distance >= 0 && max_distance >= min_distance && Finite(max_distance)))
    return fail("camera distance range must be 0 <= min_distance <= max_distance");
  if (!(max_axis_angle_deg >= 0 && max_axis_angle_deg < 90))
    return fail("max_axis_angle_deg must be in [0, 90)");
  if (!(feasibility_tolerance > 0 && Finite(feasibility_tolerance)))
    return fail("feasibility_tolerance must be > 0");
  if (!(start_radius >= 0 && Finite(start_radius))) return fail("start_radius must be finite and >= 0");
  return true;
}

StartProblemData::StartProblemData(const StartProblem& problem)
    : robot(problem.model()),
      jacobian(6, problem.nq()),
      c(problem.num_constraints()),
      dc_dq(problem.num_constraints(), problem.nq()),
      score_grad(problem.nq()),
      sphere_distance(problem.spheres().spheres.size(), problem.cuboids().size()),
      sphere_gradient(3, problem.spheres().spheres.size() * problem.cuboids().size()),
      sphere_weight(problem.spheres().spheres.size(), problem.cuboids().size()),
      self_centre(3, problem.self_spheres().spheres.size()),
      self_jacobian(3 * problem.self_spheres().spheres.size(), problem.nq()),
      self_jacobian_ready(problem.self_spheres().spheres.size(), 0),
      q(problem.nq()) {
  self_distance.resize(problem.max_self_sphere_pairs());
  self_c.resize(static_cast<Eigen::Index>(problem.self_pairs().size()));
  self_dc.resize(static_cast<Eigen::Index>(problem.self_pairs().size()), problem.nq());
  self_weight.resize(static_cast<Eigen::Index>(problem.self_pairs().size()));
  self_offset = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(problem.self_pairs().size()));
  const int pairs = static_cast<int>(problem.spheres().links.size() * problem.cuboids().size());
  clearance.g.resize(pairs);
  clearance.sphere.resize(pairs);
  clearance.dg_dq.resize(pairs, problem.nq());
  c.setZero();
  dc_dq.setZero();
}

StartProblem::StartProblem(const RobotModel& model, const StartObjective& objective,
                           std::vector<Cuboid> cuboids, const Vec3& target_centroid_W,
                           const StartProblemOptions& options)
    : model_(&model),
      objective_(&objective),
      cuboids_(std::move(cuboids)),
      target_W_(target_centroid_W),
      options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw InputError("start problem options: " + why);
  if (!target_W_.allFinite()) throw InputError("start problem: the target centroid is not finite");
  for (size_t j = 0; j < cuboids_.size(); ++j) {
    const Cuboid& c = cuboids_[j];
    if (!c.X_WB.matrix().allFinite() || !c.half_extents.allFinite() || (c.half_extents.array() < 0).any())
      throw InputError("start problem: cuboid " + std::to_string(j) +
                       " has a non-finite pose or bad half extents");
  }
  const int nq = model.nq();
  lower_ = model.lower().array() + options_.joint_margin;
  upper_ = model.upper().array() - options_.joint_margin;
  for (int i = 0; i < nq; ++i) {
    if (!(lower_[i] < upper_[i]))
      throw InputError("start problem: joint " + model.joint_names()[i] + " range [" +
                       std::to_string(model.lower()[i]) + ", " + std::to_string(model.upper()[i]) +
                       "] is narrower than twice joint_margin " + std::to_string(options_.joint_margin));
  }
  spheres_ = ApproximateWithSpheres(model, options_.sphere_overshoot);
  const int n_links = static_cast<int>(spheres_.links.size());
  const int n_cuboids = static_cast<int>(cuboids_.size());
  if (options_.aggregation == ClearanceAggregation::PerPair) {
    for (int k = 0; k < n_links; ++k)
      for (int j = 0; j < n_cuboids; ++j) info_.push_back({ConstraintKind::Clearance, spheres_.links[k], j});
  } else {
    for (int j = 0; j < n_cuboids; ++j) info_.push_back({ConstraintKind::Clearance, -1, j});
  }
  if (options_.self_clearance) {
    self_spheres_ = ApproximateAllLinksWithSpheres(model, options_.sphere_overshoot);
    std::vector<char> allowed(model.links().size() * model.links().size(), 0);
    for (const auto& [a, b] : model.allowed_collisions())
      allowed[a * model.links().size() + b] = allowed[b * model.links().size() + a] = 1;
    const int n = static_cast<int>(self_spheres_.links.size());
    for (int ea = 0; ea < n; ++ea) {
      for (int eb = ea + 1; eb < n; ++eb) {
        const int a = self_spheres_.links[ea], b = self_spheres_.links[eb];
        if (allowed[a * model.links().size() + b] || ActuatedJointsBetween(model, a, b) < 3) continue;
        self_pairs_.push_back({a, b, ea, eb});
        if (!options_.self_single_row) info_.push_back({ConstraintKind::SelfClearance, a, -1, b});
        max_self_sphere_pairs_ =
            std::max(max_self_sphere_pairs_, self_spheres_.count[ea] * self_spheres_.count[eb]);
      }
    }
    if (options_.self_single_row && !self_pairs_.empty())
      info_.push_back({ConstraintKind::SelfClearance, -1, -1, -1});
  }
  if (options_.camera_constraints) {
    info_.push_back({ConstraintKind::CameraAngle, -1, -1});
    info_.push_back({ConstraintKind::CameraMinDistance, -1, -1});
    info_.push_back({ConstraintKind::CameraMaxDistance, -1, -1});
  }
  // The angle row is (cos(theta) - cos(theta_max)) / sin(theta_max) ~ theta_max - theta (rad) near the
  // boundary; below 1 degree the scale is frozen so that a zero max angle stays well defined.
  cos_max_ = std::cos(options_.max_axis_angle_deg * kDeg);
  sin_max_ = std::sin(std::max(options_.max_axis_angle_deg, 1.0) * kDeg);
}

std::string StartProblem::ConstraintName(int i) const {
  if (i < 0 || i >= num_constraints()) return "joint bounds";
  const ConstraintInfo& info = info_[i];
  switch (info.kind) {
    case ConstraintKind::Clearance:
      if (info.link >= 0)
        return "clearance " + model_->links()[info.link].name + " / cuboid " + std::to_string(info.cuboid);
      return "clearance robot / cuboid " + std::to_string(info.cuboid);
    case ConstraintKind::SelfClearance:
      if (info.link < 0) return "self clearance";
      return "self clearance " + model_->links()[info.link].name + " / " + model_->links()[info.other].name;
    case ConstraintKind::CameraAngle:
      return "camera angle";
    case ConstraintKind::CameraMinDistance:
      return "camera min distance";
    case ConstraintKind::CameraMaxDistance:
      return "camera max distance";
  }
  return "unknown";
}

double StartProblem::Score(const Eigen::VectorXd& q, bool with_gradient, StartProblemData* data) const {
  return objective_->Evaluate(q, with_gradient ? &data->score_grad : nullptr);
}

void StartProblem::EvaluateConstraints(const Eigen::VectorXd& q, bool with_jacobian,
                                       StartProblemData* data) const {
  ForwardKinematics(*model_, &data->robot, q);
  const int n_links = static_cast<int>(spheres_.links.size());
  const int n_cuboids = static_cast<int>(cuboids_.size());
  int row = 0;
  if (n_cuboids > 0 && options_.aggregation == ClearanceAggregation::PerPair) {
    ComputeClearance(*model_, data->robot, spheres_, cuboids_, with_jacobian, &data->clearance,
                     &data->jacobian);
    const Eigen::VectorXd& g = data->clearance.g;  // (n_links * n_cuboids), entry k * n_cuboids + j
    {
      for (int k = 0; k < n_links; ++k) {
        for (int j = 0; j < n_cuboids; ++j, ++row) {
          const int pair = k * n_cuboids + j;
          data->c[row] = g[pair] - options_.clearance_margin;
          if (with_jacobian) data->dc_dq.row(row) = data->clearance.dg_dq.row(pair);  // dc/dq = dg/dq
        }
      }
    }
  }
  if (n_cuboids > 0 && options_.aggregation == ClearanceAggregation::PerCuboidSoftMin) {
    // Over every sphere s of every moving link: d_sj = SDF_j(c_s(q)) - r_s, then per cuboid j
    //   softmin_s d_sj = m - tau log sum_s exp(-(d_sj - m) / tau),  m = min_s d_sj (stable form);
    //   d softmin / d d_sj = w_sj = exp(-(d_sj - m) / tau) / sum (softmax weights of -d / tau);
    //   d d_sj / dq = grad SDF_j(c_s)^T J_p(c_s)   (J_p: linear rows of the sphere centre's point Jacobian),
    // so d c_j / dq = sum_s w_sj grad SDF_j(c_s)^T J_p(c_s). Smooth wherever the spheres are outside the
    // cuboids (the box SDF is C1 outside), unlike a hard min whose minimiser switches.
    const std::vector<LinkSphere>& spheres = spheres_.spheres;
    const int n_spheres = static_cast<int>(spheres.size());
    const double tau = options_.softmin_temperature;
    Eigen::MatrixXd& d = data->sphere_distance;      // (n_spheres, n_cuboids)
    Eigen::Matrix3Xd& grad = data->sphere_gradient;  // (3, n_spheres * n_cuboids), column s * n_cuboids + j
    Vec3 gradient;
    for (int s = 0; s < n_spheres; ++s) {
      const Vec3 c_W = data->robot.X_WL[spheres[s].link] * spheres[s].centre_L;
      for (int j = 0; j < n_cuboids; ++j) {
        d(s, j) = CuboidSignedDistance(cuboids_[j], c_W, &gradient) - spheres[s].radius;
        grad.col(s * n_cuboids + j) = gradient;
      }
    }
    Eigen::MatrixXd& w = data->sphere_weight;  // (n_spheres, n_cuboids) normalised softmin weights
    for (int j = 0; j < n_cuboids; ++j, ++row) {
      const double m = d.col(j).minCoeff();
      w.col(j) = (-(d.col(j).array() - m) / tau).exp();
      const double sum = w.col(j).sum();
      w.col(j) /= sum;
      data->c[row] = m - tau * std::log(sum) - options_.clearance_margin;
    }
    if (with_jacobian) {
      const int first = row - n_cuboids;
      data->dc_dq.middleRows(first, n_cuboids).setZero();
      for (int s = 0; s < n_spheres; ++s) {
        if (w.row(s).maxCoeff() == 0.0) continue;  // underflowed for every cuboid (d_sj - m > ~745 tau)
        PointJacobian(*model_, data->robot, spheres[s].link, spheres[s].centre_L, &data->jacobian);
        for (int j = 0; j < n_cuboids; ++j) {
          if (w(s, j) == 0.0) continue;
          data->dc_dq.row(first + j).noalias() +=
              w(s, j) * (grad.col(s * n_cuboids + j).transpose() * data->jacobian.topRows<3>());
        }
      }
    }
  }
  if (!self_pairs_.empty()) row = AddSelfRows(with_jacobian, row, data);
  if (options_.camera_constraints) AddCameraRows(q, with_jacobian, row, data);
}

void StartProblem::BeginRun(const Eigen::VectorXd& q_start, StartProblemData* data) const {
  data->self_offset.setZero();
  if (self_pairs_.empty()) return;
  ForwardKinematics(*model_, &data->robot, Clamp(q_start));
  AddSelfRows(false, 0, data, /*rows_out=*/false);  // the pair values at the start, no offset yet
  // A pair already inside its margin at the start gets the margin again as room (the start is then that far
  // inside the row, not on it: an interior-point solver starts from the interior).
  const double margin = options_.self_clearance_margin;
  for (Eigen::Index k = 0; k < data->self_c.size(); ++k)
    data->self_offset[k] = data->self_c[k] < 0.0 ? data->self_c[k] - margin : 0.0;
}

int StartProblem::AddSelfRows(bool with_jacobian, int row, StartProblemData* data, bool rows_out) const {
  // Per pair (a, b), over the sphere pairs (i of a, j of b): d_ij = |c_i - c_j| - r_i - r_j, then
  //   c = softmin_ij d_ij - margin,  softmin = m - tau log sum exp(-(d_ij - m) / tau),  m = min d_ij;
  //   d c / dq = sum_ij w_ij u_ij^T (J_i - J_j),  u_ij = (c_i - c_j) / |c_i - c_j|,  w = softmax(-d / tau)
  // (J: the linear rows of a sphere centre's point Jacobian; zero for a fixed link's).
  const std::vector<LinkSphere>& spheres = self_spheres_.spheres;
  const int n_spheres = static_cast<int>(spheres.size());
  for (int s = 0; s < n_spheres; ++s)
    data->self_centre.col(s) = data->robot.X_WL[spheres[s].link] * spheres[s].centre_L;
  // A sphere's Jacobian is computed when a pair first needs it: the softmin weights concentrate on the
  // nearest sphere pairs, and weights below kSelfWeightFloor (which move a row's gradient by less than that,
  // relatively) are skipped.
  constexpr double kSelfWeightFloor = 1e-12;
  std::fill(data->self_jacobian_ready.begin(), data->self_jacobian_ready.end(), 0);
  auto sphere_jacobian = [&](int s) {
    if (!data->self_jacobian_ready[s]) {
      PointJacobian(*model_, data->robot, spheres[s].link, spheres[s].centre_L, &data->jacobian);
      data->self_jacobian.middleRows(3 * s, 3) = data->jacobian.topRows<3>();
      data->self_jacobian_ready[s] = 1;
    }
    return data->self_jacobian.middleRows(3 * s, 3);
  };
  const double tau = options_.softmin_temperature;
  Eigen::VectorXd& d = data->self_distance;
  for (const SelfPair& pair : self_pairs_) {
    const int fa = self_spheres_.first[pair.entry_a], na = self_spheres_.count[pair.entry_a];
    const int fb = self_spheres_.first[pair.entry_b], nb = self_spheres_.count[pair.entry_b];
    for (int i = 0; i < na; ++i)
      for (int j = 0; j < nb; ++j)
        d[i * nb + j] = (data->self_centre.col(fa + i) - data->self_centre.col(fb + j)).norm() -
                        spheres[fa + i].radius - spheres[fb + j].radius;
    const int n = na * nb;
    const double m = d.head(n).minCoeff();
    d.head(n) = (-(d.head(n).array() - m) / tau).exp();  // unnormalised weights from here on
    const double sum = d.head(n).sum();
    const int k = static_cast<int>(&pair - self_pairs_.data());
    data->self_c[k] = m - tau * std::log(sum) - options_.self_clearance_margin - data->self_offset[k];
    if (with_jacobian) {
      auto out = data->self_dc.row(k);
      out.setZero();
      for (int i = 0; i < na; ++i) {
        for (int j = 0; j < nb; ++j) {
          const double w = d[i * nb + j] / sum;
          if (w < kSelfWeightFloor) continue;
          const Vec3 delta = data->self_centre.col(fa + i) - data->self_centre.col(fb + j);
          const double len = delta.norm();
          if (len == 0.0) continue;  // coincident centres: no direction (a measure-zero set)
          out.noalias() += (w / len) * (delta.transpose() * sphere_jacobian(fa + i));
          out.noalias() -= (w / len) * (delta.transpose() * sphere_jacobian(fb + j));
        }
      }
    }
  }
  const int n_pairs = static_cast<int>(self_pairs_.size());
  if (!rows_out) return row;
  if (!options_.self_single_row) {
    data->c.segment(row, n_pairs) = data->self_c;
    if (with_jacobian) data->dc_dq.middleRows(row, n_pairs) = data->self_dc;
    return row + n_pairs;
  }
  // One row: the softmin over every sphere pair of every link pair, i.e. over the pair rows (c_k + margin)
  // with the same tau: c = softmin_k(c_k + margin) - margin, dc/dq = sum_k w_k dc_k/dq.
  const double margin = options_.self_clearance_margin;
  const double m = data->self_c.minCoeff() + margin;
  Eigen::VectorXd& w = data->self_weight;
  w = (-(data->self_c.array() + margin - m) / tau).exp();
  const double sum = w.sum();
  data->c[row] = m - tau * std::log(sum) - margin;
  if (with_jacobian) data->dc_dq.row(row).noalias() = (w / sum).transpose() * data->self_dc;
  return row + 1;
}

void StartProblem::AddCameraRows(const Eigen::VectorXd& q, bool with_jacobian, int row,
                                 StartProblemData* data) const {
  // Camera frame C from FK: p_WC its origin, z_W its optical axis (frame z, as in EvaluateView).
  const int cam = model_->RequiredWristCamera();
  const Isometry3& X_WC = data->robot.X_WL[cam];
  const Vec3 p_WC = X_WC.translation();
  const Vec3 z_W = X_WC.linear().col(2);
  const Vec3 v_W = target_W_ - p_WC;            // camera -> centroid
  const double d = std::max(v_W.norm(), 1e-9);  // distance (m)
  const double zv = z_W.dot(v_W);
  const double cos_theta = zv / d;
  data->c[row] = (cos_theta - cos_max_) / sin_max_;
  data->c[row + 1] = d - options_.min_distance;
  data->c[row + 2] = options_.max_distance - d;
  if (!with_jacobian) return;
  PointJacobian(*model_, data->robot, cam, Vec3::Zero(), &data->jacobian);
  const auto Jv = data->jacobian.topRows<3>();  // (3, nq) d p_WC / dq
  const auto Jw =
      data->jacobian.bottomRows<3>();  // (3, nq) angular velocity columns: d z_W / dq_i = w_i x z_W
  // dv/dq = -Jv;  dd/dq = (v/d)^T dv/dq;
  // d(z.v)/dq_i = (w_i x z).v + z.dv_i = w_i.(z x v) - z.Jv_i;
  // d cos/dq = d(z.v)/dq / d - (z.v) / d^2 * dd/dq.
  // Written straight into the rows (no temporaries): row + 1 holds dd/dq, row the angle's derivative.
  auto dd = data->dc_dq.row(row + 1);  // (1, nq)
  auto dcos = data->dc_dq.row(row);    // (1, nq)
  dd.noalias() = -(v_W / d).transpose() * Jv;
  dcos.noalias() = z_W.cross(v_W).transpose() * Jw;    // d(z.v)/dq, first term
  dcos.noalias() -= z_W.transpose() * Jv;              //           second term
  dcos = (dcos / d - (zv / (d * d)) * dd) / sin_max_;  // coefficient-wise: no aliasing
  data->dc_dq.row(row + 2) = -dd;
  (void)q;
}

double StartProblem::MaxViolation(const Eigen::VectorXd& q, const StartProblemData& data, int* worst) const {
  double v = 0.0;
  int w = -1;
  for (int i = 0; i < num_constraints(); ++i) {
    if (!(data.c[i] >= -v)) {  // also catches NaN
      v = std::isnan(data.c[i]) ? std::numeric_limits<double>::infinity() : -data.c[i];
      w = i;
    }
  }
  for (int i = 0; i < nq(); ++i) {
    const double excess = std::max(lower_[i] - q[i], q[i] - upper_[i]);
    if (excess > v || std::isnan(q[i])) {
      v = std::isnan(q[i]) ? std::numeric_limits<double>::infinity() : excess;
      w = -1;
    }
  }
  if (worst) *worst = w;
  return v;
}

Eigen::VectorXd StartProblem::Clamp(const Eigen::VectorXd& q) const {
  return q.cwiseMax(lower_).cwiseMin(upper_);
}

void StartProblem::StartBounds(const Eigen::VectorXd& q_start, Eigen::VectorXd* lower,
                               Eigen::VectorXd* upper) const {
  *lower = lower_;
  *upper = upper_;
  const double r = options_.start_radius;
  if (r <= 0) return;
  const Eigen::VectorXd q = Clamp(q_start);
  *lower = lower->cwiseMax((q.array() - r).matrix());
  *upper = upper->cwiseMin((q.array() + r).matrix());
}

void StartProblem::CheckStart(const Eigen::VectorXd& q, const std::string& what) const {
  if (q.size() != nq())
    throw InputError(what + ": expected " + std::to_string(nq()) + " joint values, got " +
                     std::to_string(q.size()));
  for (int i = 0; i < q.size(); ++i) {
    if (!std::isfinite(q[i])) {
      std::ostringstream s;
      s << what << ": joint " << model_->joint_names()[i] << " value is " << q[i];
      throw InputError(s.str());
    }
  }
}

}  // namespace wts
