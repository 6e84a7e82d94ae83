#pragma once
// Forward kinematics, geometric Jacobians and key point Jacobians (allocation-free after RobotData is
// built: a test proves it with Eigen's malloc guard). All results in the world frame W (model.X_WB applied).
// Jacobian convention: geometric, rows (v; w) of the frame origin / point, columns in q order.
#include <Eigen/Core>

#include "robot/robot_model.h"

namespace wts {

struct RobotData {
  explicit RobotData(const RobotModel& model);

  Eigen::VectorXd q;                           // (nq) last configuration given to ForwardKinematics
  std::vector<Isometry3> X_WL;                 // (n_links) link poses
  std::vector<Vec3> axis_W;                    // (n_joints) joint axes in W (zero for fixed joints)
  std::vector<Vec3> origin_W;                  // (n_joints) joint origins in W
  Eigen::Matrix3Xd keypoints_W;                // (3, K) key point positions
  Eigen::MatrixXd keypoint_jacobians;          // (3K, nq) stacked d p_k / d q, rows 3k..3k+2 for key point k
  Eigen::Matrix<double, 6, Eigen::Dynamic> J;  // (6, nq) scratch for FrameJacobian
  std::vector<int> chain_scratch;              // reused by FrameJacobian
};

// Computes X_WL for every link, joint axes and origins, and the key point positions.
void ForwardKinematics(const RobotModel& model, RobotData* data, const Eigen::VectorXd& q);

// After ForwardKinematics: fills data->keypoint_jacobians.
void ComputeKeypointJacobians(const RobotModel& model, RobotData* data);

// After ForwardKinematics: geometric Jacobian (6, nq) of the point p_L fixed in `link`, into *J (resized
// only if its shape is wrong).
void PointJacobian(const RobotModel& model, const RobotData& data, int link, const Vec3& p_L,
                   Eigen::Matrix<double, 6, Eigen::Dynamic>* J);

// Conveniences (after ForwardKinematics).
inline const Isometry3& LinkPose(const RobotData& data, int link) {
  return data.X_WL[link];
}
inline Isometry3 WristCameraPose(const RobotModel& model, const RobotData& data) {
  return data.X_WL[model.RequiredWristCamera()];
}
inline Isometry3 ToolPose(const RobotModel& model, const RobotData& data) {
  return data.X_WL[model.tool_link()];
}

// The robot's wrist camera (RobotModel::wrist_camera_model) at its pose in `data`, rendering width x
// height. InputError for a robot without one (RequiredWristCamera) or a bad resolution.
DepthCamera RobotWristCamera(const RobotModel& model, const RobotData& data, int width, int height);
// The head camera the robot observes a scene with (RobotModel::head_camera_model): at the head camera
// link's pose with the robot at home when the robot has one (RobotOptions::head_camera_frame), else on the
// standard fixed mount over the base (HeadCamera). InputError for a bad resolution.
DepthCamera RobotHeadCamera(const RobotModel& model, int width, int height);

// Whether turning joint 0 by an angle turns every key point by that angle about the world z axis through
// the world origin, FK checked at a few configurations (1e-9 m). With X_WB = identity (the learning models'
// base frame) that is the base z axis: a scene and the robot turned together about it are then the same
// situation, which `wts train --yaw-augmentation` needs (true for the shipped Sawyer and Panda).
bool FirstJointTurnsAboutBaseZ(const RobotModel& model);

}  // namespace wts
