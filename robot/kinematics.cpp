#include "robot/kinematics.h"

#include <algorithm>
#include <cmath>

namespace wts {
namespace {

// Joint motion X_JC(q) of the child frame in the joint frame: rotation about / translation along axis_J.
Isometry3 JointMotion(const RobotJoint& joint, double q) {
  Isometry3 X = Isometry3::Identity();
  if (joint.type == JointType::Prismatic) {
    X.translation() = q * joint.axis_J;
  } else if (joint.type != JointType::Fixed) {
    X.linear() = Eigen::AngleAxisd(q, joint.axis_J).toRotationMatrix();
  }
  return X;
}

// Linear-velocity columns (3, nq) of the point p_W rigidly attached to `link`: for a revolute joint with unit
// axis a through o, d p / d q = a x (p - o); for a prismatic joint, a. Columns of joints that do not move the
// link are left untouched (callers zero them).
template <typename Rows>
void LinearColumns(const RobotModel& model, const RobotData& data, int link, const Vec3& p_W, Rows&& rows) {
  for (int j : model.support_joints(link)) {
    const RobotJoint& joint = model.joints()[j];
    if (joint.type == JointType::Prismatic) {
      rows.col(joint.q_index) = data.axis_W[j];
    } else {
      rows.col(joint.q_index) = data.axis_W[j].cross(p_W - data.origin_W[j]);
    }
  }
}

}  // namespace

RobotData::RobotData(const RobotModel& model)
    : q(Eigen::VectorXd::Zero(model.nq())),
      X_WL(model.links().size(), Isometry3::Identity()),
      axis_W(model.joints().size(), Vec3::Zero()),
      origin_W(model.joints().size(), Vec3::Zero()),
      keypoints_W(3, static_cast<Eigen::Index>(model.keypoints().size())),
      keypoint_jacobians(3 * static_cast<Eigen::Index>(model.keypoints().size()), model.nq()),
      J(6, model.nq()) {
  keypoints_W.setZero();
  keypoint_jacobians.setZero();
  J.setZero();
  chain_scratch.reserve(model.joints().size());
}

void ForwardKinematics(const RobotModel& model, RobotData* data, const Eigen::VectorXd& q) {
  model.CheckConfiguration(q);  // allocates only when it throws
  data->q = q;
  data->X_WL[model.root_link()] = model.X_WB;
  const std::vector<RobotJoint>& joints = model.joints();
  for (size_t j = 0; j < joints.size(); ++j) {  // topological: the parent's pose is already known
    const RobotJoint& joint = joints[j];
    const Isometry3 X_WJ = data->X_WL[joint.parent_link] * joint.X_PJ;
    data->origin_W[j] = X_WJ.translation();
    if (joint.q_index < 0) {
      data->axis_W[j].setZero();
      data->X_WL[joint.child_link] = X_WJ;
    } else {
      data->axis_W[j] = X_WJ.linear() * joint.axis_J;
      data->X_WL[joint.child_link] = X_WJ * JointMotion(joint, q[joint.q_index]);
    }
  }
  const std::vector<KeyPoint>& keypoints = model.keypoints();
  for (size_t k = 0; k < keypoints.size(); ++k) {
    data->keypoints_W.col(static_cast<Eigen::Index>(k)) = data->X_WL[keypoints[k].link] * keypoints[k].p_L;
  }
}

void ComputeKeypointJacobians(const RobotModel& model, RobotData* data) {
  data->keypoint_jacobians.setZero();
  const std::vector<KeyPoint>& keypoints = model.keypoints();
  for (size_t k = 0; k < keypoints.size(); ++k) {
    const Eigen::Index row = 3 * static_cast<Eigen::Index>(k);
    LinearColumns(model, *data, keypoints[k].link, data->keypoints_W.col(static_cast<Eigen::Index>(k)),
                  data->keypoint_jacobians.middleRows<3>(row));
  }
}

void PointJacobian(const RobotModel& model, const RobotData& data, int link, const Vec3& p_L,
                   Eigen::Matrix<double, 6, Eigen::Dynamic>* J) {
  if (J->cols() != model.nq()) J->resize(6, model.nq());
  J->setZero();
  const Vec3 p_W = data.X_WL[link] * p_L;
  LinearColumns(model, data, link, p_W, J->topRows<3>());
  for (int j : model.support_joints(link)) {  // angular rows: the axis of each revolute joint
    const RobotJoint& joint = model.joints()[j];
    if (joint.type != JointType::Prismatic) J->block<3, 1>(3, joint.q_index) = data.axis_W[j];
  }
}

bool FirstJointTurnsAboutBaseZ(const RobotModel& model) {
  if (model.nq() < 1) return false;
  RobotData data(model);
  const Eigen::VectorXd mid = 0.5 * (model.lower() + model.upper());
  const Eigen::VectorXd span = model.upper() - model.lower();
  for (const double f : {-0.3, 0.0, 0.25}) {
    Eigen::VectorXd q = mid + f * span;
    q[0] = mid[0];
    ForwardKinematics(model, &data, q);
    const Eigen::Matrix3Xd before = data.keypoints_W;
    const double yaw = 0.1 * span[0];
    q[0] += yaw;
    ForwardKinematics(model, &data, q);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    if (!(data.keypoints_W - R * before).isZero(1e-9)) return false;
  }
  return true;
}

DepthCamera RobotWristCamera(const RobotModel& model, const RobotData& data, int width, int height) {
  const CameraModel& wrist = model.wrist_camera_model();
  DepthCamera camera;
  camera.name = "wrist";
  camera.K = wrist.Intrinsics(width, height);
  camera.X_WC = WristCameraPose(model, data);
  camera.min_depth = wrist.min_depth;
  camera.max_depth = wrist.max_depth;
  return camera;
}

DepthCamera RobotHeadCamera(const RobotModel& model, int width, int height) {
  DepthCamera camera = HeadCamera(model.head_camera_model(), width, height);
  if (model.head_camera_link() >= 0) {
    RobotData data(model);
    ForwardKinematics(model, &data, model.Home());
    camera.X_WC = data.X_WL[model.head_camera_link()];
  }
  return camera;
}

}  // namespace wts
