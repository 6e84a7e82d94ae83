#pragma once
// Frames and rigid transforms. Monogram notation: X_AB is the pose of frame B in frame A,
// p_AQ is point Q in frame A, R_AB a rotation. Composition checks by eye: X_AC = X_AB * X_BC.
#include <Eigen/Geometry>

namespace wts {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Isometry3 = Eigen::Isometry3d;

// URDF convention: R = Rz(yaw) * Ry(pitch) * Rx(roll).
inline Mat3 RotationRpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll, Vec3::UnitX()))
      .toRotationMatrix();
}

inline Isometry3 MakePose(const Vec3& xyz, const Mat3& R = Mat3::Identity()) {
  Isometry3 X = Isometry3::Identity();
  X.linear() = R;
  X.translation() = xyz;
  return X;
}

// A pose rotated by `yaw` about world z: how things rest on horizontal supports.
inline Isometry3 YawPose(double x, double y, double z, double yaw) {
  return MakePose(Vec3(x, y, z), Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix());
}

}  // namespace wts
