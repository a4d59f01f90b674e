<!--
  EXO-UL7: 7-DOF upper-limb exoskeleton of Yu, Rosen, Li, "PID Admittance Control for an Upper
  Limb Exoskeleton" (seed 000, Sec. II, Figs. 1-2). Right arm.

  The published D-H table, masses and gear ratios were not found (../shared/REFERENCE.md).
  Every number below is an ESTIMATE [E] unless tagged [S]:
    [E] lengths: upper arm 0.28 m, forearm 0.27 m, wrist to grip 0.09 m (anthropometric).
    [E] link masses: upper arm 2.0 kg (links 1-3 + cuff), forearm 1.2 kg (links 4-5 + cuff),
        wrist/handle 0.7 kg (links 6-7 + handle); split between links by judgement.
    [E] inertias: solid cylinders of radius 0.04 m about each link's own axis.
    [E] joint ranges: clinical ranges of motion (REFERENCE.md), narrowed where the exoskeleton
        can not follow (elbow hyper-extension).
    [E] armature, damping, torque limits: not in REFERENCE.md; judged from devices of this size.
  [S] structure: J1-J3 shoulder abduction/adduction, flexion/extension, internal/external
      rotation with axes meeting at the shoulder centre; J4 elbow flexion/extension; J5-J7
      forearm pronation/supination, wrist flexion/extension, radial/ulnar deviation with axes
      meeting at the wrist centre; ATI Mini40 F/T sensors at the upper-arm cuff (after J3),
      forearm cuff (after J5) and handle (after J7).

  Frames: world = base = shoulder centre; x anterior, y left (medial for this right arm), z up.
  Zero configuration: arm hanging, elbow straight, palm facing the body, hand pointing down.
  Positive joint angles: abduction, flexion, internal rotation, elbow flexion, pronation,
  wrist flexion, radial deviation.
  Each F/T sensor is a jointless body between the link and the cuff: MuJoCo's force/torque
  sensors at its site read the wrench the cuff exerts on the link, in the sensor frame.
-->
<mujoco model="exo-ul7">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.0005" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.7 0.7 0.75 1"/>
    <joint limited="true"/>
  </default>

  <worldbody>
    <light pos="0 -1 1.5" dir="0 1 -1"/>
    <body name="base">
      <!-- Fixed mount: its inertia never moves; pinocchio's parser needs one on every body. -->
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <geom type="box" size="0.05 0.05 0.05" pos="-0.12 -0.08 0.12" rgba="0.3 0.3 0.35 1"/>
      <body name="shoulder_abduction_link">
        <joint name="shoulder_abduction" axis="-1 0 0" range="-0.5236 2.6180"
               armature="0.02" damping="0.5"/>
        <inertial pos="0 -0.06 0.06" mass="0.4" diaginertia="0.000493 0.000493 0.00032"/>
        <geom type="capsule" fromto="-0.08 -0.1 0.08 0 -0.1 0.08" size="0.02"/>
        <body name="shoulder_flexion_link">
          <joint name="shoulder_flexion" axis="0 -1 0" range="-0.8727 2.6180"
                 armature="0.02" damping="0.5"/>
          <inertial pos="0 -0.08 0" mass="0.4" diaginertia="0.000493 0.000493 0.00032"/>
          <geom type="capsule" fromto="0 -0.1 0.08 0 -0.1 -0.02" size="0.02"/>
          <body name="upper_arm_link">
            <joint name="shoulder_rotation" axis="0 0 1" range="-1.5708 1.2217"
                   armature="0.01" damping="0.3"/>
            <inertial pos="0 0 -0.14" mass="1.1" diaginertia="0.007627 0.007627 0.00088"/>
            <geom type="capsule" fromto="0 -0.05 -0.02 0 -0.05 -0.28" size="0.02"/>
            <!-- Force Sensor-1: off the rotation axis, 0.05 m lateral; sensor z points medially. -->
            <body name="upper_arm_cuff" pos="0 -0.05 -0.16" quat="0.7071067811865476 -0.7071067811865476 0 0">
              <inertial pos="0 0 0.02" mass="0.1" diaginertia="0.0000933 0.0000933 0.00008"/>
              <geom type="cylinder" size="0.02 0.01" rgba="0.9 0.5 0.2 1"/>
              <site name="upper_arm_sensor" size="0.01"/>
            </body>
            <body name="elbow_link" pos="0 0 -0.28">
              <joint name="elbow_flexion" axis="0 -1 0" range="0 2.5307"
                     armature="0.01" damping="0.3"/>
              <inertial pos="0 0 -0.07" mass="0.7" diaginertia="0.001423 0.001423 0.00056"/>
              <geom type="capsule" fromto="0 0 0 0 0 -0.10" size="0.025"/>
              <body name="forearm_link" pos="0 0 -0.10">
                <joint name="forearm_pronation" axis="0 0 1" range="-1.3963 1.3963"
                       armature="0.002" damping="0.1"/>
                <inertial pos="0 0 -0.065" mass="0.4" diaginertia="0.000723 0.000723 0.00032"/>
                <geom type="capsule" fromto="0 -0.04 0 0 -0.04 -0.17" size="0.015"/>
                <!-- Force Sensor-2: 0.04 m off the forearm axis, sensor frame rotated 90 deg about x. -->
                <body name="forearm_cuff" pos="0 -0.04 -0.10" quat="0.7071067811865476 -0.7071067811865476 0 0">
                  <inertial pos="0 0 0.02" mass="0.1" diaginertia="0.0000933 0.0000933 0.00008"/>
                  <geom type="cylinder" size="0.02 0.01" rgba="0.9 0.5 0.2 1"/>
                  <site name="forearm_sensor" size="0.01"/>
                </body>
                <body name="wrist_flexion_link" pos="0 0 -0.17">
                  <joint name="wrist_flexion" axis="1 0 0" range="-1.2217 1.3963"
                         armature="0.002" damping="0.1"/>
                  <inertial pos="0 0 -0.025" mass="0.3" diaginertia="0.000183 0.000183 0.00024"/>
                  <geom type="sphere" size="0.025"/>
                  <body name="wrist_deviation_link">
                    <joint name="wrist_deviation" axis="0 -1 0" range="-0.5236 0.3491"
                           armature="0.002" damping="0.1"/>
                    <inertial pos="0 0 -0.045" mass="0.3" diaginertia="0.000323 0.000323 0.00024"/>
                    <geom type="capsule" fromto="0 0 0 0 0 -0.09" size="0.012"/>
                    <!-- Force Sensor-3 at the grip; the task frame (end_effector) is the same point. -->
                    <body name="handle" pos="0 0 -0.09">
                      <inertial pos="0 0 0" mass="0.1" diaginertia="0.0000933 0.0000933 0.00008"/>
                      <geom type="cylinder" size="0.015 0.05" quat="0.7071067811865476 0.7071067811865476 0 0" rgba="0.9 0.5 0.2 1"/>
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
    <motor name="shoulder_abduction" joint="shoulder_abduction" ctrlrange="-40 40"/>
    <motor name="shoulder_flexion" joint="shoulder_flexion" ctrlrange="-40 40"/>
    <motor name="shoulder_rotation" joint="shoulder_rotation" ctrlrange="-20 20"/>
    <motor name="elbow_flexion" joint="elbow_flexion" ctrlrange="-20 20"/>
    <motor name="forearm_pronation" joint="forearm_pronation" ctrlrange="-5 5"/>
    <motor name="wrist_flexion" joint="wrist_flexion" ctrlrange="-5 5"/>
    <motor name="wrist_deviation" joint="wrist_deviation" ctrlrange="-5 5"/>
  </actuator>

  <!-- exoctl's safety model of this robot, all [E] (judged, not sourced):
       rom_margin_deg          the robot's mechanical range (the joint ranges above, its end stops)
                               beyond the patient's range of motion, on each side of every joint;
       emergency stop, per actuator (exoctl/safety.hpp, exoctl/sim/simulation.hpp): the damping of
       the drive with its motor phases shorted, b = (N k_t)^2 / R, taken as 0.5 N m s/rad per N m
       of torque limit; the holding brake's slip torque, 1.5 x the torque limit, and torsional
       stiffness, 100 N m/rad per N m of torque limit; the brake's engagement delay, s. -->
  <custom>
    <numeric name="exoctl_rom_margin_deg" data="2"/>
    <numeric name="exoctl_short_circuit_damping" data="20 20 10 10 2.5 2.5 2.5"/>
    <numeric name="exoctl_holding_brake_torque" data="60 60 30 30 7.5 7.5 7.5"/>
    <numeric name="exoctl_holding_brake_stiffness" data="4000 4000 2000 2000 500 500 500"/>
    <numeric name="exoctl_holding_brake_delay_s" data="0.05"/>
  </custom>

  <sensor>
    <force name="upper_arm_sensor_force" site="upper_arm_sensor"/>
    <torque name="upper_arm_sensor_torque" site="upper_arm_sensor"/>
    <force name="forearm_sensor_force" site="forearm_sensor"/>
    <torque name="forearm_sensor_torque" site="forearm_sensor"/>
    <force name="handle_sensor_force" site="handle_sensor"/>
    <torque name="handle_sensor_torque" site="handle_sensor"/>
  </sensor>
</mujoco>
