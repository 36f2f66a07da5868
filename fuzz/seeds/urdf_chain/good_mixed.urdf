<?xml version="1.0"?>
<!-- VALID: a small chain base -> tool that mixes joint kinds and awkward but legal details.
     Chain joints, in order:
       j1  revolute    axis "0 0 1"
       j2  revolute    axis "1 1 0"      (not normalised: must become (1,1,0)/sqrt 2)
       j3  prismatic   axis "0 3 4"      (not normalised: must become (0,0.6,0.8))
       f1  fixed       rpy "0 0.5 0"     (folded into the next joint's placement)
       j4  continuous  axis "0 -1 0"     (negative axis; no position limits)
       j5  revolute    no <axis> element (URDF default "1 0 0")
       j6  prismatic   axis "-1 2 2"     (not normalised: must become (-1,2,2)/3)
       tool_joint fixed
     Every origin on the chain has non-zero rpy, and the inertials have off-diagonal terms
     and, on link2 and link4, rotated frames.
     Off the chain: side_joint (revolute, link2 -> side_link, a branch carrying mass); it
     does not move the tool and is locked (the fixture locks it at 0.3 rad). -->
<robot name="good_mixed">
  <link name="base"/>

  <joint name="j1" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" velocity="2.0" effort="80"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.01 0.02 0.08" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.025" iyz="0.0015" izz="0.01"/>
    </inertial>
  </link>

  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.05 0 0.2" rpy="0.4 -0.2 0.1"/>
    <axis xyz="1 1 0"/>
    <limit lower="-2.0" upper="2.2" velocity="2.0" effort="60"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.15 -0.01 0.02" rpy="0.1 0.2 -0.3"/>
      <mass value="1.5"/>
      <inertia ixx="0.004" ixy="0.0002" ixz="0.0001" iyy="0.012" iyz="-0.0003" izz="0.011"/>
    </inertial>
  </link>

  <joint name="side_joint" type="revolute">
    <parent link="link2"/><child link="side_link"/>
    <origin xyz="0.1 0.05 0" rpy="0 0.3 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" velocity="1.0" effort="10"/>
  </joint>
  <link name="side_link">
    <inertial>
      <origin xyz="0.05 0.02 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0006" iyz="0" izz="0.0005"/>
    </inertial>
  </link>

  <joint name="j3" type="prismatic">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.3 0 0.02" rpy="-0.3 0.1 0.25"/>
    <axis xyz="0 3 4"/>
    <limit lower="-0.1" upper="0.2" velocity="0.5" effort="200"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0.01 0.05" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.003" ixy="0" ixz="0.0002" iyy="0.003" iyz="0" izz="0.001"/>
    </inertial>
  </link>

  <joint name="f1" type="fixed">
    <parent link="link3"/><child link="link3b"/>
    <origin xyz="0.1 0.02 0" rpy="0 0.5 0"/>
  </joint>
  <link name="link3b">
    <inertial>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0003"/>
    </inertial>
  </link>

  <joint name="j4" type="continuous">
    <parent link="link3b"/><child link="link4"/>
    <origin xyz="0.05 0 0.12" rpy="0.2 0 -0.15"/>
    <axis xyz="0 -1 0"/>
    <limit velocity="3.0" effort="30"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0.1 0 0.01" rpy="0 0.3 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.001" ixy="0.0001" ixz="0" iyy="0.004" iyz="0" izz="0.0042"/>
    </inertial>
  </link>

  <joint name="j5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0.2 0.01 0" rpy="0.2 0.3 -0.4"/>
    <limit lower="-2.8" upper="2.8" velocity="3.0" effort="20"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0008" iyz="0.00005" izz="0.0007"/>
    </inertial>
  </link>

  <joint name="j6" type="prismatic">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0.08 0 0.01" rpy="-0.1 0.15 0.05"/>
    <axis xyz="-1 2 2"/>
    <limit lower="-0.05" upper="0.05" velocity="0.3" effort="100"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.00005"/>
    </inertial>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link6"/><child link="tool"/>
    <origin xyz="0.03 -0.02 0.06" rpy="0.1 -0.2 0.3"/>
  </joint>
  <link name="tool"/>
</robot>
