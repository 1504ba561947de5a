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
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.07" length="0.4"/></geometry>
    </visual>
    <collision name="thigh_rear">
      <origin xyz="0.1 0 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <link name="knee_pad">
    <visual><geometry><sphere radius="0.05"/></geometry></visual>
  </link>
  <joint name="hip" type="revolute">
    <parent link="pelvis"/>
    <child link="thigh"/>
    <origin xyz="0 0.09 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="pad_weld" type="fixed">
    <parent link="thigh"/>
    <child link="knee_pad"/>
    <origin xyz="0.4 0 0"/>
  </joint>
</robot>
