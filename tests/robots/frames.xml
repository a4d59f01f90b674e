<!-- exoctl construct corpus: <frame> elements (nested, with pos and orientation) around bodies,
     joints' bodies and sites -->
<mujoco model="frames">
  <compiler angle="radian"/>
  <worldbody>
    <frame pos="0.1 0.2 0.3" euler="0 0 0.5">
      <frame pos="0 0 0.1" axisangle="1 0 0 0.2">
        <body name="link1">
          <joint name="j1" axis="0 0 1" range="-2 2"/>
          <geom type="capsule" fromto="0 0 0 0 0 0.2" size="0.03" mass="1"/>
          <frame pos="0 0 0.2" quat="0.98 0 0.2 0">
            <body name="link2">
              <joint name="j2" axis="0 1 0" range="-1.5 1.5"/>
              <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.025" mass="0.8"/>
              <body name="link3" pos="0.25 0 0">
                <joint name="j3" axis="0 1 0" range="-2.5 0.5"/>
                <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.5"/>
                <frame pos="0.2 0 0" zaxis="1 0 0">
                  <site name="end_effector"/>
                </frame>
              </body>
            </body>
          </frame>
        </body>
      </frame>
    </frame>
  </worldbody>
  <actuator>
    <motor joint="j1" ctrlrange="-20 20"/>
    <motor joint="j2" ctrlrange="-20 20"/>
    <motor joint="j3" ctrlrange="-10 10"/>
  </actuator>
</mujoco>
