// Pinhole intrinsics, LookAt frames, projection round trips and the head camera mount.
#include "geometry/camera.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "geometry/scene.h"

namespace wts {
namespace {

// Pixel coordinates (u, v) (pixel-index convention: centre of pixel u at u + 0.5) of a point in C.
Eigen::Vector2d Project(const CameraIntrinsics& K, const Vec3& p_C) {
  return {K.fx * p_C.x() / p_C.z() + K.cx - 0.5, K.fy * p_C.y() / p_C.z() + K.cy - 0.5};
}

TEST(CameraTest, FromFovD435) {
  const CameraIntrinsics K = D435Intrinsics(848, 480);
  EXPECT_EQ(K.width, 848);
  EXPECT_EQ(K.height, 480);
  EXPECT_NEAR(K.fx, 424.0 / std::tan(43.5 * M_PI / 180.0), 1e-9);
  EXPECT_NEAR(K.fx, 446.8, 0.1);
  EXPECT_NEAR(K.fy, 240.0 / std::tan(29.0 * M_PI / 180.0), 1e-9);
  EXPECT_DOUBLE_EQ(K.cx, 424.0);
  EXPECT_DOUBLE_EQ(K.cy, 240.0);
  std::string why;
  EXPECT_TRUE(K.IsValid(&why)) << why;
}

TEST(CameraTest, InvalidIntrinsics) {
  std::string why;
  CameraIntrinsics K = CameraIntrinsics::FromFov(0, 480, 87, 58);
  EXPECT_FALSE(K.IsValid(&why));
  EXPECT_NE(why.find("0x480"), std::string::npos) << why;
  K = D435Intrinsics(64, 48);
  K.fy = std::nan("");
  EXPECT_FALSE(K.IsValid(&why));
  K = D435Intrinsics(64, 48);
  K.width = 9000;
  EXPECT_FALSE(K.IsValid(nullptr));
  try {
    D435Intrinsics(0, 480);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("resolution 0x480: ", 0), 0u) << e.what();
  }
  EXPECT_THROW(D435Intrinsics(640, -1), InputError);
}

TEST(CameraTest, LookAtAxes) {
  const Isometry3 X_WC = LookAt(Vec3(0, 0, 1), Vec3(2, 0, 1));
  const Mat3 R_WC = X_WC.linear();
  EXPECT_TRUE(R_WC.col(2).isApprox(Vec3::UnitX(), 1e-12));   // z forward
  EXPECT_TRUE(R_WC.col(0).isApprox(-Vec3::UnitY(), 1e-12));  // x right
  EXPECT_TRUE(R_WC.col(1).isApprox(-Vec3::UnitZ(), 1e-12));  // y down (away from up)
  EXPECT_TRUE(X_WC.translation().isApprox(Vec3(0, 0, 1)));

  const Isometry3 X_WD = LookAt(Vec3(0.3, -0.4, 0.9), Vec3(0.1, 0.2, 0.0));
  const Mat3 R = X_WD.linear();
  EXPECT_TRUE((R.transpose() * R).isApprox(Mat3::Identity(), 1e-12));
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(R.col(2).isApprox(Vec3(-0.2, 0.6, -0.9).normalized(), 1e-12));
  EXPECT_LT(R.col(1).z(), 0.0);  // image down points down in the world

  EXPECT_THROW(LookAt(Vec3(1, 2, 3), Vec3(1, 2, 3)), InputError);
  EXPECT_THROW(LookAt(Vec3(0, 0, 1), Vec3(0, 0, 0)), InputError);  // view parallel to up
}

TEST(CameraTest, WorldPointProjectsBackToItsPixel) {
  DepthCamera camera;
  camera.K = D435Intrinsics(640, 480);
  camera.X_WC = LookAt(Vec3(0.3, -0.4, 0.9), Vec3(0.1, 0.2, 0.0));
  for (auto [u, v] : {std::pair{0, 0}, std::pair{123, 77}, std::pair{639, 479}, std::pair{320, 240}}) {
    const Vec3 p_W = camera.X_WC * (0.8 * camera.RayC(u, v));  // 0.8 m deep along pixel (u, v)
    const Vec3 p_C = camera.X_WC.inverse() * p_W;
    EXPECT_NEAR(p_C.z(), 0.8, 1e-12);
    const Eigen::Vector2d uv = Project(camera.K, p_C);
    EXPECT_NEAR(uv.x(), u, 1e-9);
    EXPECT_NEAR(uv.y(), v, 1e-9);
  }
}

TEST(CameraTest, HeadCameraLooksAtTheTargetRegion) {
  const DepthCamera head = HeadCamera();
  EXPECT_EQ(head.name, "head");
  EXPECT_EQ(head.K.width, 848);
  EXPECT_DOUBLE_EQ(head.K.fx, D435Intrinsics().fx);
  const Vec3 p_WEye = RobotBasePose() * Vec3(0, 0, 0.70);
  EXPECT_TRUE(head.X_WC.translation().isApprox(p_WEye, 1e-12));
  const Vec3 p_WLook = TargetRegionCentre() + Vec3(0, 0, 0.05);
  EXPECT_TRUE(head.X_WC.linear().col(2).isApprox((p_WLook - p_WEye).normalized(), 1e-12));
  // The look-at point is at the image centre.
  const Eigen::Vector2d uv = Project(head.K, head.X_WC.inverse() * p_WLook);
  EXPECT_NEAR(uv.x(), head.K.cx - 0.5, 1e-9);
  EXPECT_NEAR(uv.y(), head.K.cy - 0.5, 1e-9);
  EXPECT_EQ(HeadCamera(160, 96).K.width, 160);
}

}  // namespace
}  // namespace wts
