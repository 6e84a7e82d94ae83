<?xml version="1.0"?>
<!--
  Franka Emika Panda (7 DOF) + Franka Hand + an Intel RealSense D435 wrist mount, for wts
  (RobotModel::Shipped("panda")). Kinematics and limits from franka_description (panda_arm.xacro). Masses and
  centres of mass are the published identified values as remembered (Gaz et al., RA-L 2019): APPROXIMATE;
  inertia tensors are rough diagonals (wts uses only masses and COMs). Base frame B = panda_link0 (the root).
  Collision geometry: franka_description's coarse cylinders + end spheres (URDF has no capsule), from memory and
  slightly enlarged where the meshes bulge, plus boxes for the hand fingers and the camera housing.
  Frame names shared with sawyer.urdf so wts::RobotOptions defaults work: tool_center_point, left_finger,
  right_finger, wrist_camera_optical, head_camera_optical.
  * The finger joints are FIXED at fully open (0.04 m each, 80 mm between the pads): q holds panda_joint1..7.
    RobotModel::SetFingerOpening moves the finger shapes along their local y. Fingers have no inertial (mass 0).
  * tool_center_point: 0.1034 m from the flange along the hand z (franka's TCP, between the fingertips).
  * wrist_camera: D435 housing (90 x 25 x 25 mm, long side along the hand y, the finger direction) on the hand at
    x = +0.06, z = 0.02 beside the hand body; wrist_camera_optical 12.5 mm in front of it, tilted 12.6 deg toward
    the gripper axis so that the optical axis crosses it 0.30 m from the flange.
  * head_camera_optical: a fixed mount over the base, the same X_BC as the Sawyer's (eye at B + (0, 0, 0.70)
    looking at (0.70, 0, 0.05) in B), so wts::HeadCamera() agrees with it when X_WB = RobotBasePose().
-->
<robot name="panda">
  <!-- Base frame B. -->
  <link name="panda_link0">
    <inertial><origin xyz="-0.041018 -0.00014 0.049974"/><mass value="0.629769"/><inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
    <!-- base (enlarged) -->
    <collision><origin xyz="-0.04 0 0.06" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.11" length="0.08"/></geometry></collision>
    <collision><origin xyz="-0.08 0 0.06"/><geometry><sphere radius="0.11"/></geometry></collision>
    <collision><origin xyz="0 0 0.06"/><geometry><sphere radius="0.11"/></geometry></collision>
  </link>
  <link name="panda_link1">
    <inertial><origin xyz="0.003875 0.002081 -0.04762"/><mass value="4.970684"/><inertia ixx="0.7" ixy="0" ixz="0" iyy="0.7" iyz="0" izz="0.009"/></inertial>
    <collision><origin xyz="0 0 -0.1915"/><geometry><cylinder radius="0.065" length="0.283"/></geometry></collision>
    <collision><origin xyz="0 0 -0.333"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0 0 -0.05"/><geometry><sphere radius="0.065"/></geometry></collision>
  </link>
  <link name="panda_link2">
    <inertial><origin xyz="-0.003141 -0.02872 0.003495"/><mass value="0.646926"/><inertia ixx="0.0079" ixy="0" ixz="0" iyy="0.028" iyz="0" izz="0.026"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><cylinder radius="0.065" length="0.12"/></geometry></collision>
    <collision><origin xyz="0 0 -0.06"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0 0 0.06"/><geometry><sphere radius="0.065"/></geometry></collision>
  </link>
  <link name="panda_link3">
    <inertial><origin xyz="0.027518 0.039252 -0.066502"/><mass value="3.228604"/><inertia ixx="0.037" ixy="0" ixz="0" iyy="0.036" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 -0.145"/><geometry><cylinder radius="0.065" length="0.15"/></geometry></collision>
    <collision><origin xyz="0 0 -0.22"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0 0 -0.07"/><geometry><sphere radius="0.065"/></geometry></collision>
  </link>
  <link name="panda_link4">
    <inertial><origin xyz="-0.05317 0.104419 0.027454"/><mass value="3.587895"/><inertia ixx="0.026" ixy="0" ixz="0" iyy="0.019" iyz="0" izz="0.028"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><cylinder radius="0.065" length="0.12"/></geometry></collision>
    <collision><origin xyz="0 0 -0.06"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0 0 0.06"/><geometry><sphere radius="0.065"/></geometry></collision>
  </link>
  <link name="panda_link5">
    <inertial><origin xyz="-0.011953 0.041065 -0.038437"/><mass value="1.225946"/><inertia ixx="0.036" ixy="0" ixz="0" iyy="0.028" iyz="0" izz="0.0086"/></inertial>
    <collision><origin xyz="0 0 -0.26"/><geometry><cylinder radius="0.065" length="0.1"/></geometry></collision>
    <collision><origin xyz="0 0 -0.31"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision><origin xyz="0 0 -0.21"/><geometry><sphere radius="0.065"/></geometry></collision>
    <!-- forearm rib -->
    <collision><origin xyz="0 0.08 -0.13"/><geometry><cylinder radius="0.03" length="0.14"/></geometry></collision>
    <collision><origin xyz="0 0.08 -0.2"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0 0.08 -0.06"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <link name="panda_link6">
    <inertial><origin xyz="0.060149 -0.014117 -0.010517"/><mass value="1.666555"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.005"/></inertial>
    <collision><origin xyz="0 0 -0.03"/><geometry><cylinder radius="0.055" length="0.08"/></geometry></collision>
    <collision><origin xyz="0 0 -0.07"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="0 0 0.01"/><geometry><sphere radius="0.055"/></geometry></collision>
  </link>
  <link name="panda_link7">
    <inertial><origin xyz="0.010517 -0.004252 0.061597"/><mass value="0.735522"/><inertia ixx="0.013" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.0065"/></inertial>
    <collision><origin xyz="0 0 0.01"/><geometry><cylinder radius="0.045" length="0.14"/></geometry></collision>
    <collision><origin xyz="0 0 -0.06"/><geometry><sphere radius="0.045"/></geometry></collision>
    <collision><origin xyz="0 0 0.08"/><geometry><sphere radius="0.045"/></geometry></collision>
  </link>
  <!-- The flange (massless). -->
  <link name="panda_link8">
  </link>
  <!-- Franka Hand; z = approach direction. -->
  <link name="panda_hand">
    <inertial><origin xyz="-0.01 0 0.03"/><mass value="0.73"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0017"/></inertial>
    <!-- hand body, capsule along y -->
    <collision><origin xyz="0 0 0.04" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.045" length="0.1"/></geometry></collision>
    <collision><origin xyz="0 -0.05 0.04"/><geometry><sphere radius="0.045"/></geometry></collision>
    <collision><origin xyz="0 0.05 0.04"/><geometry><sphere radius="0.045"/></geometry></collision>
    <collision><origin xyz="0 0 0.03"/><geometry><box size="0.06 0.2 0.06"/></geometry></collision>
  </link>
  <!-- Fixed at fully open; no inertial (mass 0: not a key point). The right finger frame is yawed by pi so its local +y also points outward. -->
  <link name="left_finger">
    <!-- pad: inner face on the finger frame's y = 0 -->
    <collision><origin xyz="0 0.0045 0.04"/><geometry><box size="0.021 0.009 0.027"/></geometry></collision>
    <!-- finger root -->
    <collision><origin xyz="0 0.012 0.0135"/><geometry><box size="0.021 0.024 0.027"/></geometry></collision>
  </link>
  <!-- Fixed at fully open; no inertial (mass 0: not a key point). The right finger frame is yawed by pi so its local +y also points outward. -->
  <link name="right_finger">
    <!-- pad: inner face on the finger frame's y = 0 -->
    <collision><origin xyz="0 0.0045 0.04"/><geometry><box size="0.021 0.009 0.027"/></geometry></collision>
    <!-- finger root -->
    <collision><origin xyz="0 0.012 0.0135"/><geometry><box size="0.021 0.024 0.027"/></geometry></collision>
  </link>
  <!-- Grasp point between the fingertips. -->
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
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/><child link="panda_link1"/><origin xyz="0 0 0.333"/>
    <axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/><child link="panda_link2"/><origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87"/>
  </joint>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/><child link="panda_link3"/><origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/><child link="panda_link4"/><origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87"/>
  </joint>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/><child link="panda_link5"/><origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/><child link="panda_link6"/><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12"/>
  </joint>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/><child link="panda_link7"/><origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/><child link="panda_link8"/><origin xyz="0 0 0.107"/>
  </joint>
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/><child link="panda_hand"/><origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <!-- panda_finger_joint1 (prismatic 0..0.04 along y) fixed at 0.04. -->
  <joint name="left_finger_fixed" type="fixed">
    <parent link="panda_hand"/><child link="left_finger"/><origin xyz="0 0.04 0.0584"/>
  </joint>
  <joint name="right_finger_fixed" type="fixed">
    <parent link="panda_hand"/><child link="right_finger"/><origin xyz="0 -0.04 0.0584" rpy="0 0 3.141592653589793"/>
  </joint>
  <joint name="tool_center_point_fixed" type="fixed">
    <parent link="panda_hand"/><child link="tool_center_point"/><origin xyz="0 0 0.1034"/>
  </joint>
  <joint name="wrist_camera_fixed" type="fixed">
    <parent link="panda_hand"/><child link="wrist_camera"/><origin xyz="0.06 0 0.02"/>
  </joint>
  <joint name="wrist_camera_optical_fixed" type="fixed">
    <parent link="wrist_camera"/><child link="wrist_camera_optical"/><origin xyz="0 0 0.0125" rpy="-0.2206471826603437 0 1.5707963267948966"/>
  </joint>
  <!-- Same mount as sawyer.urdf's. -->
  <joint name="head_camera_optical_fixed" type="fixed">
    <parent link="panda_link0"/><child link="head_camera_optical"/><origin xyz="0 0 0.7" rpy="-2.3191743743184148 0 -1.5707963267948966"/>
  </joint>
</robot>
