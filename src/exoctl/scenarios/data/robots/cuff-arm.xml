<!--
  cuff-arm: a 7-DOF arm with three cuff force/torque sensors, written for exoctl's tests (issue 25):
  a robot that is not the EXO-UL7 for the admittance kinds (`scenario.robot`). Not a device; every
  number is an ESTIMATE [E] chosen to differ from the EXO-UL7 while a 1.75 m person can wear it.
    - joint order: shoulder flexion, abduction, rotation; elbow; forearm pronation; wrist
      deviation, then flexion (the EXO-UL7 has abduction first and flexion last);
    - lengths: upper arm 0.30 m, forearm 0.24 m, wrist to grip 0.07 m;
    - masses: upper arm 1.5 kg, forearm 0.9 kg, wrist and handle 0.5 kg;
    - joint names of its own, so the person's arm is fitted onto the handle by least squares.
  What the admittance kinds need of it: the sites upper_arm_sensor, forearm_sensor and
  handle_sensor (six-axis sensors; each site's body is the cuff the person's segment is strapped
  to) and the task frame end_effector. No <custom> safety model: no range margin, no brakes.

  Frames: world = base = shoulder centre; x anterior, y left, z up. Zero configuration: arm
  hanging, elbow straight.
-->
<mujoco model="cuff-arm">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.0005" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.6 0.7 0.6 1"/>
    <joint limited="true"/>
  </default>

  <worldbody>
    <body name="mount">
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <body name="link1">
        <joint name="j1_flexion" axis="0 -1 0" range="-0.8 2.5" armature="0.03" damping="0.6"/>
        <inertial pos="0 -0.05 0.02" mass="0.3" diaginertia="0.0004 0.0004 0.0003"/>
        <body name="link2">
          <joint name="j2_abduction" axis="-1 0 0" range="-0.5 2.4" armature="0.03" damping="0.6"/>
          <inertial pos="0 -0.06 0" mass="0.3" diaginertia="0.0004 0.0004 0.0003"/>
          <body name="link3">
            <joint name="j3_rotation" axis="0 0 1" range="-1.4 1.2" armature="0.015" damping="0.4"/>
            <inertial pos="0 0 -0.15" mass="0.8" diaginertia="0.0065 0.0065 0.0007"/>
            <geom type="capsule" fromto="0 -0.06 0 0 -0.06 -0.30" size="0.02"/>
            <body name="upper_cuff" pos="0 -0.06 -0.14" quat="0.7071067811865476 -0.7071067811865476 0 0">
              <inertial pos="0 0 0.02" mass="0.1" diaginertia="0.0001 0.0001 0.00008"/>
              <site name="upper_arm_sensor" size="0.01"/>
            </body>
            <body name="link4" pos="0 0 -0.30">
              <joint name="j4_elbow" axis="0 -1 0" range="0 2.4" armature="0.015" damping="0.4"/>
              <inertial pos="0 0 -0.05" mass="0.4" diaginertia="0.0008 0.0008 0.0004"/>
              <body name="link5" pos="0 0 -0.07">
                <joint name="j5_pronation" axis="0 0 1" range="-1.3 1.3" armature="0.003" damping="0.1"/>
                <inertial pos="0 0 -0.08" mass="0.4" diaginertia="0.0009 0.0009 0.0003"/>
                <geom type="capsule" fromto="0 -0.035 0 0 -0.035 -0.17" size="0.015"/>
                <body name="lower_cuff" pos="0 -0.035 -0.09" quat="0.7071067811865476 -0.7071067811865476 0 0">
                  <inertial pos="0 0 0.02" mass="0.1" diaginertia="0.0001 0.0001 0.00008"/>
                  <site name="forearm_sensor" size="0.01"/>
                </body>
                <body name="link6" pos="0 0 -0.17">
                  <joint name="j6_deviation" axis="0 -1 0" range="-0.5 0.4" armature="0.003" damping="0.1"/>
                  <inertial pos="0 0 -0.02" mass="0.2" diaginertia="0.00015 0.00015 0.0002"/>
                  <body name="link7">
                    <joint name="j7_wrist_flexion" axis="1 0 0" range="-1.2 1.3" armature="0.003" damping="0.1"/>
                    <inertial pos="0 0 -0.035" mass="0.2" diaginertia="0.0002 0.0002 0.0002"/>
                    <geom type="capsule" fromto="0 0 0 0 0 -0.07" size="0.012"/>
                    <body name="grip" pos="0 0 -0.07">
                      <inertial pos="0 0 0" mass="0.1" diaginertia="0.0001 0.0001 0.00008"/>
                      <site name="handle_sensor" size="0.01"/>
                      <site name="end_effector" size="0.005"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="j1_flexion" joint="j1_flexion" ctrlrange="-50 50"/>
    <motor name="j2_abduction" joint="j2_abduction" ctrlrange="-50 50"/>
    <motor name="j3_rotation" joint="j3_rotation" ctrlrange="-25 25"/>
    <motor name="j4_elbow" joint="j4_elbow" ctrlrange="-25 25"/>
    <motor name="j5_pronation" joint="j5_pronation" ctrlrange="-6 6"/>
    <motor name="j6_deviation" joint="j6_deviation" ctrlrange="-6 6"/>
    <motor name="j7_wrist_flexion" joint="j7_wrist_flexion" ctrlrange="-6 6"/>
  </actuator>

  <sensor>
    <force name="upper_arm_sensor_force" site="upper_arm_sensor"/>
    <torque name="upper_arm_sensor_torque" site="upper_arm_sensor"/>
    <force name="forearm_sensor_force" site="forearm_sensor"/>
    <torque name="forearm_sensor_torque" site="forearm_sensor"/>
    <force name="handle_sensor_force" site="handle_sensor"/>
    <torque name="handle_sensor_torque" site="handle_sensor"/>
  </sensor>
</mujoco>
