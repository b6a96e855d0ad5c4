<?xml version="1.0"?>
<!-- gripper3: a small three-finger underactuated hand written for pgr. One motor per
     finger drives its proximal joint; the middle and distal joints follow through mimic joints
     (middle = 0.8 x proximal, distal = 0.6 x middle, i.e. 0.48 x proximal). Palm frame: z up,
     fingers 120 degrees apart on a 45 mm circle, 5 mm above the palm; closing (positive joint
     values) bends a finger towards the palm axis. Links 50, 35 and 25 mm. No geometry. -->
<robot name="gripper3">
  <link name="palm"/>
  <link name="f1_base"/>
  <link name="f1_proximal"/>
  <link name="f1_middle"/>
  <link name="f1_distal"/>
  <link name="f1_tip"/>
  <joint name="f1_mount" type="fixed">
    <parent link="palm"/><child link="f1_base"/>
    <origin xyz="0.045000 0.000000 0.005" rpy="0 0 0"/>
  </joint>
  <joint name="f1_j1" type="revolute">
    <parent link="f1_base"/><child link="f1_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.3" upper="1.6" effort="5" velocity="2"/>
  </joint>
  <joint name="f1_j2" type="revolute">
    <parent link="f1_proximal"/><child link="f1_middle"/>
    <origin xyz="0 0 0.050" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.3" upper="1.6" effort="5" velocity="2"/>
    <mimic joint="f1_j1" multiplier="0.8" offset="0"/>
  </joint>
  <joint name="f1_j3" type="revolute">
    <parent link="f1_middle"/><child link="f1_distal"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.3" upper="1.6" effort="5" velocity="2"/>
    <mimic joint="f1_j2" multiplier="0.6" offset="0"/>
  </joint>
  <joint name="f1_tip_joint" type="fixed">
    <parent link="f1_distal"/><child link="f1_tip"/>
    <origin xyz="0 0 0.025" rpy="0 0 0"/>
  </joint>
  <link name="f2_base"/>
  <link name="f2_proximal"/>
  <link name="f2_middle"/>
  <link name="f2_distal"/>
  <link name="f2_tip"/>
  <joint name="f2_mount" type="fixed">
    <parent link="palm"/><child link="f2_base"/>
    <origin xyz="-0.022500 0.038971 0.005" rpy="0 0 2.0943951023932"/>
  </joint>
  <joint name="f2_j1" type="revolute">
    <parent link="f2_base"/><child link="f2_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.3" upper="1.6" effort="5" velocity="2"/>
  </joint>
  <joint name="f2_j2" type="revolute">
    <parent link="f2_proximal"/><child link="f2_middle"/>
    <origin xyz="0 0 0.050" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.3" upper="1.6" effort="5" velocity="2"/>
    <mimic joint="f2_j1" multiplier="0.8" offset="0"/>
  </joint>
  <joint name="f2_j3" type="revolute">
    <parent link="f2_middle"/><child link="f2_distal"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.3" upper="1.6" effort="5" velocity="2"/>
    <mimic joint="f2_j2" multiplier="0.6" offset="0"/>
  </joint>
  <joint name="f2_tip_joint" type="fixed">
    <parent link="f2_distal"/><child link="f2_tip"/>
    <origin xyz="0 0 0.025" rpy="0 0 0"/>
  </joint>
  <link name="f3_base"/>
  <link name="f3_proximal"/>
  <link name="f3_middle"/>
  <link name="f3_distal"/>
  <link name="f3_tip"/>
  <joint name="f3_mount" type="fixed">
    <parent link="palm"/><child link="f3_base"/>
    <origin xyz="-0.022500 -0.038971 0.005" rpy="0 0 4.18879020478639"/>
  </joint>
  <joint name="f3_j1" type="revolute">
    <parent link="f3_base"/><child link="f3_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.3" upper="1.6" effort="5" velocity="2"/>
  </joint>
  <joint name="f3_j2" type="revolute">
    <parent link="f3_proximal"/><child link="f3_middle"/>
    <origin xyz="0 0 0.050" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.3" upper="1.6" effort="5" velocity="2"/>
    <mimic joint="f3_j1" multiplier="0.8" offset="0"/>
  </joint>
  <joint name="f3_j3" type="revolute">
    <parent link="f3_middle"/><child link="f3_distal"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.3" upper="1.6" effort="5" velocity="2"/>
    <mimic joint="f3_j2" multiplier="0.6" offset="0"/>
  </joint>
  <joint name="f3_tip_joint" type="fixed">
    <parent link="f3_distal"/><child link="f3_tip"/>
    <origin xyz="0 0 0.025" rpy="0 0 0"/>
  </joint>
</robot>
