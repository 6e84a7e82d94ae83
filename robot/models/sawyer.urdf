<?xml version="1.0"?>
<!--
  Rethink Sawyer (7 DOF) + Robotiq 2F-85 + two Intel RealSense D435 mounts, for wts (RobotModel::Shipped("sawyer")).
  Kinematics, limits, masses and COMs from RethinkRobotics/sawyer_robot sawyer_base.urdf.xacro; inertia
  tensors are approximate diagonals (wts uses only masses and centres of mass).
  Base frame B = right_arm_base_link (the root).

  Changes from the real description:
  * head_pan is FIXED (at 0): q holds exactly the 7 arm joints right_j0..right_j6, in this order.
  * Collision geometry: primitives covering the VISUAL envelopes of the meshes (cylinders fitted to the STL meshes:
    radii and lengths from the fit; centres other than right_l0's are estimated from the link geometry), united
    with the original URDF primitives. Cylinders whose axis is not the link z are rotated with rpy.
  * The built-in cameras are replaced by D435 mounts:
    - wrist_camera: housing 90 x 25 x 25 mm (long side along the hand y) on the right_hand flange at
      x = +0.07, z = 0.03, beside the gripper body; wrist_camera_optical 12.5 mm in front of the housing
      centre, its z axis tilted 15.2 deg from the approach direction toward the gripper axis so that the optical
      axis crosses the gripper axis 0.30 m from the flange; x along the hand +y, y (image down) toward the gripper.
    - head_camera_optical: a fixed mount over the base (not on the rotating head): eye at B + (0, 0, 0.70)
      looking at (0.70, 0, 0.05) in B, axes as wts::LookAt (x = z cross world-up): equals wts::HeadCamera()
      when X_WB = RobotBasePose().
  * Gripper: gripper_base fixed to right_hand (z = approach), fingers fixed at fully open (86 mm between the
    pads); RobotModel::SetFingerOpening moves the finger shapes along their local y. Fingers have no inertial
    (mass 0), so the key points are right_l0..right_l6 + gripper_base.
-->
<robot name="sawyer">
  <!-- Base frame B. -->
  <link name="right_arm_base_link">
    <inertial><origin xyz="-0.0006241 -2.8e-05 0.065404"/><mass value="2.0687"/><inertia ixx="0.0067179" ixy="0" ixz="0" iyy="0.0067903" iyz="0" izz="0.007479"/></inertial>
    <collision><origin xyz="0 0 0.12"/><geometry><cylinder radius="0.08" length="0.24"/></geometry></collision>
  </link>
  <link name="pedestal">
    <inertial><origin xyz="0 0 -0.5"/><mass value="60.864"/><inertia ixx="5" ixy="0" ixz="0" iyy="5" iyz="0" izz="1"/></inertial>
    <collision><origin xyz="-0.02 0 -0.29"/><geometry><cylinder radius="0.18" length="0.62"/></geometry></collision>
  </link>
  <link name="right_l0">
    <inertial><origin xyz="0.024366 0.010969 0.14363"/><mass value="5.3213"/><inertia ixx="0.053314" ixy="0" ixz="0" iyy="0.057902" iyz="0" izz="0.023659"/></inertial>
    <collision><origin xyz="0.08 0 0.23"/><geometry><sphere radius="0.07"/></geometry></collision>
    <!-- visual envelope -->
    <collision><origin xyz="0.04 -0.006 0.156"/><geometry><cylinder radius="0.123" length="0.311"/></geometry></collision>
  </link>
  <link name="head">
    <inertial><origin xyz="0.0053207 -2.65e-05 0.1021"/><mass value="1.5795"/><inertia ixx="0.011833" ixy="0" ixz="0" iyy="0.0082709" iyz="0" izz="0.0049661"/></inertial>
    <!-- covers the visual envelope (x-cylinder r 0.152 L 0.082) -->
    <collision><origin xyz="0 0 0.08"/><geometry><sphere radius="0.18"/></geometry></collision>
  </link>
  <link name="right_l1">
    <inertial><origin xyz="-0.0030849 -0.026811 0.092521"/><mass value="4.505"/><inertia ixx="0.022506" ixy="0" ixz="0" iyy="0.014861" iyz="0" izz="0.01714"/></inertial>
    <collision><origin xyz="0 0 0.1225"/><geometry><sphere radius="0.07"/></geometry></collision>
    <collision><origin xyz="0 0 0.035"/><geometry><cylinder radius="0.07" length="0.14"/></geometry></collision>
    <!-- visual envelope (centre estimated) -->
    <collision><origin xyz="0 -0.06 0.1" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.143" length="0.136"/></geometry></collision>
  </link>
  <link name="right_l2">
    <inertial><origin xyz="-0.00016044 -0.014967 0.13582"/><mass value="1.745"/><inertia ixx="0.025512" ixy="0" ixz="0" iyy="0.025275" iyz="0" izz="0.0033567"/></inertial>
    <collision><origin xyz="0 0 0.08"/><geometry><cylinder radius="0.06" length="0.34"/></geometry></collision>
    <collision><origin xyz="0 0 0.26"/><geometry><sphere radius="0.06"/></geometry></collision>
    <!-- visual envelope (centre estimated) -->
    <collision><origin xyz="0 -0.015 0.11"/><geometry><cylinder radius="0.066" length="0.315"/></geometry></collision>
  </link>
  <link name="right_l3">
    <inertial><origin xyz="-0.0048135 -0.0281 -0.084154"/><mass value="2.5097"/><inertia ixx="0.010255" ixy="0" ixz="0" iyy="0.0097143" iyz="0" izz="0.0036602"/></inertial>
    <collision><origin xyz="0 -0.01 -0.12"/><geometry><sphere radius="0.06"/></geometry></collision>
    <!-- visual envelope (centre estimated) -->
    <collision><origin xyz="0 -0.05 -0.09" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.124" length="0.108"/></geometry></collision>
  </link>
  <link name="right_l4">
    <inertial><origin xyz="-0.0018844 0.0069001 0.1341"/><mass value="1.1136"/><inertia ixx="0.013557" ixy="0" ixz="0" iyy="0.01367" iyz="0" izz="0.0018606"/></inertial>
    <collision><origin xyz="0 0 0.11"/><geometry><cylinder radius="0.045" length="0.3"/></geometry></collision>
    <collision><origin xyz="0 0.01 0.26"/><geometry><sphere radius="0.06"/></geometry></collision>
    <!-- visual envelope (centre estimated) -->
    <collision><origin xyz="0 0.005 0.12"/><geometry><cylinder radius="0.058" length="0.314"/></geometry></collision>
  </link>
  <link name="right_l5">
    <inertial><origin xyz="0.0061133 -0.023697 0.076416"/><mass value="1.5625"/><inertia ixx="0.0047328" ixy="0" ixz="0" iyy="0.0029676" iyz="0" izz="0.0031149"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><sphere radius="0.06"/></geometry></collision>
    <!-- visual envelope (centre estimated) -->
    <collision><origin xyz="0 -0.04 0.09" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.095" length="0.096"/></geometry></collision>
  </link>
  <link name="right_l6">
    <inertial><origin xyz="-8.07e-06 0.0085838 -0.0049566"/><mass value="0.3292"/><inertia ixx="0.00031269" ixy="0" ixz="0" iyy="0.00021889" iyz="0" izz="0.00036014"/></inertial>
    <!-- visual envelope -->
    <collision><origin xyz="0 0.015 -0.0075"/><geometry><cylinder radius="0.055" length="0.064"/></geometry></collision>
  </link>
  <!-- The flange; z = approach direction. Massless. -->
  <link name="right_hand">
    <collision><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.035" length="0.03"/></geometry></collision>
  </link>
  <link name="gripper_base">
    <inertial><origin xyz="0 0 0.05"/><mass value="0.9"/><inertia ixx="0.001188003" ixy="0" ixz="0" iyy="0.00107055" iyz="0" izz="0.000961203"/></inertial>
    <!-- body envelope x +-0.0375, y +-0.0424, z -0.003..0.090 -->
    <collision><origin xyz="0 0 0.0435"/><geometry><box size="0.075 0.0848 0.093"/></geometry></collision>
  </link>
  <!-- Fixed at fully open; no inertial (mass 0: not a key point). Shapes in gripper_base axes for the left finger; the right finger frame is yawed by pi so its local +y also points outward. -->
  <link name="left_finger">
    <!-- pad 22 x 6.35 x 37.5 mm, inner face 43 mm from the axis -->
    <collision><origin xyz="0 0.046175 0.1303"/><geometry><box size="0.022 0.00635 0.0375"/></geometry></collision>
    <!-- finger from the body (z 0.088) to the pad, out to y 0.0742 -->
    <collision><origin xyz="0 0.0586 0.1015"/><geometry><box size="0.039 0.0312 0.027"/></geometry></collision>
  </link>
  <!-- Fixed at fully open; no inertial (mass 0: not a key point). Shapes in gripper_base axes for the left finger; the right finger frame is yawed by pi so its local +y also points outward. -->
  <link name="right_finger">
    <!-- pad 22 x 6.35 x 37.5 mm, inner face 43 mm from the axis -->
    <collision><origin xyz="0 0.046175 0.1303"/><geometry><box size="0.022 0.00635 0.0375"/></geometry></collision>
    <!-- finger from the body (z 0.088) to the pad, out to y 0.0742 -->
    <collision><origin xyz="0 0.0586 0.1015"/><geometry><box size="0.039 0.0312 0.027"/></geometry></collision>
  </link>
  <!-- Grasp point between the pads. -->
  <link name="tool_center_point">
  </link>
  <!-- D435 wrist mount. -->
  <link name="wrist_camera">
    <inertial><origin xyz="0 0 0"/><mass value="0.072"/><inertia ixx="5.235e-05" ixy="0" ixz="0" iyy="7.5e-06" iyz="0" izz="5.235e-05"/></inertial>
    <!-- D435 housing 90 x 25 x 25 mm -->
    <collision><origin xyz="0 0 0"/><geometry><box size="0.025 0.09 0.025"/></geometry></collision>
  </link>
  <!-- Optical frame: z forward, x right, y down. -->
  <link name="wrist_camera_optical">
  </link>
  <!-- Head D435 optical frame on a fixed mount over the base. -->
  <link name="head_camera_optical">
  </link>
  <joint name="pedestal_fixed" type="fixed">
    <parent link="right_arm_base_link"/><child link="pedestal"/><origin xyz="0 0 0"/>
  </joint>
  <joint name="right_j0" type="revolute">
    <parent link="right_arm_base_link"/><child link="right_l0"/><origin xyz="0 0 0.08"/>
    <axis xyz="0 0 1"/><limit lower="-3.0503" upper="3.0503" velocity="1.74" effort="80"/>
  </joint>
  <!-- Revolute on the real robot (-5.0952..0.9064); fixed at 0 here. -->
  <joint name="head_pan" type="fixed">
    <parent link="right_l0"/><child link="head"/><origin xyz="0 0 0.2965"/>
  </joint>
  <joint name="right_j1" type="revolute">
    <parent link="right_l0"/><child link="right_l1"/><origin xyz="0.081 0.05 0.237" rpy="-1.5707963267948966 1.5707963267948966 0"/>
    <axis xyz="0 0 1"/><limit lower="-3.8095" upper="2.2736" velocity="1.328" effort="80"/>
  </joint>
  <joint name="right_j2" type="revolute">
    <parent link="right_l1"/><child link="right_l2"/><origin xyz="0 -0.14 0.1425" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3.0426" upper="3.0426" velocity="1.957" effort="40"/>
  </joint>
  <joint name="right_j3" type="revolute">
    <parent link="right_l2"/><child link="right_l3"/><origin xyz="0 -0.042 0.26" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3.0439" upper="3.0439" velocity="1.957" effort="40"/>
  </joint>
  <joint name="right_j4" type="revolute">
    <parent link="right_l3"/><child link="right_l4"/><origin xyz="0 -0.125 -0.1265" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.9761" upper="2.9761" velocity="3.485" effort="9"/>
  </joint>
  <joint name="right_j5" type="revolute">
    <parent link="right_l4"/><child link="right_l5"/><origin xyz="0 0.031 0.275" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.9761" upper="2.9761" velocity="3.485" effort="9"/>
  </joint>
  <!-- -0.17453: Sawyer's built-in 10 degree hand tilt. -->
  <joint name="right_j6" type="revolute">
    <parent link="right_l5"/><child link="right_l6"/><origin xyz="0 -0.11 0.1053" rpy="-1.5707963267948966 -0.17453 3.1416"/>
    <axis xyz="0 0 1"/><limit lower="-4.7124" upper="4.7124" velocity="4.545" effort="9"/>
  </joint>
  <joint name="right_hand_fixed" type="fixed">
    <parent link="right_l6"/><child link="right_hand"/><origin xyz="0 0 0.0245" rpy="0 0 1.570796"/>
  </joint>
  <joint name="gripper_base_fixed" type="fixed">
    <parent link="right_hand"/><child link="gripper_base"/><origin xyz="0 0 0"/>
  </joint>
  <joint name="left_finger_fixed" type="fixed">
    <parent link="gripper_base"/><child link="left_finger"/><origin xyz="0 0 0"/>
  </joint>
  <joint name="right_finger_fixed" type="fixed">
    <parent link="gripper_base"/><child link="right_finger"/><origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
  <joint name="tool_center_point_fixed" type="fixed">
    <parent link="gripper_base"/><child link="tool_center_point"/><origin xyz="0 0 0.135"/>
  </joint>
  <joint name="wrist_camera_fixed" type="fixed">
    <parent link="right_hand"/><child link="wrist_camera"/><origin xyz="0.07 0 0.03"/>
  </joint>
  <joint name="wrist_camera_optical_fixed" type="fixed">
    <parent link="wrist_camera"/><child link="wrist_camera_optical"/><origin xyz="0 0 0.0125" rpy="-0.26543035664892006 0 1.5707963267948966"/>
  </joint>
  <!-- Eye at B + (0, 0, 0.70) looking at (0.70, 0, 0.05) in B (wts::HeadCamera). -->
  <joint name="head_camera_optical_fixed" type="fixed">
    <parent link="right_arm_base_link"/><child link="head_camera_optical"/><origin xyz="0 0 0.7" rpy="-2.3191743743184148 0 -1.5707963267948966"/>
  </joint>
</robot>
