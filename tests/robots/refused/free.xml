<!-- exoctl construct corpus, refused: a free joint (exoctl supports hinges and slides) -->
<mujoco model="free">
  <worldbody>
    <body name="floating_base" pos="0 0 0.3">
      <freejoint name="root"/>
      <geom type="box" size="0.1 0.1 0.02" mass="1"/>
      <body name="link1" pos="0 0 0.03">
        <joint name="j1" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="1"/>
      </body>
    </body>
  </worldbody>
</mujoco>
