<!-- exoctl construct corpus: euler angles, eulerseq XYX, extrinsic (fixed axes) -->
<mujoco model="orient-euler-exyx">
  <compiler angle="radian" eulerseq="XYX"/>
  <worldbody>
    <body name="base" pos="0.1 -0.2 0.5" euler="0.5 0.1 -0.3">
      <geom type="box" size="0.05 0.05 0.02" mass="1"/>
      <body name="shoulder" pos="0 0 0.05" euler="0.3 -0.2 0.5">
        <joint name="j1" type="hinge" axis="0 0 1" range="-2 2" damping="0.1" armature="0.01"/>
        <inertial pos="0.01 0.02 0.1" mass="1.2" fullinertia="0.011 0.012 0.004 0.001 -0.0005 0.0007"/>
        <body name="upper" pos="0 0.02 0.2" euler="0.1 0.4 -0.3">
          <joint name="j2" type="hinge" axis="0 1 0" range="-1.5 1.5" armature="0.005"/>
          <inertial pos="0.1 0 0" quat="0.9 0.1 0.3 -0.2" mass="0.8" diaginertia="0.002 0.006 0.007"/>
          <body name="fore" pos="0.25 0 0" euler="-0.6 0.2 0.25">
            <joint name="j3" type="hinge" axis="0.3 0.4 0.866" range="-2.5 0.5"/>
            <inertial pos="0.1 0.01 0" mass="0.5" diaginertia="0.001 0.003 0.003"/>
            <site name="end_effector" pos="0.2 0 0.01" euler="0.2 0.2 -0.4"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j1" gear="1" ctrlrange="-20 20"/>
    <motor joint="j2" gear="1" ctrlrange="-20 20"/>
    <motor joint="j3" gear="1" ctrlrange="-10 10"/>
  </actuator>
</mujoco>
