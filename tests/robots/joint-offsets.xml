<!-- exoctl construct corpus: joint anchors (pos) away from the body origin, two joints in one
     body, a joint reference angle (ref: MuJoCo's qpos0) -->
<mujoco model="joint-offsets">
  <compiler angle="radian"/>
  <worldbody>
    <body name="base" pos="0 0 0.4">
      <geom type="box" size="0.05 0.05 0.02" mass="1"/>
      <body name="link1" pos="0 0 0.05">
        <joint name="j1" pos="0.02 -0.01 0.03" axis="0 0 1" range="-2 2"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.2" size="0.03" mass="1"/>
        <body name="link2" pos="0 0 0.2">
          <joint name="j2" pos="-0.03 0.02 0.01" axis="0 1 0" range="-1.5 1.5" ref="0.4"/>
          <joint name="j3" pos="0.05 0 -0.02" axis="1 0 0.2" range="-1 1"/>
          <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.025" mass="0.8"/>
          <body name="link3" pos="0.25 0 0">
            <joint name="j4" pos="0.01 0.04 0" axis="0 1 0" range="-2.5 0.5"/>
            <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.5"/>
            <site name="end_effector" pos="0.2 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j1" ctrlrange="-20 20"/>
    <motor joint="j2" ctrlrange="-20 20"/>
    <motor joint="j3" ctrlrange="-20 20"/>
    <motor joint="j4" ctrlrange="-10 10"/>
  </actuator>
</mujoco>
