<?xml version="1.0"?>
<!-- The bundled MotoMINI (urdf/motomini.urdf, joints, limits and frames unchanged: a test
     holds them equal) with a gripper past the flange: a 40 x 40 x 80 mm body along tool0's z
     axis with its collision box, and its tip frame `gripper_tip` 80 mm past tool0. The arm's
     links have no collision geometry: the arm model takes the skeleton capsules with the
     scene's arm.link_radii for them, and the gripper's box bounded by a capsule. -->
<robot name="motomini">
  <material name="yaskawa_blue"><color rgba="0.12 0.36 0.72 1.0"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.6 1.0"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.0515" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.103"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <link name="link_1_s">
    <visual>
      <origin xyz="0.010 0 0.0" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.04"/></geometry>
      <material name="yaskawa_blue"/>
    </visual>
  </link>
  <link name="link_2_l">
    <visual>
      <origin xyz="0 0 0.0825" rpy="0 0 0"/>
      <geometry><box size="0.035 0.045 0.165"/></geometry>
      <material name="yaskawa_blue"/>
    </visual>
  </link>
  <link name="link_3_u">
    <visual>
      <origin xyz="0.0825 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.165"/></geometry>
      <material name="yaskawa_blue"/>
    </visual>
  </link>
  <link name="link_4_r">
    <visual>
      <geometry><sphere radius="0.018"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <link name="link_5_b">
    <visual>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.012" length="0.03"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <link name="link_6_t">
    <visual>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.01"/></geometry>
      <material name="yaskawa_blue"/>
    </visual>
  </link>
  <link name="tool0"/>
  <link name="gripper">
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.08"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.08"/></geometry>
    </collision>
  </link>
  <link name="gripper_tip"/>
  <link name="base"/>

  <joint name="joint_1_s" type="revolute">
    <parent link="base_link"/>
    <child link="link_1_s"/>
    <origin xyz="0 0 0.103" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670" upper="2.9670" effort="0.12" velocity="5.4977"/>
  </joint>
  <joint name="joint_2_l" type="revolute">
    <parent link="link_1_s"/>
    <child link="link_2_l"/>
    <origin xyz="0.020 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.4835" upper="1.5707" effort="0.12" velocity="5.4977"/>
  </joint>
  <joint name="joint_3_u" type="revolute">
    <parent link="link_2_l"/>
    <child link="link_3_u"/>
    <origin xyz="0 0 0.165" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.8726" upper="1.5707" effort="0.12" velocity="7.3304"/>
  </joint>
  <joint name="joint_4_r" type="revolute">
    <parent link="link_3_u"/>
    <child link="link_4_r"/>
    <origin xyz="0.165 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-2.4434" upper="2.4434" effort="0.07" velocity="10.4719"/>
  </joint>
  <joint name="joint_5_b" type="revolute">
    <parent link="link_4_r"/>
    <child link="link_5_b"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.5235" upper="3.6651" effort="0.07" velocity="10.4719"/>
  </joint>
  <joint name="joint_6_t" type="revolute">
    <parent link="link_5_b"/>
    <child link="link_6_t"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2831" upper="6.2831" effort="0.07" velocity="10.4719"/>
  </joint>
  <joint name="joint_6_t-tool0" type="fixed">
    <parent link="link_6_t"/>
    <child link="tool0"/>
    <origin xyz="0 0 -0.040" rpy="3.141592653589793 0 0"/>
  </joint>
  <joint name="tool0-gripper" type="fixed">
    <parent link="tool0"/>
    <child link="gripper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="gripper-gripper_tip" type="fixed">
    <parent link="gripper"/>
    <child link="gripper_tip"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
  </joint>
  <joint name="base_link-base" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0.103" rpy="0 0 0"/>
  </joint>
</robot>
