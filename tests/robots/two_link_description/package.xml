<?xml version="1.0"?>
<package format="3">
  <name>two_link_description</name>
  <version>0.1.0</version>
  <description>A two-link arm described the way ROS description packages are: xacro, package:// meshes.</description>
  <maintainer email="dev@armrl.invalid">armrl developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <exec_depend>xacro</exec_depend>
</package>
