<!-- Defaults of the armrl MJCF test arm: joint dynamics and the look of its links. -->
<mujoco>
  <default>
    <joint type="hinge" damping="0.4" armature="0.05" limited="true"/>
    <geom type="capsule" size="0.03" rgba="0.35 0.55 0.8 1" contype="0" conaffinity="0"/>
    <default class="wrist">
      <joint damping="0.2" armature="0.02"/>
      <geom rgba="0.85 0.55 0.2 1"/>
    </default>
  </default>
</mujoco>
