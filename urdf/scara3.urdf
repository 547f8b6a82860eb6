<?xml version="1.0"?>
<!-- Seed 001's RRP "SCARA-like" arm. A fixed vertical column 0.8 m high carries joint1 (revolute
     about +z); link1 is a solid cylinder along its x axis (l1 = 0.5 m, r = 0.03 m, 1.0 kg), link2
     another one (l2 = 0.4 m, r = 0.025 m, 0.8 kg); joint3 is prismatic along -z (q3 > 0 moves the
     quill down) and carries the quill, a 0.04 x 0.04 x 0.3 m box of 0.1 kg, so that
     g3 = -m3 g = -0.981 N as in the seed. The tool tip (link ee) is at z = 0.75 - q3.
     Inertias about the centres of mass are those of the solid shapes:
       cylinder along x: ixx = m r^2 / 2, iyy = izz = m (3 r^2 + l^2) / 12,
       box a x b x c:    ixx = m (b^2 + c^2) / 12, iyy = m (a^2 + c^2) / 12, izz = m (a^2 + b^2) / 12.
     Revolute limits are +-2 pi so that they never bind in the seed's experiments. Seed 001 ignores
     friction (F_v, F_s) everywhere, so there is no <dynamics damping>. -->
<robot name="scara3">
  <link name="base">
    <visual>
      <origin xyz="0 0 0.4" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.8"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.4" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.8"/></geometry>
    </collision>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.8" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="100"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00045" ixy="0" ixz="0" iyy="0.021058333333333333333" iyz="0" izz="0.021058333333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.5"/></geometry>
      <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.5"/></geometry>
    </collision>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="100"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00025" ixy="0" ixz="0" iyy="0.010791666666666666667" iyz="0" izz="0.010791666666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.4"/></geometry>
      <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.4"/></geometry>
    </collision>
  </link>
  <joint name="joint3" type="prismatic">
    <parent link="link2"/>
    <child link="quill"/>
    <origin xyz="0.4 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.6" effort="1000" velocity="10"/>
  </joint>
  <link name="quill">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.00076333333333333333333" ixy="0" ixz="0" iyy="0.00076333333333333333333" iyz="0" izz="0.000026666666666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.3"/></geometry>
      <material name="green"><color rgba="0.3 0.7 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.3"/></geometry>
    </collision>
  </link>
  <joint name="ee_joint" type="fixed">
    <parent link="quill"/>
    <child link="ee"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
  </joint>
  <link name="ee"/>
</robot>
