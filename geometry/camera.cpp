#include "geometry/camera.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "core/error.h"
#include "geometry/scene.h"

namespace wts {
namespace {

constexpr int kMaxImageSide = 8192;
constexpr double kDegToRad = std::numbers::pi / 180.0;

// Head mount: the camera sits this high above the robot base origin (frame B) and looks this far above the
// centre of the target region (docs/architecture.md, "Frames").
constexpr double kHeadHeightAboveBase = 0.70;
constexpr double kHeadLookAboveRegion = 0.05;

}  // namespace

CameraIntrinsics CameraIntrinsics::FromFov(int width, int height, double hfov_deg, double vfov_deg) {
  CameraIntrinsics K;
  K.width = width;
  K.height = height;
  K.fx = (0.5 * width) / std::tan(0.5 * hfov_deg * kDegToRad);
  K.fy = (0.5 * height) / std::tan(0.5 * vfov_deg * kDegToRad);
  K.cx = 0.5 * width;
  K.cy = 0.5 * height;
  return K;
}

bool CameraIntrinsics::IsValid(std::string* why) const {
  std::ostringstream msg;
  if (width <= 0 || height <= 0 || width > kMaxImageSide || height > kMaxImageSide) {
    msg << "image size " << width << "x" << height << " must be positive and at most " << kMaxImageSide;
  } else if (!(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0)) {
    msg << "focal lengths fx=" << fx << " fy=" << fy << " must be finite and positive";
  } else if (!(std::isfinite(cx) && std::isfinite(cy))) {
    msg << "principal point cx=" << cx << " cy=" << cy << " must be finite";
  } else {
    return true;
  }
  if (why) *why = msg.str();
  return false;
}

CameraIntrinsics D435Intrinsics(int width, int height) {
  return CameraModel{}.Intrinsics(width, height);
}

CameraIntrinsics CameraModel::Intrinsics(int width, int height) const {
  const CameraIntrinsics K = CameraIntrinsics::FromFov(width, height, hfov_deg, vfov_deg);
  std::string why;
  if (!K.IsValid(&why)) {
    throw InputError("resolution " + std::to_string(width) + "x" + std::to_string(height) + ": " + why);
  }
  return K;
}

bool CameraModel::IsValid(std::string* why) const {
  std::ostringstream msg;
  if (!(hfov_deg > 0 && hfov_deg < 180 && vfov_deg > 0 && vfov_deg < 180)) {
    msg << "fields of view " << hfov_deg << " x " << vfov_deg << " degrees must be in (0, 180)";
  } else if (!(min_depth >= 0 && max_depth > min_depth && std::isfinite(max_depth))) {
    msg << "depth range " << min_depth << " to " << max_depth << " m must have 0 <= min < max < inf";
  } else {
    return true;
  }
  if (why) *why = msg.str();
  return false;
}

Isometry3 LookAt(const Vec3& eye, const Vec3& target, const Vec3& up) {
  const Vec3 forward = target - eye;
  if (!eye.allFinite() || !target.allFinite() || !up.allFinite()) {
    throw InputError("LookAt: eye, target and up must be finite");
  }
  if (forward.norm() < 1e-12) throw InputError("LookAt: eye and target coincide");
  const Vec3 z_W = forward.normalized();  // optical axis
  const Vec3 x_W = z_W.cross(up);         // image right; y = z x x then points away from `up`
  if (x_W.norm() < 1e-9 * std::max(up.norm(), 1e-300)) {
    throw InputError("LookAt: view direction is parallel to the up vector");
  }
  Mat3 R_WC;
  R_WC.col(0) = x_W.normalized();
  R_WC.col(2) = z_W;
  R_WC.col(1) = R_WC.col(2).cross(R_WC.col(0));
  return MakePose(eye, R_WC);
}

DepthCamera HeadCamera(int width, int height) {
  return HeadCamera(CameraModel{}, width, height);
}

DepthCamera HeadCamera(const CameraModel& model, int width, int height) {
  DepthCamera camera;
  camera.name = "head";
  camera.K = model.Intrinsics(width, height);
  camera.min_depth = model.min_depth;
  camera.max_depth = model.max_depth;
  const Vec3 p_WEye = RobotBasePose() * Vec3(0.0, 0.0, kHeadHeightAboveBase);
  const Vec3 p_WTarget = TargetRegionCentre() + Vec3(0.0, 0.0, kHeadLookAboveRegion);
  camera.X_WC = LookAt(p_WEye, p_WTarget);
  return camera;
}

}  // namespace wts
