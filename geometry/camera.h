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

}  // namespace wts
