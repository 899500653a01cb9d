<?xml version="1.0"?>
<robot name="freight_like">
  <link name="base_link">
    <inertial><origin xyz="0.02 0 0.18"/><mass value="70.0"/>
      <inertia ixx="1.8970000000000002" iyy="1.8970000000000002" izz="2.744" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.18"/>
      <geometry><cylinder radius="0.28" length="0.3"/></geometry></collision>
    <collision><origin xyz="0.23 0 0.032"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="-0.23 0 0.032"/><geometry><sphere radius="0.03"/></geometry></collision>
    <visual><origin xyz="0 0 0.18"/><geometry><cylinder radius="0.28" length="0.3"/></geometry><material name="m"><color rgba="0.3 0.3 0.35 1"/></material></visual>
  </link>
  <link name="wheel_left">
    <inertial><mass value="1.5"/>
      <inertia ixx="0.0016" iyy="0.0028" izz="0.0016" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><sphere radius="0.0613"/></geometry></collision>
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.0613" length="0.04"/></geometry><material name="m"><color rgba="0.3 0.3 0.35 1"/></material></visual>
  </link>
  <joint name="wheel_left_joint" type="continuous">
    <parent link="base_link"/><child link="wheel_left"/>
    <origin xyz="0 0.186 0.0613"/><axis xyz="0 1 0"/>
  </joint>
  <link name="wheel_right">
    <inertial><mass value="1.5"/>
      <inertia ixx="0.0016" iyy="0.0028" izz="0.0016" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><sphere radius="0.0613"/></geometry></collision>
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.0613" length="0.04"/></geometry><material name="m"><color rgba="0.3 0.3 0.35 1"/></material></visual>
  </link>
  <joint name="wheel_right_joint" type="continuous">
    <parent link="base_link"/><child link="wheel_right"/>
    <origin xyz="0 -0.186 0.0613"/><axis xyz="0 1 0"/>
  </joint>
</robot>
