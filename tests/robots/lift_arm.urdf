<?xml version="1.0"?>
<!-- A 3-DOF arm with a prismatic lift: yaw (revolute, z), lift (prismatic, z), elbow (revolute,
     y). Lengths in m, masses in kg, efforts in N m (revolute) or N (prismatic). -->
<robot name="lift_arm">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="column">
    <inertial>
      <origin xyz="0 0 0.25"/>
      <mass value="1.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <link name="carriage">
    <inertial>
      <origin xyz="0.05 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/>
    </inertial>
  </link>
  <joint name="yaw" type="revolute">
    <parent link="base"/>
    <child link="column"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="20" velocity="2.0"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <joint name="lift" type="prismatic">
    <parent link="column"/>
    <child link="carriage"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.4" effort="60" velocity="0.5"/>
    <dynamics damping="2.0" friction="0.0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="carriage"/>
    <child link="forearm"/>
    <origin xyz="0.1 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="3.0"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
</robot>
