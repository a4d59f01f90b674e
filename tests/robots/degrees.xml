<!-- exoctl construct corpus: angle="degree" (orientations, joint ranges and the reference in
     degrees; MuJoCo converts them to radians) -->
<mujoco model="degrees">
  <compiler angle="degree"/>
  <worldbody>
    <body name="base" pos="0 0 0.4" euler="10 -20 30">
      <geom type="box" size="0.05 0.05 0.02" mass="1"/>
      <body name="link1" pos="0 0 0.05" axisangle="0 1 0 15">
        <joint name="j1" axis="0 0 1" range="-120 120"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.2" size="0.03" mass="1"/>
        <body name="link2" pos="0 0 0.2" euler="0 45 0">
          <joint name="j2" axis="0 1 0" range="-90 90" ref="20"/>
          <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.025" mass="0.8"/>
          <body name="link3" pos="0.25 0 0">
            <joint name="j3" axis="0 1 0" range="-140 30"/>
            <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.5"/>
            <site name="end_effector" pos="0.2 0 0" euler="0 0 60"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j1" ctrlrange="-20 20"/>
    <motor joint="j2" ctrlrange="-20 20"/>
    <motor joint="j3" ctrlrange="-10 10"/>
  </actuator>
</mujoco>
