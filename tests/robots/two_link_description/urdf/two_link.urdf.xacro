<?xml version="1.0"?>
<!-- A two-link arm in a ROS description package: arguments, a macro, package:// meshes.
     xacro two_link.urdf.xacro length:=0.5 prefix:=left_ -->
<robot name="two_link" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="length" default="0.4"/>
  <xacro:arg name="prefix" default=""/>
  <xacro:property name="L" value="$(arg length)"/>
  <xacro:property name="prefix" value="$(arg prefix)"/>

  <!-- one link of the arm: a rod of mass m and length l, its mesh scaled to it -->
  <xacro:macro name="rod" params="name m l">
    <link name="${prefix}${name}">
      <inertial>
        <origin xyz="${l / 2} 0 0" rpy="0 0 0"/>
        <mass value="${m}"/>
        <inertia ixx="${m * 0.0004}" ixy="0" ixz="0" iyy="${m * l * l / 12}" iyz="0"
                 izz="${m * l * l / 12}"/>
      </inertial>
      <visual>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <mesh filename="package://two_link_description/meshes/rod.stl" scale="${l} 1 1"/>
        </geometry>
      </visual>
      <collision>
        <origin xyz="${l / 2} 0 0" rpy="0 0 0"/>
        <geometry><box size="${l} 0.04 0.04"/></geometry>
      </collision>
    </link>
  </xacro:macro>

  <link name="${prefix}base"/>
  <xacro:rod name="upper" m="2.0" l="${L}"/>
  <xacro:rod name="fore" m="1.0" l="${L}"/>
  <link name="${prefix}tool"/>

  <!-- joint axes along y: the arm moves in the x-z plane, against gravity -->
  <joint name="${prefix}shoulder" type="revolute">
    <parent link="${prefix}base"/>
    <child link="${prefix}upper"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.0" upper="3.0" effort="60" velocity="5"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="${prefix}elbow" type="revolute">
    <parent link="${prefix}upper"/>
    <child link="${prefix}fore"/>
    <origin xyz="${L} 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="30" velocity="5"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="${prefix}tool_joint" type="fixed">
    <parent link="${prefix}fore"/>
    <child link="${prefix}tool"/>
    <origin xyz="${L} 0 0" rpy="0 0 0"/>
  </joint>
</robot>
