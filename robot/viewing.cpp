#include "robot/viewing.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "core/error.h"

namespace wts {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Vec3 Centroid(const std::vector<Eigen::Vector3f>& points) {
  Vec3 sum = Vec3::Zero();
  for (const Eigen::Vector3f& p : points) sum += p.cast<double>();
  return sum / static_cast<double>(points.size());
}

// A unit vector making `angle` with `axis`, at azimuth `phi` about it.
Vec3 Tilt(const Vec3& axis, double angle, double phi) {
  const Vec3 a = axis.normalized();
  const Vec3 helper = std::abs(a.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX();
  const Vec3 u = a.cross(helper).normalized(), v = a.cross(u);
  return std::cos(angle) * a + std::sin(angle) * (std::cos(phi) * u + std::sin(phi) * v);
}

// Does the segment a -> b cross the box (slab test in the box frame)?
bool SegmentHitsBox(const Vec3& a_W, const Vec3& b_W, const Cuboid& box) {
  const Isometry3 X_BW = box.X_WB.inverse();
  const Vec3 a = X_BW * a_W, d = X_BW * b_W - a;
  double t0 = 0, t1 = 1;
  for (int k = 0; k < 3; ++k) {
    const double h = box.half_extents[k];
    if (std::abs(d[k]) < 1e-12) {
      if (std::abs(a[k]) > h) return false;
      continue;
    }
    double ta = (-h - a[k]) / d[k], tb = (h - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

double VisibleFraction(const Vec3& eye, const std::vector<Eigen::Vector3f>& pts,
                       const std::vector<Cuboid>& boxes) {
  if (boxes.empty() || pts.empty()) return 1.0;
  const size_t stride = std::max<size_t>(1, pts.size() / 24);
  int seen = 0, checked = 0;
  for (size_t i = 0; i < pts.size(); i += stride, ++checked) {
    const Vec3 p = pts[i].cast<double>();
    const Vec3 dir = p - eye;
    const double len = dir.norm();
    if (len < 0.02) continue;
    const Vec3 end = eye + dir * ((len - 0.015) / len);
    bool blocked = false;
    for (const Cuboid& c : boxes) {
      if (c.label == Role::Table || c.label == Role::Target) continue;
      if (c.Contains(p, 0.01))
        continue;  // a box around the point itself (coarse structure boxes) says nothing
      if (SegmentHitsBox(eye, end, c)) {
        blocked = true;
        break;
      }
    }
    seen += !blocked;
  }
  return checked ? static_cast<double>(seen) / checked : 1.0;
}

}  // namespace

bool ViewingOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(min_distance > 0 && max_distance >= min_distance))
    return fail("viewing distance range must be 0 < min <= max");
  if (!(max_axis_angle_deg > 0 && max_axis_angle_deg < 90))
    return fail("max_axis_angle_deg must be in (0, 90)");
  if (!(min_in_image >= 0 && min_in_image <= 1)) return fail("min_in_image must be in [0, 1]");
  if (!(min_elevation_deg > -90 && min_elevation_deg < 89))
    return fail("min_elevation_deg must be in (-90, 89)");
  if (max_attempts < 1) return fail("max_attempts must be >= 1");
  if (!(min_visible >= 0 && min_visible <= 1)) return fail("min_visible must be in [0, 1]");
  if (home_seeds < 0 || !(home_seed_spread >= 0)) return fail("home_seeds and home_seed_spread must be >= 0");
  std::string k;
  if (wrist_width <= 0 || wrist_height <= 0 || wrist_width > 8192 || wrist_height > 8192)
    return fail("wrist camera resolution must be 1..8192 pixels per side");
  return ik.IsValid(why);
}

ViewQuality EvaluateView(const RobotModel& model, const RobotData& data,
                         const std::vector<Eigen::Vector3f>& target_points_W, const ViewingOptions& options) {
  ViewQuality view;
  if (target_points_W.empty()) return view;
  const Isometry3 X_WC = WristCameraPose(model, data);
  const Isometry3 X_CW = X_WC.inverse();
  const Vec3 c_C = X_CW * Centroid(target_points_W);
  view.distance = c_C.norm();
  view.axis_angle_deg = std::acos(std::clamp(c_C.z() / std::max(view.distance, 1e-12), -1.0, 1.0)) / kDeg;
  const CameraIntrinsics K = model.wrist_camera_model().Intrinsics(options.wrist_width, options.wrist_height);
  size_t inside = 0;
  for (const Eigen::Vector3f& p : target_points_W) {
    const Vec3 p_C = X_CW * p.cast<double>();
    if (p_C.z() <= 0) continue;
    const double u = K.fx * p_C.x() / p_C.z() + K.cx, v = K.fy * p_C.y() / p_C.z() + K.cy;
    inside += u >= 0 && v >= 0 && u < K.width && v < K.height;
  }
  view.in_image = static_cast<double>(inside) / static_cast<double>(target_points_W.size());
  view.visible = VisibleFraction(X_WC.translation(), target_points_W, options.occluders);
  view.ok = view.distance >= options.min_distance && view.distance <= options.max_distance &&
            view.axis_angle_deg <= options.max_axis_angle_deg && view.in_image >= options.min_in_image &&
            view.visible >= options.min_visible;
  return view;
}

std::vector<Eigen::VectorXd> SampleViewingConfigurations(const RobotModel& model, RobotCollider& collider,
                                                         const std::vector<Eigen::Vector3f>& target_points_W,
                                                         int n, Rng& rng, const ViewingOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("viewing options: " + why);
  if (target_points_W.empty())
    throw InputError("viewing configurations: the target cloud is empty (nothing segmented as target)");
  for (const Eigen::Vector3f& p : target_points_W)
    if (!p.allFinite()) throw InputError("viewing configurations: the target cloud has a non-finite point");
  if (n < 0) throw InputError("viewing configurations: count " + std::to_string(n) + " is negative");

  const Vec3 centroid = Centroid(target_points_W);
  // Cameras are placed on the robot's side of the target: azimuth within +-75 degrees of the horizontal
  // direction from the target to the robot base, elevation from min_elevation_deg to 80 degrees.
  const Vec3 base = model.X_WB.translation();
  Vec3 toward_robot = base - centroid;
  toward_robot.z() = 0;
  const double robot_azimuth = std::atan2(toward_robot.y(), toward_robot.x());
  RobotData data(model);
  IkOptions ik = options.ik;
  ik.free_roll = true;  // the roll about the optical axis is free: any roll sees the target
  const Isometry3 X_LF = Isometry3::Identity();
  const int link = model.RequiredWristCamera();

  std::vector<Eigen::VectorXd> out;
  out.reserve(n);
  const long budget = static_cast<long>(n) * options.max_attempts;
  for (long attempt = 0; attempt < budget && static_cast<int>(out.size()) < n; ++attempt) {
    const double azimuth = robot_azimuth + rng.Uniform(-75.0, 75.0) * kDeg;
    const double elevation = rng.Uniform(options.min_elevation_deg, 80.0) * kDeg;
    const double distance = rng.Uniform(options.min_distance, options.max_distance);
    const Vec3 d(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth),
                 std::sin(elevation));
    const Vec3 eye = centroid + distance * d;
    // Optical axis at most half the allowed angle off the centroid direction, so IK slack stays inside.
    // The axis's azimuth, then its tilt: sequenced, in the order GCC evaluated Tilt's arguments (unspecified
    // order).
    const double axis_phi = rng.Uniform(-M_PI, M_PI);
    const double axis_tilt = rng.Uniform(0.0, 0.5 * options.max_axis_angle_deg) * kDeg;
    const Vec3 z_C = Tilt(-d, axis_tilt, axis_phi);
    Isometry3 X_WF = LookAt(eye, eye + z_C, std::abs(z_C.z()) > 0.99 ? Vec3::UnitX() : Vec3::UnitZ());
    // Posture bias: first from home plus a little noise without restarts (natural, elbow-up postures the
    // planner reaches easily), then from the last solution with the random restarts.
    IkResult r;
    for (int k = 0; k < options.home_seeds && r.status != IkStatus::Converged; ++k) {
      Eigen::VectorXd seed = model.Home();
      for (int i = 0; i < seed.size(); ++i)
        seed[i] =
            std::clamp(seed[i] + options.home_seed_spread * rng.Normal(), model.lower()[i], model.upper()[i]);
      IkOptions local = ik;
      local.restarts = 0;
      r = SolveIk(model, &data, link, X_LF, X_WF, seed, rng, local);
    }
    if (r.status != IkStatus::Converged) {
      const Eigen::VectorXd seed = out.empty() ? model.Home() : out.back();
      r = SolveIk(model, &data, link, X_LF, X_WF, seed, rng, ik);
    }
    if (r.status != IkStatus::Converged) continue;
    ForwardKinematics(model, &data, r.q);
    if (!EvaluateView(model, data, target_points_W, options).ok) continue;
    if (collider.InCollision(data)) continue;
    out.push_back(r.q);
  }
  return out;
}

}  // namespace wts
