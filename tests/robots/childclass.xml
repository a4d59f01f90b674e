<!-- exoctl construct corpus: joint axis, range, damping, armature and geom mass from childclass
     defaults (nested classes, one overridden per element) -->
<mujoco model="childclass">
  <compiler angle="radian"/>
  <default>
    <default class="arm">
      <joint axis="0 1 0" range="-1.2 1.2" damping="0.2" armature="0.02"/>
      <geom type="capsule" size="0.02" density="1100"/>
      <default class="wrist">
        <joint axis="1 0 0" range="-0.8 0.8" armature="0.004"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0.4" childclass="arm">
      <body name="link1" pos="0 0 0.05">
        <joint name="j1" axis="0 0 1"/>
        <geom fromto="0 0 0 0 0 0.2"/>
        <body name="link2" pos="0 0 0.2">
          <joint name="j2"/>
          <geom fromto="0 0 0 0.25 0 0"/>
          <body name="link3" pos="0.25 0 0" childclass="wrist">
            <joint name="j3"/>
            <joint name="j4" axis="0 0 1" range="-1 1"/>
            <geom fromto="0 0 0 0.15 0 0" size="0.015"/>
            <site name="end_effector" pos="0.15 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j1" ctrlrange="-20 20"/>
    <motor joint="j2" ctrlrange="-20 20"/>
    <motor joint="j3" ctrlrange="-5 5"/>
    <motor joint="j4" ctrlrange="-5 5"/>
  </actuator>
</mujoco>
