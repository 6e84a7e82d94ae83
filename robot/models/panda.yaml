# The shipped Panda's description (robot/robot_config.h): what panda.urdf does not say.
format: wts-robot-1
urdf: panda.urdf
tool_frame: tool_center_point
wrist_camera_frame: wrist_camera_optical
wrist_camera_fov_deg: [87, 58]         # a RealSense D435's depth stream
wrist_camera_depth_range: [0.17, 3.0]
# The head camera: a D435 on the standard fixed mount over the base (no head_camera_frame; the URDF's
# head_camera_optical link shows where it is).
head_camera_fov_deg: [87, 58]
head_camera_depth_range: [0.17, 3.0]
finger_links: [left_finger, right_finger]
# The Franka Hand as panda.urdf's collision envelope has it, in the tool frame (z the approach, y the
# closing axis): an 80 mm stroke; pads 21 x 9 x 27 mm; the pad and finger 21 mm along x and 27 mm along z;
# the body 90 mm along x, 200 mm along y, its front face (the capsule's, at hand z 0.085) 18.4 mm behind the
# tool centre point (hand z 0.1034).
gripper:
  max_opening: 0.08
  pad_size: [0.021, 0.009, 0.027]
  finger_half: [0.0105, 0.0135]
  palm_half: [0.045, 0.1]
  palm_offset: 0.0184
home: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]  # franka's "ready" pose
# The arm's pairs MoveIt's Panda configuration (panda.srdf) disables as "Never" colliding, other than the
# adjacent ones (always allowed): the collision envelopes of links 1 and 3 overlap at common elbow angles,
# where the real links cannot meet.
allowed_collisions:
  - [panda_link0, panda_link2]
  - [panda_link0, panda_link3]
  - [panda_link0, panda_link4]
  - [panda_link1, panda_link3]
  - [panda_link1, panda_link4]
  - [panda_link2, panda_link4]
  - [panda_link2, panda_link6]
  - [panda_link3, panda_link5]
  - [panda_link3, panda_link6]
  - [panda_link3, panda_link7]
  - [panda_link4, panda_link6]
  - [panda_link4, panda_link7]
