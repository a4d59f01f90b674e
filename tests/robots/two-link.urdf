<?xml version="1.0"?>
<!-- exoctl construct corpus (URDF): joint origins with rpy, an off-axis joint axis, inertials
     with origin rpy and products of inertia, a continuous joint, a fixed-joint child link
     (tool_link) and a jointless link mid-chain (bracket); effort limits make the joints
     actuated. -->
<robot name="two-link">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0.01 0.02 0.1" rpy="0.1 -0.2 0.3"/>
      <mass value="1.2"/>
      <inertia ixx="0.011" ixy="0.001" ixz="-0.0005" iyy="0.012" iyz="0.0007" izz="0.004"/>
    </inertial>
  </link>
  <link name="bracket">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.12 0 0" rpy="0.3 0.1 -0.2"/>
      <mass value="0.8"/>
      <inertia ixx="0.002" ixy="0.0001" ixz="0" iyy="0.006" iyz="-0.0002" izz="0.007"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.1 0.01 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/>
    </inertial>
  </link>
  <link name="tool_link"/>
  <joint name="shoulder_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.05" rpy="0 0 0.4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="20" velocity="2"/>
  </joint>
  <joint name="bracket_mount" type="fixed">
    <parent link="link1"/>
    <child link="bracket"/>
    <origin xyz="0.01 0 0.2" rpy="0.2 -0.1 0.3"/>
  </joint>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="bracket"/>
    <child link="link2"/>
    <origin xyz="0 0.02 0.03" rpy="-0.3 0.2 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="20" velocity="2"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.25 0 0" rpy="0.1 0 -0.2"/>
    <axis xyz="0.3 0.4 0.866"/>
    <limit effort="10" velocity="3"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="link3"/>
    <child link="tool_link"/>
    <origin xyz="0.2 0 0.01" rpy="0 0.5 0"/>
  </joint>
</robot>
