#pragma once
// Pinhole depth cameras (D435-like). Optical frame C: z forward along the optical axis, x right, y down
// (OpenCV convention). Pixel (u, v) centre is at (u + 0.5, v + 0.5) in image coordinates.
#include <string>

#include "geometry/transform.h"

namespace wts {

struct CameraIntrinsics {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels

  // From full fields of view in degrees: fx = (W/2) / tan(HFOV/2), principal point at the image centre.
  static CameraIntrinsics FromFov(int width, int height, double hfov_deg, double vfov_deg);
  bool IsValid(std::string* why) const;
};

// RealSense D435 depth stream: 87 x 58 degrees field of view. Throws InputError for a bad resolution.
CameraIntrinsics D435Intrinsics(int width = 848, int height = 480);

// A depth camera as a robot description states it, independent of the resolution a run renders at: full
// fields of view (degrees, principal point at the image centre) and the range it returns depth in (m).
// Default: the RealSense D435's depth stream (Intel's datasheet: 87 x 58 degrees, 0.17 to 3 m).
struct CameraModel {
  double hfov_deg = 87.0, vfov_deg = 58.0;
  double min_depth = 0.17, max_depth = 3.0;
  // The intrinsics at width x height (FromFov). Throws InputError for a bad resolution.
  CameraIntrinsics Intrinsics(int width, int height) const;
  bool IsValid(std::string* why) const;  // fields of view in (0, 180), 0 <= min_depth < max_depth < inf
  bool operator==(const CameraModel&) const = default;
};

struct DepthCamera {
  std::string name;  // "head", "wrist"
  CameraIntrinsics K;
  Isometry3 X_WC = Isometry3::Identity();
  double min_depth = 0.17;  // D435 min-Z at 848x480 (m); closer returns are dropped
  double max_depth = 3.0;   // m

  // Unit-z ray direction in C for pixel (u, v) centre: (x, y, 1), so ray parameter t is the z-depth.
  Vec3 RayC(double u, double v) const { return Vec3((u + 0.5 - K.cx) / K.fx, (v + 0.5 - K.cy) / K.fy, 1.0); }
};

// Optical frame at `eye` looking at `target`; `up` (world) picks the roll (image y points away from it).
Isometry3 LookAt(const Vec3& eye, const Vec3& target, const Vec3& up = Vec3::UnitZ());

// The head camera: a D435 on a fixed mount over the robot base, looking down at the table
// (pose documented in docs/architecture.md).
DepthCamera HeadCamera(int width = 848, int height = 480);
// The head camera of `model` (a camera model) on the same fixed mount.
DepthCamera HeadCamera(const CameraModel& model, int width, int height);

}  // namespace wts
