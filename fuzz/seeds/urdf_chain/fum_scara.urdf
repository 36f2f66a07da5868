<?xml version="1.0"?>
<!--
  FUM SCARA, planar part (joints 1 and 2 only; the vertical axis and the wrist are left out).
  Link lengths l1 = 0.4 m, l2 = 0.3 m. The inertial values are the assumed ones of
  PlantParams::fum_scara() in crates/impmap/src/plant/dynamics.rs:
    link 1: uniform rod 4.0 kg over 0.4 m + 3.0 kg at the elbow
            -> mass 7.0 kg, COM 2/7 m along x, izz about the COM 0.12190476190476207 kg m^2
    link 2: uniform rod 2.0 kg over 0.3 m + 1.5 kg at the tip
            -> mass 3.5 kg, COM 0.75/3.5 m along x, izz about the COM 0.03428571428571428 kg m^2
  ixx is a small positive placeholder (1e-3 kg m^2) and iyy = izz (slender rod along x); with
  both joint axes vertical only izz enters the dynamics. Rotor inertia (armature) is not part
  of URDF; see README.md.
  Licence: MIT OR Apache-2.0.
-->
<robot name="fum_scara">
  <link name="base_link"/>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="3.0" effort="40.0"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.2857142857142857 0 0" rpy="0 0 0"/>
      <mass value="7.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.12190476190476207" iyz="0" izz="0.12190476190476207"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="3.0" effort="20.0"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.21428571428571427 0 0" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.03428571428571428" iyz="0" izz="0.03428571428571428"/>
    </inertial>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>

  <link name="tool"/>
</robot>
