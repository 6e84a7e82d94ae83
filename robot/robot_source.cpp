#include "robot/robot_source.h"

#include "core/error.h"
#include "robot/robot_config.h"

namespace wts {
namespace {

// For a URDF without a description: keep each default frame the URDF has, derive the rest.
RobotOptions DerivedOptions(const std::filesystem::path& urdf, const RobotOptions& options) {
  const RobotOptions defaults;
  RobotOptions probe = options;  // frames left out: the links are all we need to see
  probe.tool_frame.clear();
  probe.wrist_camera_frame.clear();
  probe.head_camera_frame.clear();
  probe.finger_links.clear();
  probe.gripper_keypoints = false;
  probe.allowed_pairs.clear();
  const RobotModel m = RobotModel::FromUrdfFile(urdf, probe);
  RobotOptions o = options;
  auto keep = [&](std::string* frame, const std::string& fallback) {
    if (*frame == "" || m.FindLink(*frame) >= 0) return;
    *frame = fallback;
  };
  const int last_joint = m.actuated().back();
  keep(&o.tool_frame, options.tool_frame == defaults.tool_frame
                          ? m.links()[m.joints()[last_joint].child_link].name
                          : options.tool_frame);
  keep(&o.wrist_camera_frame,
       options.wrist_camera_frame == defaults.wrist_camera_frame ? "" : o.wrist_camera_frame);
  keep(&o.head_camera_frame,
       options.head_camera_frame == defaults.head_camera_frame ? "" : o.head_camera_frame);
  if (o.finger_links == defaults.finger_links) {
    for (const std::string& f : o.finger_links) {
      if (m.FindLink(f) < 0) {
        o.finger_links.clear();
        break;
      }
    }
  }
  return o;
}

}  // namespace

RobotModel LoadRobot(const RobotSource& source, const RobotOptions& options) {
  RobotOptions o = options;
  o.package_paths.insert(o.package_paths.begin(), source.package_paths.begin(), source.package_paths.end());
  RobotModel model;
  if (!source.config.empty()) {
    const RobotConfig config = ReadRobotConfig(source.config);
    const RobotOptions described = ApplyRobotConfig(config, o);
    const std::filesystem::path urdf =
        !source.urdf.empty() ? std::filesystem::path(source.urdf) : config.urdf;
    model = urdf.empty() ? RobotModel::FromUrdfString(RobotModel::ShippedUrdf(source.robot),
                                                      source.robot + ".urdf", described)
                         : RobotModel::FromUrdfFile(urdf, described);
  } else if (!source.urdf.empty()) {
    model = RobotModel::FromUrdfFile(source.urdf, DerivedOptions(source.urdf, o));
  } else {
    model = RobotModel::Shipped(source.robot, o);
  }
  model.X_WB = RobotBasePose();
  return model;
}

}  // namespace wts
