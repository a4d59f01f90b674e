<!-- exoctl construct corpus: slide joints (a vertical lift and an off-axis telescopic link)
     mixed with hinges, one slide with a reference position -->
<mujoco model="slides">
  <compiler angle="radian"/>
  <worldbody>
    <body name="base" pos="0 0 0.2" euler="0 0 0.3">
      <geom type="box" size="0.1 0.1 0.02" mass="2"/>
      <body name="carriage" pos="0 0 0.05">
        <joint name="lift" type="slide" axis="0 0 1" range="0 0.4" damping="5" armature="0.2"/>
        <geom type="box" size="0.05 0.05 0.05" mass="1.5"/>
        <body name="link1" pos="0 0 0.06">
          <joint name="j1" axis="0 1 0" range="-1.2 1.2"/>
          <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.025" mass="0.8"/>
          <body name="telescope" pos="0.2 0 0">
            <joint name="extend" type="slide" pos="0.01 0 0" axis="1 0.1 0" range="-0.05 0.15" ref="0.02"/>
            <geom type="capsule" fromto="0 0 0 0.15 0 0" size="0.018" mass="0.4"/>
            <site name="end_effector" pos="0.15 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="lift" ctrlrange="-100 100"/>
    <motor joint="j1" ctrlrange="-20 20"/>
    <motor joint="extend" ctrlrange="-50 50"/>
  </actuator>
</mujoco>
