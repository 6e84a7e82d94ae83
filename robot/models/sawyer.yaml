# The shipped Sawyer's description (robot/robot_config.h): what sawyer.urdf does not say.
format: wts-robot-1
urdf: sawyer.urdf
tool_frame: tool_center_point
wrist_camera_frame: wrist_camera_optical
wrist_camera_fov_deg: [87, 58]         # a RealSense D435's depth stream
wrist_camera_depth_range: [0.17, 3.0]
# The head camera: a D435 on the standard fixed mount over the base (no head_camera_frame; the URDF's
# head_camera_optical link shows where it is).
head_camera_fov_deg: [87, 58]
head_camera_depth_range: [0.17, 3.0]
finger_links: [left_finger, right_finger]
# A raised, retracted pose (the tool 34 cm above the table), not Sawyer's "neutral" pose, which holds the hand
# among the obstacles on the table.
home: [0, -1.7, 0, 2.1, 0, 1.8, 3.3161]
# l1's estimated 14 cm collision envelope dips into the base cylinder at common shoulder angles, while the
# real shoulder sits on l0, above the base.
allowed_collisions:
  - [right_arm_base_link, right_l1]
