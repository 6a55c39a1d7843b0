<!-- A 3-DOF arm written for armrl's tests: includes, default classes, degrees, a mesh, motors,
     armature. Yaw about z, then a shoulder and an elbow about y; links 0.3 m long. -->
<mujoco model="mjcf_arm">
  <compiler angle="degree" meshdir="meshes"/>
  <include file="defaults.xml"/>
  <asset>
    <mesh name="base_shell" file="base.obj"/>
  </asset>
  <worldbody>
    <geom name="base" type="mesh" mesh="base_shell" rgba="0.3 0.3 0.3 1"/>
    <body name="turret" pos="0 0 0.1">
      <inertial pos="0 0 0.05" mass="2.0" diaginertia="0.01 0.01 0.008"/>
      <joint name="yaw" axis="0 0 1" range="-170 170"/>
      <geom fromto="0 0 0 0 0 0.1" size="0.05"/>
      <body name="upper_arm" pos="0 0 0.1">
        <inertial pos="0.15 0 0" mass="1.5" diaginertia="0.001 0.0125 0.0125"/>
        <joint name="shoulder" axis="0 1 0" range="-120 120"/>
        <geom fromto="0 0 0 0.3 0 0"/>
        <body name="forearm" pos="0.3 0 0" childclass="wrist">
          <inertial pos="0.15 0 0" mass="1.0" diaginertia="0.0006 0.008 0.008"/>
          <joint name="elbow" axis="0 1 0" range="-150 150" actuatorfrcrange="-15 15"/>
          <geom fromto="0 0 0 0.3 0 0" size="0.025"/>
          <geom type="sphere" pos="0.3 0 0" size="0.035"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="yaw_motor" joint="yaw" gear="20" ctrlrange="-1 1"/>
    <motor name="shoulder_motor" joint="shoulder" gear="10" forcerange="-4 4" forcelimited="true"/>
    <motor name="elbow_motor" joint="elbow"/>
  </actuator>
</mujoco>
