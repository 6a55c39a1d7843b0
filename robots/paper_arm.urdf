<?xml version="1.0"?>
<!--
  The 2-DOF planar arm of the paper's Section 4, eq. (28), with
  rho = (5, 1, 1, 1.2 g, g):
    rho1 = m1 lc1^2 + I1 + m2 (l1^2 + lc2^2) + I2 = 5
    rho2 = m2 l1 lc2 = 1,  rho3 = m2 lc2^2 + I2 = 1
    rho4 = (m1 lc1 + m2 l1) g = 1.2 g,  rho5 = m2 lc2 g = g
  with l1 = 1 m; link 1: m1 = 0.5 kg, COM at x = -0.1 m, Izz = 2.745 kg m^2;
  link 2: m2 = 1.25 kg, COM at x = 0.8 m, Izz = 0.2 kg m^2.
  The fixed joint world -> base (rpy = pi/2, 0, 0) turns the joint axes (local z) into world -y,
  so the arm moves in the world x-z plane and gravity (-z) gives G = [rho4 cos q1 + rho5 cos(q1+q2),
  rho5 cos(q1+q2)]. No friction: the paper's F is zero in its simulations. No torque or velocity
  limit either: the paper states none (effort="0" and velocity="0" are read as not stated);
  robots/paper_arm_limited.urdf is this arm with actuators of 1000 N m.
-->
<robot name="paper_arm">
  <link name="world"/>
  <link name="base">
    <visual>
      <geometry><box size="0.3 0.3 0.1"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
  </link>
  <joint name="world_to_base" type="fixed">
    <parent link="world"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="-0.1 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="2.745" iyz="0" izz="2.745"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.07" length="1.0"/></geometry>
      <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
    </visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0" velocity="0"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.8 0 0" rpy="0 0 0"/>
      <mass value="1.25"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.055" length="1.0"/></geometry>
      <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
    </visual>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0" velocity="0"/>
  </joint>

  <link name="tool">
    <visual>
      <geometry><sphere radius="0.09"/></geometry>
      <material name="red"><color rgba="0.8 0.1 0.1 1"/></material>
    </visual>
  </link>
  <joint name="link2_to_tool" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
