<?xml version="1.0"?>
<!-- Seed 001 assignment 8: a 1-DoF link under gravity, I q'' + F q' + G sin q = tau with
     I = 0.3 kg m^2 about the joint, F = 0.1 N m s (viscous, <dynamics damping>), G = m g lc = 2.943 N m
     (m = 1 kg, lc = 0.3 m, g = 9.81 m/s^2). q = 0 hangs straight down from the pivot at z = 1.0 m;
     the joint turns about -y, so positive q swings the rod towards +x (as in planar2).
     The inertia about the centre of mass about the joint axis is I - m lc^2 = 0.3 - 0.09 = 0.21; the
     seed's numbers are not those of a uniform rod (that would give m (2 lc)^2 / 3 = 0.12), so the
     inertial is taken from the seed and the drawn rod (0.6 m, tip = ee) is only a picture of it.
     ixx = iyy = 0.21 and a small izz (about the rod axis) keep the tensor physical. -->
<robot name="pendulum1">
  <link name="base">
    <visual>
      <origin xyz="0 0 1.0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.06"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 1.0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="100"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 -0.3" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.21" ixy="0" ixz="0" iyy="0.21" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.3" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.6"/></geometry>
      <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.3" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.6"/></geometry>
    </collision>
  </link>
  <joint name="ee_joint" type="fixed">
    <parent link="link1"/>
    <child link="ee"/>
    <origin xyz="0 0 -0.6" rpy="0 0 0"/>
  </joint>
  <link name="ee"/>
</robot>
