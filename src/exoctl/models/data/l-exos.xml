<!--
  L-Exos: 5-DOF light exoskeleton of Lugo-Villeda, Frisoli, Parra-Vega, Bergamasco,
  "Regressor-Free Force/Position Control of Fixed-Base Exoskeletons for Rehabilitation Tasks"
  (seed 003, Sec. V, Table I). Right arm; joints 1-4 actuated, joint 5 (pronation/supination)
  passive and only measured; 3-axis force sensor at the handle.

  Kinematics [S] follow Table I (standard D-H, A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)):
      i   d_i  a_i  alpha_i   theta_i
      0   0    0    -alpha0   0            (inclination of the base frame)
      1   d1   0    -pi/2     q1 - pi/2
      2   0    0    -pi/2     q2 + pi/2
      3   d3   0    -pi/2     q3
      4   0    0    +pi/2     q4
      5   d5   0    0         q5
  Reading of the garbled table: alpha_2 prints as "pi^2/2pi" and is read as -pi/2, the sign for
  which the arm at q = 0 points forward-down, away from the mount (+pi/2 points it back up at
  the base and puts the Sec. VI line at q1 ~ 180 deg); alpha_4 prints as "pi^2/2" and is read as
  +pi/2; alpha_3 is blank and is read as -pi/2, the value for which the elbow is straight at
  q4 = 0. Each body below is the frame in which its joint turns (frame i-1 carries q_i); a
  child's pos/quat is Rz(offset) Tz(d) Rx(alpha) of its parent's row.

  Numbers are ESTIMATES [E] (the numeric D-H values and masses were not found):
    [E] alpha0 = 45 deg (REFERENCE.md: 30-45 deg), d3 = 0.29 m, d5 = 0.27 m (REFERENCE.md ranges).
    [E] d1 = 0.66 m. REFERENCE.md estimates d1 ~ 0, but then X(T) = (188, 882, 219) mm of Sec. VI
        lies 0.93 m from the base, beyond the 0.56 m reach of d3 + d5; with d1 = 0.66 m both
        reaching end points lie 0.46-0.52 m from the shoulder, inside the workspace.
    [E] masses: 11 kg of moving mass (REFERENCE.md), split 3.0/2.0/2.5/2.0/1.4 kg over links 1-5
        plus 0.1 kg of handle and sensor; inertias of solid cylinders (radius 0.05 m).
    [E] joint ranges, armature (reflected rotor inertia through the tendon-pulley drive),
        viscous damping (B_0 of Eq. 3) and torque limits: judged, not sourced.
  Gravity is -z of the base frame b (the frame of the Sec. VI coordinates).
-->
<mujoco model="l-exos">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.0001" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.7 0.7 0.75 1"/>
    <joint limited="true"/>
  </default>

  <worldbody>
    <light pos="1 0 1.5" dir="-1 0 -1"/>
    <geom name="base" type="cylinder" size="0.03 0.02" rgba="0.3 0.3 0.35 1"/>
    <!-- Frame 0: Rx(-alpha0), alpha0 = 45 deg. It sits on link1 rather than on a fixed base body:
         pinocchio's MJCF parser drops the placement of a jointless body for its children. -->
    <body name="link1" quat="0.9238795325112867 -0.3826834323650898 0 0">
        <joint name="q1" axis="0 0 1" range="-1.5708 1.5708" armature="0.05" damping="0.5"/>
        <inertial pos="0.08 0 0.45" mass="3.0" diaginertia="0.1108 0.1108 0.00375"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.66" size="0.02"/>
        <!-- Frame 1: Rz(-pi/2) Tz(d1) Rx(-pi/2), d1 = 0.66 m; origin at the shoulder centre. -->
        <body name="link2" pos="0 0 0.66" quat="0.5 -0.5 0.5 -0.5">
          <joint name="q2" axis="0 0 1" range="-1.5708 1.5708" armature="0.05" damping="0.5"/>
          <inertial pos="0 0.05 0" mass="2.0" diaginertia="0.0029 0.0029 0.0025"/>
          <geom type="sphere" size="0.04"/>
          <!-- Frame 2: Rz(+pi/2) Rx(-pi/2); z2 is the upper-arm axis. -->
          <body name="link3" quat="0.5 -0.5 -0.5 0.5">
            <joint name="q3" axis="0 0 1" range="-1.5708 1.5708" armature="0.03" damping="0.3"/>
            <inertial pos="0 0 0.145" mass="2.5" diaginertia="0.01908 0.01908 0.003125"/>
            <geom type="capsule" fromto="0 0 0 0 0 0.29" size="0.025"/>
            <!-- Frame 3: Tz(d3) Rx(-pi/2), d3 = 0.29 m; z3 is the elbow axis. -->
            <body name="link4" pos="0 0 0.29" quat="0.7071067811865476 -0.7071067811865476 0 0">
              <joint name="q4" axis="0 0 1" range="0 2.2689" armature="0.03" damping="0.3"/>
              <inertial pos="0 -0.1 0" mass="2.0" diaginertia="0.0134 0.0025 0.0134"/>
              <geom type="sphere" size="0.035"/>
              <!-- Frame 4: Rx(+pi/2); z4 is the forearm (pronation/supination) axis. -->
              <body name="link5" quat="0.7071067811865476 0.7071067811865476 0 0">
                <joint name="q5" axis="0 0 1" range="-1.5708 1.5708" damping="0.05"/>
                <inertial pos="0 0 0.19" mass="1.4" diaginertia="0.00938 0.00938 0.00175"/>
                <geom type="capsule" fromto="0 0 0 0 0 0.27" size="0.02"/>
                <!-- Frame 5: Tz(d5), d5 = 0.27 m: the handle and its 3-axis force sensor. -->
                <body name="handle" pos="0 0 0.27">
                  <inertial pos="0 0 0" mass="0.1" diaginertia="0.0001 0.0001 0.0001"/>
                  <geom type="cylinder" size="0.015 0.05" quat="0.7071067811865476 0.7071067811865476 0 0" rgba="0.9 0.5 0.2 1"/>
                  <site name="handle_sensor" size="0.01"/>
                  <site name="end_effector" size="0.005"/>
                </body>
              </body>
            </body>
          </body>
        </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="q1" joint="q1" ctrlrange="-30 30"/>
    <motor name="q2" joint="q2" ctrlrange="-30 30"/>
    <motor name="q3" joint="q3" ctrlrange="-20 20"/>
    <motor name="q4" joint="q4" ctrlrange="-20 20"/>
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
    <numeric name="exoctl_short_circuit_damping" data="15 15 10 10"/>
    <numeric name="exoctl_holding_brake_torque" data="45 45 30 30"/>
    <numeric name="exoctl_holding_brake_stiffness" data="3000 3000 2000 2000"/>
    <numeric name="exoctl_holding_brake_delay_s" data="0.05"/>
  </custom>

  <sensor>
    <force name="handle_sensor_force" site="handle_sensor"/>
  </sensor>
</mujoco>
