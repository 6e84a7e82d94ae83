// Scripted a priori skills (see skill.h).
#include "sim/skill.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>
#include <utility>

#include <Eigen/Geometry>

#include "core/error.h"

namespace wts {
namespace {

// Rotation vector of R (axis * angle), angle in [0, pi].
Vec3 RotationVector(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

// Proportional pose servo with speed caps; the linear speed never drops below min(error * rate, floor) so the
// final approach ends in finite time.
Vec6 Servo(const Isometry3& X_WT, const Isometry3& X_WG, const ScriptedSkillOptions& o, double rate) {
  Vec6 twist;
  const Vec3 e = X_WG.translation() - X_WT.translation();
  const double d = e.norm();
  double speed = std::clamp(o.gain * d, std::min(d * rate, 0.03), o.max_speed);
  twist.head<3>() = d > 1e-12 ? Vec3(e / d * speed) : Vec3::Zero();
  const Vec3 r = RotationVector(X_WG.linear() * X_WT.linear().transpose());
  const double a = r.norm();
  const double w = std::clamp(o.gain * a, std::min(a * rate, 0.15), o.max_angular_speed);
  twist.tail<3>() = a > 1e-12 ? Vec3(r / a * w) : Vec3::Zero();
  return twist;
}

bool Reached(const Isometry3& X_WT, const Isometry3& X_WG, double pos_tol, double rot_tol) {
  return (X_WG.translation() - X_WT.translation()).norm() <= pos_tol &&
         RotationVector(X_WG.linear() * X_WT.linear().transpose()).norm() <= rot_tol;
}

// Of the rotations with columns (x, y, z) and (-x, -y, z), the one nearer to R.
Mat3 NearerFlip(const Mat3& candidate, const Mat3& R) {
  Mat3 flipped = candidate;
  flipped.col(0) = -candidate.col(0);
  flipped.col(1) = -candidate.col(1);
  const double a = RotationVector(candidate * R.transpose()).norm();
  const double b = RotationVector(flipped * R.transpose()).norm();
  return a <= b ? candidate : flipped;
}

// Near the goal but no longer getting nearer (a joint at its limit, a singular wrist): a learned skill would
// act there. Fires when, within stall_position / stall_rotation of the goal, the error has not shrunk by
// 1 mm or 0.01 rad for stall_time.
class StallDetector {
 public:
  void Reset() { best_pos_ = best_rot_ = std::numeric_limits<double>::infinity(), since_ = 0; }
  bool Stalled(const Isometry3& X_WT, const Isometry3& X_WG, double time, const ScriptedSkillOptions& o);

 private:
  double best_pos_ = std::numeric_limits<double>::infinity(), best_rot_ = best_pos_, since_ = 0;
};

constexpr double kRate = 30.0;  // the skills' nominal control rate (for the final-approach speed floor)

// Segmentation noise puts target labels on background pixels at the silhouette (far behind the target) and
// depth noise scatters points: keep the points within `radius` of the coordinate-wise median.
void RobustInliers(const std::vector<Eigen::Vector3f>& in, double radius, std::vector<Eigen::Vector3f>* out) {
  out->clear();
  if (in.empty()) return;
  std::vector<float> c(in.size());
  Eigen::Vector3f median;
  for (int k = 0; k < 3; ++k) {
    for (size_t i = 0; i < in.size(); ++i) c[i] = in[i][k];
    std::nth_element(c.begin(), c.begin() + static_cast<long>(c.size() / 2), c.end());
    median[k] = c[c.size() / 2];
  }
  const float r2 = static_cast<float>(radius * radius);
  for (const auto& p : in)
    if ((p - median).squaredNorm() <= r2) out->push_back(p);
}

double NearestFrom(const std::vector<Eigen::Vector3f>& pts, const Vec3& c) {
  double best = std::numeric_limits<double>::infinity();
  const Eigen::Vector3f cf = c.cast<float>();
  for (const auto& p : pts) best = std::min(best, static_cast<double>((p - cf).squaredNorm()));
  return std::sqrt(best);
}

// Robust extent of values: the [q, 1 - q] quantile range.
std::pair<double, double> Extent(std::vector<double>* v, double q) {
  const size_t n = v->size();
  const size_t lo = static_cast<size_t>(q * (n - 1)), hi = static_cast<size_t>((1 - q) * (n - 1));
  std::nth_element(v->begin(), v->begin() + static_cast<long>(lo), v->end());
  const double a = (*v)[lo];
  std::nth_element(v->begin(), v->begin() + static_cast<long>(hi), v->end());
  return {a, (*v)[hi]};
}

bool StallDetector::Stalled(const Isometry3& X_WT, const Isometry3& X_WG, double time,
                            const ScriptedSkillOptions& o) {
  const double pos = (X_WG.translation() - X_WT.translation()).norm();
  const double rot = RotationVector(X_WG.linear() * X_WT.linear().transpose()).norm();
  if (pos < best_pos_ - 0.001 || rot < best_rot_ - 0.01) {
    best_pos_ = std::min(best_pos_, pos);
    best_rot_ = std::min(best_rot_, rot);
    since_ = time;
    return false;
  }
  return pos <= o.stall_position && rot <= o.stall_rotation && time - since_ >= o.stall_time;
}

// What both scripted skills share: the target estimate, updated from the wrist view until the target comes
// within freeze_distance of the camera, and giving up when the target is never seen.
class ScriptedSkill : public Skill {
 protected:
  explicit ScriptedSkill(const ScriptedSkillOptions& o) : o_(o) {}
  virtual void Estimate(const std::vector<Eigen::Vector3f>& raw, const Isometry3& X_WT) = 0;

  void ResetTracking() {
    seen_ = false;
    frozen_ = false;
    stall_.Reset();
  }
  // Updates the estimate; false (with *act set) while there is none yet to act on.
  bool Track(const SkillObservation& obs, SkillAction* act) {
    const auto& pts = *obs.target_points_W;
    if (!frozen_ && static_cast<int>(pts.size()) >= o_.min_points) {
      Estimate(pts, obs.X_WT);
      if (seen_ && NearestFrom(pts, obs.X_WC.translation()) < o_.freeze_distance) frozen_ = true;
    }
    if (seen_) return true;
    if (obs.time >= o_.max_blind_time) {
      act->give_up = true;
      act->reason = "target_not_visible";
    }
    return false;
  }
  // Robust [q, 1 - q] extent of the points along an axis.
  std::pair<double, double> ExtentAlong(const std::vector<Eigen::Vector3f>& pts, const Vec3& axis, double q) {
    proj_.resize(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) proj_[i] = axis.dot(pts[i].cast<double>());
    return Extent(&proj_, q);
  }

  ScriptedSkillOptions o_;
  bool seen_ = false, frozen_ = false;
  StallDetector stall_;
  std::vector<Eigen::Vector3f> pts_;  // scratch: inliers
  std::vector<double> proj_;          // scratch: projections
};

// ---- grasp ------------------------------------------------------------------------------------------------
class ScriptedGrasp final : public ScriptedSkill {
 public:
  explicit ScriptedGrasp(const ScriptedSkillOptions& o) : ScriptedSkill(o) {}
  std::string Name() const override { return "grasp"; }
  void Reset() override {
    ResetTracking();
    at_pregrasp_ = false;
    have_axis_ = false;
    pre_stall_.Reset();
  }

  SkillAction Act(const SkillObservation& obs) override {
    SkillAction act;
    if (!Track(obs, &act)) return act;
    if (at_pregrasp_)
      frozen_ = true;  // the final approach is blind (the goal is fixed from the pre-grasp on)
    Isometry3 pre = goal_;
    pre.translation() -= o_.pregrasp_distance * goal_.linear().col(2);
    if (!at_pregrasp_ &&
        (Reached(obs.X_WT, pre, 0.01, 0.08) || pre_stall_.Stalled(obs.X_WT, pre, obs.time, o_))) {
      if (too_wide_) {  // seen from close by, still wider than the stroke
        act.give_up = true;
        act.reason = "target_too_wide";
        return act;
      }
      at_pregrasp_ = true;
    }
    const Isometry3& target = at_pregrasp_ ? goal_ : pre;
    if (at_pregrasp_ && (Reached(obs.X_WT, goal_, o_.position_tolerance, o_.rotation_tolerance) ||
                         stall_.Stalled(obs.X_WT, goal_, obs.time, o_))) {
      act.gripper = GripperCommand::Close;
      return act;
    }
    act.twist_W = Servo(obs.X_WT, target, o_, kRate);
    return act;
  }

 private:
  // Closing axis normal to d where the visible target is narrowest; horizontal preferred (a tilted axis puts
  // a finger nearer the support), and near the previous choice (no flip-flopping). *width: its extent.
  Vec3 BestAxis(const std::vector<Eigen::Vector3f>& pts, const Vec3& d, double usable, double* width_out) {
    const Vec3 helper = std::abs(d.z()) < 0.95 ? Vec3::UnitZ() : Vec3::UnitX();
    const Vec3 u = d.cross(helper).normalized(), v = d.cross(u);
    double best_score = std::numeric_limits<double>::infinity(), best_width = 0;
    Vec3 best_axis = u;
    for (int k = 0; k < o_.closing_axis_samples; ++k) {
      const double phi = std::numbers::pi * k / o_.closing_axis_samples;
      const Vec3 a = std::cos(phi) * u + std::sin(phi) * v;
      const auto [lo, hi] = ExtentAlong(pts, a, 0.04);
      const double width = hi - lo;
      double score = width + 0.03 * std::abs(a.z());
      if (have_axis_) score += 0.01 * (1.0 - std::abs(a.dot(axis_)));
      if (width > usable) score += 10.0;
      if (score < best_score) best_score = score, best_axis = a, best_width = width;
    }
    *width_out = best_width;
    return best_axis;
  }

  void Estimate(const std::vector<Eigen::Vector3f>& raw, const Isometry3& X_WT) override {
    RobustInliers(raw, 0.15, &pts_);
    const auto& pts = pts_;
    if (static_cast<int>(pts.size()) < o_.min_points) return;
    const double n = static_cast<double>(pts.size());
    Vec3 centroid = Vec3::Zero();
    for (const auto& p : pts) centroid += p.cast<double>();
    centroid /= n;
    const double usable = o_.max_opening - 2.0 * o_.width_clearance;
    if (!seen_) {  // the viewing direction the skill starts with: the approach is chosen around it
      const Vec3 to = centroid - X_WT.translation();
      view_ = to.norm() > 1e-6 ? Vec3(to.normalized()) : Vec3(X_WT.linear().col(2));
      // Tall targets (bottles) seen steeply from above would be grasped by the neck and shoulder, where the
      // pads meet a cone and squeeze the target out: approach them no steeper than max_tall_elevation.
      const auto [zlo, zhi] = ExtentAlong(pts, Vec3::UnitZ(), 0.04);
      const Vec3 h(view_.x(), view_.y(), 0);
      const double elevation = std::asin(std::clamp(-view_.z(), -1.0, 1.0));
      if (zhi - zlo > o_.tall_height && elevation > o_.max_tall_elevation && h.norm() > 1e-3)
        view_ = std::cos(o_.max_tall_elevation) * h.normalized() -
                std::sin(o_.max_tall_elevation) * Vec3::UnitZ();
      seen_ = true;
    }
    // Closing axis: horizontal, across the narrow side of the visible footprint's minimum-area rectangle (a
    // box's face normal); for round footprints, across the view. The approach is the view turned about the
    // vertical just enough to be normal to that axis; if nothing fits the stroke that way, tilted towards
    // top-down (approach_tilt_step steps up to max_approach_tilt) with the closing axis searched normal to
    // it.
    double width = 0;
    Vec3 axis = Vec3::UnitY();
    {
      double best_area = std::numeric_limits<double>::infinity(), w1 = 0, w2 = 0;
      Vec3 u1 = Vec3::UnitX(), u2 = Vec3::UnitY();
      for (int k = 0; k < 30; ++k) {
        const double th = 0.5 * std::numbers::pi * k / 30;
        const Vec3 e1(std::cos(th), std::sin(th), 0), e2(-std::sin(th), std::cos(th), 0);
        const auto r1 = ExtentAlong(pts, e1, 0.04), r2 = ExtentAlong(pts, e2, 0.04);
        const double a1 = r1.second - r1.first, a2 = r2.second - r2.first;
        if (a1 * a2 < best_area) best_area = a1 * a2, w1 = a1, w2 = a2, u1 = e1, u2 = e2;
      }
      Vec3 h_view = Vec3(view_.x(), view_.y(), 0).cross(Vec3::UnitZ());
      const bool vertical_view = h_view.norm() < 1e-3;
      if (vertical_view) h_view = u1;
      h_view.normalize();
      struct Candidate {
        Vec3 h;
        double w;
      };
      std::vector<Candidate> candidates;
      const auto rv = ExtentAlong(pts, h_view, 0.04);
      if (std::max(w1, w2) < 1.15 * std::min(w1, w2)) candidates.push_back({h_view, rv.second - rv.first});
      candidates.push_back({u1, w1});
      candidates.push_back({u2, w2});
      double best_cost = std::numeric_limits<double>::infinity();
      for (const Candidate& c : candidates) {
        Vec3 d = view_ - view_.dot(c.h) * c.h;
        if (d.norm() < 1e-6) continue;
        d.normalize();
        const double cost = std::acos(std::clamp(d.dot(view_), -1.0, 1.0)) + (c.w > usable ? 10.0 : 0.0);
        if (cost < best_cost) best_cost = cost, approach_ = d, axis = c.h, width = c.w;
      }
    }
    if (width > usable) {
      const double down = std::acos(std::clamp(-view_.z(), -1.0, 1.0));
      double best = std::numeric_limits<double>::infinity();
      Vec3 best_d = approach_, best_axis = axis;
      for (double tilt = 0; tilt <= o_.max_approach_tilt + 1e-9; tilt += o_.approach_tilt_step) {
        const double t = std::min(tilt, down);
        const Vec3 rot_axis = view_.cross(-Vec3::UnitZ());
        const Vec3 d_t =
            rot_axis.norm() < 1e-6 ? view_ : Vec3(Eigen::AngleAxisd(t, rot_axis.normalized()) * view_);
        double w = 0;
        const Vec3 a_t = BestAxis(pts, d_t, usable, &w);
        if (w < best) best = w, best_d = d_t, best_axis = a_t;
        if (w <= usable || t >= down) break;
      }
      approach_ = best_d, axis = best_axis, width = best;
    }
    const Vec3 d = approach_;
    auto extent = [&](const Vec3& ax) { return ExtentAlong(pts, ax, 0.04); };
    axis_ = axis;
    have_axis_ = true;
    too_wide_ = width > usable;
    const Vec3 a = axis_, b = a.cross(d);
    // Lateral centre: mid-extent across a; across b, where the target is widest along a. Depth: where the
    // pads' footprint around that line meets the visible surface (its near quantile), plus finger_reach, as
    // long as the palm stays clear of the surface ahead of it.
    const auto [alo, ahi] = extent(a);
    const auto [blo, bhi] = extent(b);
    const double ca = 0.5 * (alo + ahi);
    // Along b (the pads' width), centre the pads on where the target is widest across a (the points nearest
    // each extreme along a), so that each pad's face, not its edge, meets the target there.
    double cb = 0.5 * (blo + bhi);
    {
      double sum[2] = {0, 0};
      int count[2] = {0, 0};
      for (const auto& p : pts) {
        const Vec3 q = p.cast<double>();
        const double s = a.dot(q);
        const int side = s <= alo + o_.extreme_band ? 0 : (s >= ahi - o_.extreme_band ? 1 : -1);
        if (side < 0) continue;
        sum[side] += b.dot(q);
        ++count[side];
      }
      if (count[0] > 0 && count[1] > 0)
        cb = std::clamp(0.5 * (sum[0] / count[0] + sum[1] / count[1]), blo, bhi);
    }
    proj_.clear();
    for (const auto& p : pts) {
      const Vec3 q = p.cast<double>();
      if (std::abs(a.dot(q) - ca) <= 0.5 * o_.max_opening &&
          std::abs(b.dot(q) - cb) <= o_.gripper_half_length)
        proj_.push_back(d.dot(q));
    }
    double front;
    if (proj_.size() >= 5) {
      front = Extent(&proj_, 0.05).first;
    } else {
      front = extent(d).first;
    }
    // The palm (wider than the pads' footprint) stops palm_clearance short of the visible surface ahead of
    // it.
    double along = front + o_.finger_reach;
    proj_.clear();
    for (const auto& p : pts) {
      const Vec3 q = p.cast<double>();
      if (std::abs(a.dot(q) - ca) <= o_.palm_half_width && std::abs(b.dot(q) - cb) <= o_.palm_half_length)
        proj_.push_back(d.dot(q));
    }
    if (proj_.size() >= 5)
      along = std::min(along, Extent(&proj_, 0.02).first + o_.palm_offset - o_.palm_clearance);
    Vec3 g = ca * a + cb * b + along * d;
    Mat3 R;
    R.col(2) = d;
    R.col(1) = a;
    R.col(0) = a.cross(d);
    R = NearerFlip(R, X_WT.linear());
    // Keep the lowest gripper point (pads open, fingers' length along x) above the target's lowest point.
    const auto [zlo, zhi] = extent(Vec3::UnitZ());
    (void)zhi;
    double lowest;
    if (!o_.gripper_points_T.empty()) {
      lowest = std::numeric_limits<double>::infinity();
      for (const Vec3& p : o_.gripper_points_T) lowest = std::min(lowest, g.z() + R.row(2).dot(p));
    } else {
      const double half_open = 0.5 * o_.max_opening + 0.01;
      lowest = g.z() - o_.gripper_half_height * std::abs(R(2, 2)) -
               o_.gripper_half_length * std::abs(R(2, 0)) - half_open * std::abs(R(2, 1));
    }
    const double floor = zlo + o_.support_clearance;
    if (lowest < floor) g.z() += floor - lowest;
    goal_.linear() = R;
    goal_.translation() = g;
  }

  StallDetector pre_stall_;  // the pre-grasp pose may be as unreachable as the grasp: proceed from near it
  bool at_pregrasp_ = false, have_axis_ = false, too_wide_ = false;
  Vec3 approach_ = Vec3::UnitZ(), axis_ = Vec3::UnitY(), view_ = Vec3::UnitZ();
  Isometry3 goal_ = Isometry3::Identity();
};

// ---- place ------------------------------------------------------------------------------------------------
class ScriptedPlace final : public ScriptedSkill {
 public:
  explicit ScriptedPlace(const ScriptedSkillOptions& o) : ScriptedSkill(o) {}
  std::string Name() const override { return "place"; }
  void Reset() override {
    ResetTracking();
    above_ = false;
    hover_stall_.Reset();
  }

  SkillAction Act(const SkillObservation& obs) override {
    SkillAction act;
    if (!Track(obs, &act)) return act;
    // Over the opening first (a hover point higher up), then down to the release height.
    Isometry3 hover = goal_;  // back along the approach (straight up for a vertical one)
    hover.translation() -= o_.hover_height * goal_.linear().col(2);
    if (!above_ &&
        (Reached(obs.X_WT, hover, 0.015, 0.1) || hover_stall_.Stalled(obs.X_WT, hover, obs.time, o_)))
      above_ = true;
    if (above_ && (Reached(obs.X_WT, goal_, o_.position_tolerance, o_.rotation_tolerance) ||
                   stall_.Stalled(obs.X_WT, goal_, obs.time, o_))) {
      act.gripper = GripperCommand::Open;
      return act;
    }
    act.twist_W = Servo(obs.X_WT, above_ ? goal_ : hover, o_, kRate);
    return act;
  }

 private:
  void Estimate(const std::vector<Eigen::Vector3f>& raw, const Isometry3& X_WT) override {
    RobustInliers(raw, 0.25, &pts_);
    if (static_cast<int>(pts_.size()) < o_.min_points) return;
    double lo[3], hi[3];
    for (int k = 0; k < 3; ++k) std::tie(lo[k], hi[k]) = ExtentAlong(pts_, Vec3::Unit(k), 0.01);
    const Eigen::AlignedBox3d box(Vec3(lo[0], lo[1], lo[2]), Vec3(hi[0], hi[1], hi[2]));
    // The release approach follows the viewing direction the skill starts with (tool to the container's
    // centre), no shallower than min_release_elevation below the horizontal: straight down when started
    // from above, tilted when started from the side (a shelf compartment has no room above). The tool's x
    // axis is the current one made normal to the approach (the least turn).
    if (!seen_) {
      const Vec3 d = box.center() - X_WT.translation();
      const double horizontal = d.head<2>().norm();
      double elevation = horizontal < 1e-6 ? 0.5 * std::numbers::pi : std::atan2(-d.z(), horizontal);
      elevation = std::clamp(elevation, o_.min_release_elevation, 0.5 * std::numbers::pi);
      const Eigen::Vector2d u =
          horizontal < 1e-6 ? Eigen::Vector2d(1, 0) : Eigen::Vector2d(d.head<2>() / horizontal);
      const Vec3 z(std::cos(elevation) * u.x(), std::cos(elevation) * u.y(), -std::sin(elevation));
      Vec3 x = X_WT.linear().col(0) - X_WT.linear().col(0).dot(z) * z;
      if (x.norm() < 1e-3) x = X_WT.linear().col(1).cross(z);
      x.normalize();
      R_.col(2) = z;
      R_.col(0) = x;
      R_.col(1) = z.cross(x);
      seen_ = true;
    }
    // The held object's lowest corner drop_height over the rim, its box centre over the centre of the rim's
    // circle (RimCentre), else over the visible container's horizontal box centre.
    const Eigen::AlignedBox3d& h = o_.held_bounds_T;
    double lowest = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 8; ++k)
      lowest = std::min(lowest, (R_ * h.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k))).z());
    const Vec3 c_R = R_ * h.center();
    Vec3 c_W(0.5 * (box.min().x() + box.max().x()), 0.5 * (box.min().y() + box.max().y()), 0.0);
    Vec3 rim;
    if (RimCentre(box.max().z(), &rim) && box.contains(Vec3(rim.x(), rim.y(), box.center().z())))
      c_W.x() = rim.x(), c_W.y() = rim.y();
    goal_.linear() = R_;
    goal_.translation() = Vec3(c_W.x() - c_R.x(), c_W.y() - c_R.y(), box.max().z() + o_.drop_height - lowest);
  }

  // The opening's horizontal centre: a circle fitted to the rim (the visible points within rim_band of the
  // top) by RANSAC over point triples (a pan's handle, flush with the rim, is outvoted), refined by a
  // least-squares (Kasa) fit to its inliers. False when no circle of plausible radius explains at least half
  // of the rim points (a rectangular bin): the caller keeps the box centre.
  bool RimCentre(double top, Vec3* centre) {
    rim_.clear();
    for (const auto& p : pts_)
      if (p.z() >= top - o_.rim_band) rim_.emplace_back(p.x(), p.y(), 0.0);
    const size_t n = rim_.size();
    if (n < 10) return false;
    auto circle = [](const Vec3& a, const Vec3& b, const Vec3& c, double* cx, double* cy, double* r) {
      const double d = 2 * (a.x() * (b.y() - c.y()) + b.x() * (c.y() - a.y()) + c.x() * (a.y() - b.y()));
      if (std::abs(d) < 1e-12) return false;
      const double a2 = a.squaredNorm(), b2 = b.squaredNorm(), c2 = c.squaredNorm();
      *cx = (a2 * (b.y() - c.y()) + b2 * (c.y() - a.y()) + c2 * (a.y() - b.y())) / d;
      *cy = (a2 * (c.x() - b.x()) + b2 * (a.x() - c.x()) + c2 * (b.x() - a.x())) / d;
      *r = std::hypot(a.x() - *cx, a.y() - *cy);
      return true;
    };
    const double tol = 0.006;
    size_t best_inliers = 0;
    double bx = 0, by = 0, br = 0;
    uint64_t state = 0x9E3779B97F4A7C15ull;  // fixed: the estimate is a deterministic function of the points
    auto next = [&]() {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      return static_cast<size_t>((state >> 33) % n);
    };
    for (int it = 0; it < o_.rim_ransac_iterations; ++it) {
      double cx, cy, r;
      if (!circle(rim_[next()], rim_[next()], rim_[next()], &cx, &cy, &r)) continue;
      if (r < 0.02 || r > o_.max_rim_radius) continue;
      size_t inliers = 0;
      for (const Vec3& p : rim_) inliers += std::abs(std::hypot(p.x() - cx, p.y() - cy) - r) <= tol;
      if (inliers > best_inliers) best_inliers = inliers, bx = cx, by = cy, br = r;
    }
    if (2 * best_inliers < n) return false;
    // Kasa refinement on the inliers: x^2 + y^2 = 2 cx x + 2 cy y + c, centred for conditioning.
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Vec3 rhs = Vec3::Zero();
    for (const Vec3& p : rim_) {
      if (std::abs(std::hypot(p.x() - bx, p.y() - by) - br) > tol) continue;
      const double x = p.x() - bx, y = p.y() - by;
      const Vec3 row(2 * x, 2 * y, 1);
      A += row * row.transpose();
      rhs += row * (x * x + y * y);
    }
    const Vec3 sol = A.ldlt().solve(rhs);
    const double r2 = sol.z() + sol.x() * sol.x() + sol.y() * sol.y();
    if (sol.allFinite() && r2 > 0 && std::sqrt(r2) >= 0.02 && std::sqrt(r2) <= o_.max_rim_radius)
      bx += sol.x(), by += sol.y();
    *centre = Vec3(bx, by, top);
    return true;
  }

  StallDetector hover_stall_;  // straight down may be out of reach over the container: go on from near it
  std::vector<Vec3> rim_;      // scratch
  bool above_ = false;
  Mat3 R_ = Mat3::Identity();
  Isometry3 goal_ = Isometry3::Identity();
};

}  // namespace

bool ScriptedSkillOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(max_speed > 0 && max_angular_speed > 0 && gain > 0)) return fail("speeds and gain must be positive");
  if (!(position_tolerance > 0 && rotation_tolerance > 0)) return fail("tolerances must be positive");
  if (min_points < 1) return fail("min_points must be >= 1");
  if (!(max_blind_time >= 0)) return fail("max_blind_time must be >= 0");
  if (!(max_opening > 2 * width_clearance && width_clearance >= 0))
    return fail("max_opening must exceed 2 x width_clearance");
  if (!(finger_reach >= 0 && support_clearance >= 0 && gripper_half_height >= 0 && gripper_half_length >= 0))
    return fail("gripper extents and clearances must be >= 0");
  if (!(pregrasp_distance >= 0)) return fail("pregrasp_distance must be >= 0");
  if (closing_axis_samples < 1) return fail("closing_axis_samples must be >= 1");
  if (!(drop_height >= 0)) return fail("drop_height must be >= 0");
  if (!(min_release_elevation >= 0 && min_release_elevation <= 0.5 * std::numbers::pi))
    return fail("min_release_elevation must be in [0, pi/2]");
  if (!(extreme_band > 0)) return fail("extreme_band must be > 0");
  if (!(rim_band > 0 && max_rim_radius > 0.02)) return fail("rim_band must be > 0 and max_rim_radius > 0.02");
  if (rim_ransac_iterations < 0) return fail("rim_ransac_iterations must be >= 0");
  if (!(palm_half_width >= 0 && palm_half_length >= 0 && palm_offset >= 0 && palm_clearance >= 0))
    return fail("palm extents, offset and clearance must be >= 0");
  if (!(tall_height > 0 && max_tall_elevation > 0 && max_tall_elevation <= 0.5 * std::numbers::pi))
    return fail("tall_height must be > 0 and max_tall_elevation in (0, pi/2]");
  return true;
}

std::unique_ptr<Skill> MakeScriptedGraspSkill(const ScriptedSkillOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("grasp skill options: " + why);
  return std::make_unique<ScriptedGrasp>(options);
}

std::unique_ptr<Skill> MakeScriptedPlaceSkill(const ScriptedSkillOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("place skill options: " + why);
  if (options.held_bounds_T.isEmpty())
    throw InputError("place skill options: held_bounds_T is empty (no held object)");
  return std::make_unique<ScriptedPlace>(options);
}

}  // namespace wts
