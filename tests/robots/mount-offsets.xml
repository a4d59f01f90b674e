<!-- exoctl construct corpus: jointless bodies with position and orientation offsets at the root
     (an arm mounted on a stand) and in the middle of the chain (a fixed bracket between links) -->
<mujoco model="mount-offsets">
  <compiler angle="radian"/>
  <worldbody>
    <body name="stand" pos="0.3 -0.1 0.8" quat="0.92 0 0 0.39">
      <geom type="cylinder" size="0.04 0.4" mass="3"/>
      <body name="mount" pos="0 0.05 0.4" euler="0.2 0 -0.1">
        <geom type="box" size="0.05 0.05 0.02" mass="0.5"/>
        <body name="link1" pos="0 0 0.03" quat="0.98 0.1 0 0.17">
          <joint name="j1" axis="0 0 1" range="-2 2" armature="0.01"/>
          <geom type="capsule" fromto="0 0 0 0 0 0.2" size="0.03" mass="1"/>
          <body name="bracket" pos="0.01 0.02 0.22" euler="0.4 -0.3 0.2">
            <geom type="box" size="0.03 0.02 0.02" mass="0.3"/>
            <body name="link2" pos="0 0 0.03" axisangle="1 0 0 0.3">
              <joint name="j2" axis="0 1 0" range="-1.5 1.5"/>
              <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.025" mass="0.8"/>
              <body name="link3" pos="0.25 0 0">
                <joint name="j3" axis="0 1 0" range="-2.5 0.5" damping="0.05"/>
                <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.5"/>
                <site name="end_effector" pos="0.2 0 0"/>
              </body>
            </body>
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
