<?xml version="1.0"?>
<!--
  The 3-DOF direct-drive arm of Barai, Dey and Rudra (Sec. VIII-A).

  Three uniform rods, each 0.1 m long and 100 kg, centre of mass at mid-link, rotational
  inertia m l^2 / 12 = 1/12 kg m^2 about the centre of mass (about the joint axis).
  The three revolute joints have parallel horizontal axes: each joint frame is turned by
  +90 deg about x, so its z axis (the joint axis) points along world -y and a positive
  joint angle lifts the link. q = 0 is the arm stretched out horizontally along world +x.
  With gravity (0, 0, -9.81) the generalized gravity is the paper's
    g1 = (25 cos q1 + 15 cos(q1+q2) + 5 cos(q1+q2+q3)) 9.81, ...
  and the inertia matrix is the paper's M(q) (1.67 = 5/3, 0.33 = 1/3).

  The rods' inertia about their own long axis (ixx) is that of a 15 mm radius cylinder;
  it never enters the planar dynamics. Joint limits are for viewers only: the dynamics
  do not enforce them. The tool frame sits at the tip of link 3.
-->
<robot name="dd3dof">
  <material name="base_grey"><color rgba="0.35 0.35 0.38 1.0"/></material>
  <material name="link_blue"><color rgba="0.15 0.40 0.75 1.0"/></material>
  <material name="link_orange"><color rgba="0.90 0.50 0.10 1.0"/></material>
  <material name="link_green"><color rgba="0.20 0.65 0.30 1.0"/></material>
  <material name="joint_dark"><color rgba="0.12 0.12 0.12 1.0"/></material>
  <material name="tool_red"><color rgba="0.85 0.15 0.15 1.0"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.12"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1e6" velocity="1e3"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="100.0"/>
      <inertia ixx="0.01125" ixy="0" ixz="0" iyy="0.08333333333333333" iyz="0" izz="0.08333333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.012" length="0.1"/></geometry>
      <material name="link_blue"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.04"/></geometry>
      <material name="joint_dark"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1e6" velocity="1e3"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="100.0"/>
      <inertia ixx="0.01125" ixy="0" ixz="0" iyy="0.08333333333333333" iyz="0" izz="0.08333333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.012" length="0.1"/></geometry>
      <material name="link_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.018" length="0.036"/></geometry>
      <material name="joint_dark"/>
    </visual>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1e6" velocity="1e3"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="100.0"/>
      <inertia ixx="0.01125" ixy="0" ixz="0" iyy="0.08333333333333333" iyz="0" izz="0.08333333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.012" length="0.1"/></geometry>
      <material name="link_green"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.016" length="0.032"/></geometry>
      <material name="joint_dark"/>
    </visual>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link3"/>
    <child link="tool"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>

  <link name="tool">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.015"/></geometry>
      <material name="tool_red"/>
    </visual>
  </link>
</robot>
