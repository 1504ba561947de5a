<?xml version="1.0"?>
<!-- Seed: a three-link chain using every element the reader reads (fixed and revolute
     joints, spheres, box/cylinder/sphere visuals, inline colour). Valid. -->
<robot name="small_chain">
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.07" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.065"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><box size="0.2 0.3 0.2"/></geometry>
      <material name="cloth"><color rgba="0.2 0.3 0.5 1"/></material>
    </visual>
    <collision name="buttock">
      <origin xyz="-0.04 0 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
  </link>
  <link name="thigh">
    <inertial>
      <origin xyz="0.18 0 0" rpy="0 0 0"/>
      <mass value="11.0"/>
      <inertia ixx="0.04" ixy="