<?xml version="1.0"?>
<!-- Universal Robots UR5 (CB3), 6 revolute joints. Generated for armlab; see urdf/LICENSES.md.
     Link frames: link i is DH frame i-1 turned by theta_i about its z axis, so joint i's origin
     is the fixed part Tz(d) Tx(a) Rx(alpha) of DH row i-1 and every joint turns about its z.
     Kinematics: Universal Robots' published standard DH parameters for the UR5:
       d = (0.089159, 0, 0, 0.10915, 0.09465, 0.0823) m, a = (0, -0.425, -0.39225, 0, 0, 0) m,
       alpha = (pi/2, 0, 0, pi/2, -pi/2, 0).
     Dynamics: Universal Robots' published masses (3.7, 8.393, 2.33, 1.219, 1.219, 0.1879) kg and
     centres of mass in the DH frames ((0, -0.02561, 0.00193), (0.2125, 0, 0.11336),
     (0.15, 0, 0.0265), (0, -0.0018, 0.01634), (0, 0.0018, 0.01634), (0, 0, -0.001159)) m,
     transformed here into the link frames. UR publishes no inertia tensors: each is a uniform
     solid cylinder about the centre of mass (radius, length, axis in the DH frame: (0.06, 0.15, z),
     (0.054, 0.425, x), (0.04, 0.392, x), (0.04, 0.12, z), (0.04, 0.12, z), (0.0375, 0.0345, z)),
     the approach ur_description takes. No joint friction (UR publishes none).
     The tool: a massless 0.1 m cylinder (radius 0.02 m) on the flange; link ee is its tip,
     0.1 m along the flange's z axis. Collision geometry is cylinders only. -->
<robot name="ur5">
  <link name="base">
    <inertial><origin xyz="0 0 0.03" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.0061063" ixy="0" ixz="0" iyy="0.0061063" iyz="0" izz="0.01125"/></inertial>
    <visual><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.08"/></geometry></visual>
    <collision><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.08"/></geometry></collision>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base"/><child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="150" velocity="3.15"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 -0.00193 0.063549" rpy="0 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.0102675" ixy="0" ixz="0" iyy="0.00666" iyz="2.20895666396e-19" izz="0.0102675"/>
    </inertial>
    <visual><origin xyz="0 -0.00193 0.063549" rpy="1.57079632679 0 0"/><geometry><cylinder radius="0.06" length="0.15"/></geometry></visual>
    <collision><origin xyz="0 -0.00193 0.063549" rpy="1.57079632679 0 0"/><geometry><cylinder radius="0.06" length="0.15"/></geometry></collision>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0 0.089159" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="150" velocity="3.15"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.2125 0 0.11336" rpy="0 0 0"/>
      <mass value="8.393"/>
      <inertia ixx="0.012236994" ixy="0" ixz="0" iyy="0.132450632417" iyz="0" izz="0.132450632417"/>
    </inertial>
    <visual><origin xyz="-0.2125 0 0.11336" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.054" length="0.425"/></geometry></visual>
    <collision><origin xyz="-0.2125 0 0.11336" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.054" length="0.425"/></geometry></collision>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265359" upper="3.14159265359" effort="150" velocity="3.15"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.24225 0 0.0265" rpy="0 0 0"/>
      <mass value="2.33"/>
      <inertia ixx="0.001864" ixy="0" ixz="0" iyy="0.0307684266667" iyz="0" izz="0.0307684266667"/>
    </inertial>
    <visual><origin xyz="-0.24225 0 0.0265" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.04" length="0.392"/></geometry></visual>
    <collision><origin xyz="-0.24225 0 0.0265" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.04" length="0.392"/></geometry></collision>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="-0.39225 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 -0.01634 0.10735" rpy="0 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0019504" ixy="0" ixz="0" iyy="0.0009752" iyz="5.97137779264e-20" izz="0.0019504"/>
    </inertial>
    <visual><origin xyz="0 -0.01634 0.10735" rpy="1.57079632679 0 0"/><geometry><cylinder radius="0.04" length="0.12"/></geometry></visual>
    <collision><origin xyz="0 -0.01634 0.10735" rpy="1.57079632679 0 0"/><geometry><cylinder radius="0.04" length="0.12"/></geometry></collision>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0 0.10915" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0.01634 0.09285" rpy="0 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0019504" ixy="0" ixz="0" iyy="0.0009752" iyz="-5.97137779264e-20" izz="0.0019504"/>
    </inertial>
    <visual><origin xyz="0 0.01634 0.09285" rpy="1.57079632679 0 0"/><geometry><cylinder radius="0.04" length="0.12"/></geometry></visual>
    <collision><origin xyz="0 0.01634 0.09285" rpy="1.57079632679 0 0"/><geometry><cylinder radius="0.04" length="0.12"/></geometry></collision>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 0.081141" rpy="0 0 0"/>
      <mass value="0.1879"/>
      <inertia ixx="8.4695925e-05" ixy="0" ixz="0" iyy="8.4695925e-05" iyz="0" izz="0.0001321171875"/>
    </inertial>
    <visual><origin xyz="0 0 0.081141" rpy="0 0 0"/><geometry><cylinder radius="0.0375" length="0.0345"/></geometry></visual>
    <collision><origin xyz="0 0 0.081141" rpy="0 0 0"/><geometry><cylinder radius="0.0375" length="0.0345"/></geometry></collision>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/><child link="tool"/>
    <origin xyz="0 0 0.0823" rpy="0 0 0"/>
  </joint>
  <link name="tool">
    <visual><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></visual>
    <collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision>
  </link>
  <joint name="ee_joint" type="fixed">
    <parent link="tool"/><child link="ee"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
  <link name="ee"/>
</robot>
