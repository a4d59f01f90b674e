<!-- exoctl construct corpus, refused: a ball joint (exoctl supports hinges and slides) -->
<mujoco model="ball">
  <worldbody>
    <body name="link1" pos="0 0 0.3">
      <joint name="j1" axis="0 0 1"/>
      <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="1"/>
      <body name="link2" pos="0.2 0 0">
        <joint name="wrist_ball" type="ball"/>
        <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.02" mass="0.5"/>
      </body>
    </body>
  </worldbody>
</mujoco>
