<!-- A 3-DOF arm for armrl's tests whose last joint (a roll at the hand, 1e-6 kg m^2 about its
     axis, no armature) is over 50 000 times lighter than its first: the learning must still find
     the wrist's weights. -->
<mujoco model="light_wrist">
  <compiler angle="radian"/>
  <default><joint type="hinge" damping="0.1" limited="true"/><geom contype="0" conaffinity="0"/></default>
  <worldbody>
    <body name="turret" pos="0 0 0.1">
      <inertial pos="0 0 0.05" mass="2.0" diaginertia="0.01 0.01 0.008"/>
      <joint name="yaw" axis="0 0 1" range="-2.5 2.5"/>
      <body name="upper_arm" pos="0 0 0.1">
        <inertial pos="0.15 0 0" mass="1.5" diaginertia="0.001 0.0125 0.0125"/>
        <joint name="shoulder" axis="0 1 0" range="-2 2"/>
        <body name="hand" pos="0.3 0 0">
          <inertial pos="0 0 0" mass="0.02" diaginertia="1e-6 2e-6 2e-6"/>
          <joint name="roll" axis="1 0 0" range="-3 3"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="yaw" ctrlrange="-20 20"/><motor joint="shoulder" ctrlrange="-20 20"/><motor joint="roll" ctrlrange="-2 2"/>
  </actuator>
</mujoco>
