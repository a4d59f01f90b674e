<!-- exoctl construct corpus: no <inertial> anywhere; MuJoCo infers mass, centre of mass and
     inertia from the geoms (several geoms per body, offset and rotated) -->
<mujoco model="inertia-from-geoms">
  <compiler angle="radian" inertiafromgeom="true"/>
  <worldbody>
    <body name="base" pos="0 0 0.3">
      <geom type="box" size="0.06 0.06 0.02" density="2000"/>
      <body name="link1" pos="0 0 0.03">
        <joint name="j1" axis="0 0 1" range="-2 2"/>
        <geom type="cylinder" fromto="0 0 0 0 0 0.15" size="0.03" density="1500"/>
        <geom type="sphere" pos="0.02 0.01 0.15" size="0.035" density="800"/>
        <body name="link2" pos="0 0 0.15">
          <joint name="j2" axis="0 1 0" range="-1.5 1.5"/>
          <geom type="box" pos="0.12 0.01 0" euler="0.2 0.3 0.1" size="0.12 0.02 0.015" density="2700"/>
          <geom type="ellipsoid" pos="0.24 0 0" size="0.03 0.02 0.025" density="1000"/>
          <body name="link3" pos="0.25 0 0">
            <joint name="j3" axis="0 1 0" range="-2 2"/>
            <geom type="capsule" fromto="0 0 0 0.18 0.02 0" size="0.018" density="1200"/>
            <site name="end_effector" pos="0.2 0.02 0"/>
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
