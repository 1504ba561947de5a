<?xml version="1.0"?>
<!-- Seed: two links on a spherical joint, default origins and axis. Mutated: an entity declaration (refused). -->
<!DOCTYPE robot [<!ENTITY r "0.1">]>
<robot name="spherical_pair">
  <link name="chest">
    <inertial>
      <mass value="12.5"/>
      <inertia ixx="0.1" iyy="0.08" izz="0.07"/>
    </inertial>
    <collision name="back_upper">
      <origin xyz="-0.1 0 0.1"/>
      <geometry><sphere radius="0.1"/></geometry>
    </collision>
  </link>
  <link name="head">
    <inertial>
      <origin xyz="0.01 0 0.04" rpy="0 0 0"/>
      <mass value="4.2"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.022" iyz="0" izz="0.015"/>
    </inertial>
    <collision name="head_back">
      <origin xyz="-0.09 0 0.05"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>
  <joint name="neck" type="spherical">
    <parent link="chest"/>
    <child link="head"/>
    <origin xyz="-0.04 0 0.3"/>
  </joint>
</robot>
