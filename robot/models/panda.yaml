# The shipped Panda's description (robot/robot_config.h): what panda.urdf does not say.
format: wts-robot-1
urdf: panda.urdf
tool_frame: tool_center_point
wrist_camera_frame: wrist_camera_optical
head_camera_frame: head_camera_optical
finger_links: [left_finger, right_finger]
home: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]  # franka's "ready" pose
