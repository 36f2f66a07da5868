<?xml version="1.0"?>
<!-- INVALID XML: the <link name="link1"> element is never closed (its </link> is missing)
     and the closing </robot> then mismatches. Must fail at the XML level with a parse error. -->
<robot name="bad_xml_syntax">
  <link name="base_link"/>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="2.0" effort="50"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="0.05 0 0" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  <joint name="tool_joint" type="fixed">
    <parent link="link1"/><child link="tool"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
