<?xml version="1.0"?>
<!-- The decoupled XY stage of Lai, Gu & Zhu (2012): a monolithic Al-7075 mechanism, 20 mm thick, with four
     flexure limbs and two PZT stacks. Kinematics: base -> X carriage (prismatic X) -> platform (prismatic Y),
     positions in m over the 0..41 um travel. Dimensions are plausible, not the drawing's; primitives only.
     The paths of stage_viz are drawn magnified above the platform, because 41 um is invisible at this scale. -->
<robot name="xystage">
  <material name="aluminium"><color rgba="0.70 0.72 0.75 1"/></material>
  <material name="aluminium_light"><color rgba="0.82 0.84 0.87 1"/></material>
  <material name="platform"><color rgba="0.35 0.55 0.80 1"/></material>
  <material name="pzt"><color rgba="0.15 0.15 0.15 1"/></material>

  <link name="xystage_base">
    <visual name="frame_north">
      <origin xyz="0 0.07 0"/>
      <geometry><box size="0.16 0.02 0.02"/></geometry>
      <material name="aluminium"/>
    </visual>
    <visual name="frame_south">
      <origin xyz="0 -0.07 0"/>
      <geometry><box size="0.16 0.02 0.02"/></geometry>
      <material name="aluminium"/>
    </visual>
    <visual name="frame_east">
      <origin xyz="0.07 0 0"/>
      <geometry><box size="0.02 0.12 0.02"/></geometry>
      <material name="aluminium"/>
    </visual>
    <visual name="frame_west">
      <origin xyz="-0.07 0 0"/>
      <geometry><box size="0.02 0.12 0.02"/></geometry>
      <material name="aluminium"/>
    </visual>
    <visual name="limb0_blade0">
      <origin xyz="0 0.049 0"/>
      <geometry><box size="0.03 0.0008 0.02"/></geometry>
      <material name="aluminium"/>
    </visual>
    <visual name="limb0_blade2">
      <origin xyz="0 0.061 0"/>
      <geometry><box size="0.03 0.0008 0.02"/></geometry>
      <material name="aluminium"/>
    </visual>
    <visual name="limb1_blade0">
      <origin xyz="0 -0.061 0"/>
      <geometry><box size="0.03 0.0008 0.02"/></geometry>
      <material name="aluminium"/>
    </visual>
    <visual name="limb1_blade2">
      <origin xyz="0 -0.049 0"/>
      <geometry><box size="0.03 0.0008 0.02"/></geometry>
      <material name="aluminium"/>
    </visual>
    <visual name="limb2_blade0">
      <origin xyz="0.049 0 0"/>
      <geometry><box size="0.0008 0.03 0.02"/></geometry>
      <material name="aluminium"/>
    </visual>
    <visual name="limb2_blade2">
      <origin xyz="0.061 0 0"/>
      <geometry><box size="0.0008 0.03 0.02"/></geometry>
      <material name="aluminium"/>
    </visual>
    <visual name="limb3_blade0">
      <origin xyz="-0.061 0 0"/>
      <geometry><box size="0.0008 0.03 0.02"/></geometry>
      <material name="aluminium"/>
    </visual>
    <visual name="limb3_blade2">
      <origin xyz="-0.049 0 0"/>
      <geometry><box size="0.0008 0.03 0.02"/></geometry>
      <material name="aluminium"/>
    </visual>
    <visual name="pzt_x">
      <origin xyz="-0.052 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.005" length="0.036"/></geometry>
      <material name="pzt"/>
    </visual>
    <visual name="pzt_y">
      <origin xyz="0 -0.052 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.005" length="0.036"/></geometry>
      <material name="pzt"/>
    </visual>
  </link>

  <link name="xystage_x_carriage">
    <visual name="carriage_north">
      <origin xyz="0 0.0385 0"/>
      <geometry><box size="0.085 0.008 0.02"/></geometry>
      <material name="aluminium_light"/>
    </visual>
    <visual name="carriage_south">
      <origin xyz="0 -0.0385 0"/>
      <geometry><box size="0.085 0.008 0.02"/></geometry>
      <material name="aluminium_light"/>
    </visual>
    <visual name="carriage_east">
      <origin xyz="0.0385 0 0"/>
      <geometry><box size="0.008 0.069 0.02"/></geometry>
      <material name="aluminium_light"/>
    </visual>
    <visual name="carriage_west">
      <origin xyz="-0.0385 0 0"/>
      <geometry><box size="0.008 0.069 0.02"/></geometry>
      <material name="aluminium_light"/>
    </visual>
  </link>

  <link name="xystage_platform">
    <visual name="end_effector">
      <origin xyz="0 0 0"/>
      <geometry><box size="0.05 0.05 0.02"/></geometry>
      <material name="platform"/>
    </visual>
  </link>

  <joint name="xystage_x_joint" type="prismatic">
    <parent link="xystage_base"/>
    <child link="xystage_x_carriage"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="4.1e-5" effort="70" velocity="0.01"/>
  </joint>

  <joint name="xystage_y_joint" type="prismatic">
    <parent link="xystage_x_carriage"/>
    <child link="xystage_platform"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="4.1e-5" effort="70" velocity="0.01"/>
  </joint>
</robot>
