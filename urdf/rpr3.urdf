<?xml version="1.0"?>
<!-- Seed 002's RPR arm, q = (theta1, d2, theta3), built so that every link frame is a frame of the
     standard DH table A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i):
         i   theta        d          a    alpha
         1   theta1       L1         0    +90 deg
         2   90 deg       L2 + d2    0    -90 deg
         3   theta3       0          L3   0
     with L1 = 1.0, L2 = 0.3, L3 = 0.2 m.
       link1 frame = Rz(theta1)                         (joint1: revolute about the base z axis)
       joint2 origin in link1 = Tz(L1) Rx(90) Tz(L2)    -> xyz (0, -L2, L1), rpy (pi/2, 0, 0)
       link2 frame = DH frame 1 moved by L2 + d2 along z1 (joint2: prismatic along z1, horizontal)
       joint3 origin in link2 = Rz(90) Rx(-90)          -> rpy (-pi/2, 0, pi/2); link3 = frame 2 Rz(theta3)
       ee in link3 = Tx(L3): the DH frame 3, rotation included.
     Standard DH puts link3 straight up at theta3 = 0: ee = L1 + L3 cos(theta3) high, at horizontal
     distance L2 + d2 - L3 sin(theta3) from the column along (sin theta1, -cos theta1).
     (Seed 002's printed H_3^2 is Rz(theta3 - 90 deg) Tx(L3), not its own table's row; its Python
     listing uses the standard Rz(theta3), as here.)
     Links are uniform boxes: link1 a 0.08 x 0.08 x 1.0 m column of 1.0 kg, link2 a 0.05 x 0.05 x 0.3 m
     bar of 0.5 kg whose far end carries joint3, link3 a 0.2 x 0.04 x 0.04 m bar of 0.2 kg;
     inertias about the centres of mass are m (b^2 + c^2) / 12 etc.
     Joint limits: theta1, theta3 in [-pi, pi]; d2 in [0, 0.6] m (the bar never retracts into the
     column, reach L2 + d2 + L3 up to 1.1 m). Seed 002 has no friction: no <dynamics damping>. -->
<robot name="rpr3">
  <link name="base">
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.02"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.02"/></geometry>
    </collision>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1000" velocity="100"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.083866666666666666667" ixy="0" ixz="0" iyy="0.083866666666666666667" iyz="0" izz="0.0010666666666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 1.0"/></geometry>
      <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 1.0"/></geometry>
    </collision>
  </link>
  <joint name="joint2" type="prismatic">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 -0.3 1.0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.6" effort="1000" velocity="10"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0038541666666666666667" ixy="0" ixz="0" iyy="0.0038541666666666666667" iyz="0" izz="0.00020833333333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.3"/></geometry>
      <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.3"/></geometry>
    </collision>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1000" velocity="100"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.000053333333333333333333" ixy="0" ixz="0" iyy="0.00069333333333333333333" iyz="0" izz="0.00069333333333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.04 0.04"/></geometry>
      <material name="green"><color rgba="0.3 0.7 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.04 0.04"/></geometry>
    </collision>
  </link>
  <joint name="ee_joint" type="fixed">
    <parent link="link3"/>
    <child link="ee"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
  <link name="ee"/>
</robot>
