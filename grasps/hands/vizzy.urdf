<?xml version="1.0"?>
<!-- The Vizzy hand (docs/method.md §7) written as URDF for pgr, from the DH rows and base
     transforms of vizzy.yaml: per finger a fixed joint palm -> base (the base transform, its
     rotation made orthonormal: a URDF origin is rigid, and the 4-decimal matrices of §7
     are not exact rotations, R Rᵀ off I by up to 8.9e-5), then three continuous joints about
     z, joint k+1 placed by DH row k (xyz = (a, 0, d) in metres that convert to vizzy.yaml's mm
     exactly, rpy = (alpha, 0, 0)), and a fixed tip at the last row. vizzy_urdf.yaml adds the
     coupling tables and gives the four *_mount origins as §7's matrices verbatim (its
     `origins` key), so pgr poses this file as it poses vizzy.yaml (to a few ulps); another URDF
     consumer gets the nearest rigid hand. -->
<robot name="vizzy">
  <link name="palm"/>
  <link name="thumb_base"/>
  <joint name="thumb_mount" type="fixed"><parent link="palm"/><child link="thumb_base"/>
    <origin xyz="0.0175949 -0.0542112 -0.0045" rpy="-1.5707897476424932 0.26180928050926694 1.8846331576119182"/></joint>
  <link name="thumb_1"/>
  <joint name="thumb_j1" type="continuous"><parent link="thumb_base"/><child link="thumb_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="thumb_2"/>
  <joint name="thumb_j2" type="continuous"><parent link="thumb_1"/><child link="thumb_2"/>
    <origin xyz="-0.0225 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/><axis xyz="0 0 1"/></joint>
  <link name="thumb_3"/>
  <joint name="thumb_j3" type="continuous"><parent link="thumb_2"/><child link="thumb_3"/>
    <origin xyz="-0.033 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0 0 1"/></joint>
  <link name="thumb_tip"/>
  <joint name="thumb_tip_joint" type="fixed"><parent link="thumb_3"/><child link="thumb_tip"/>
    <origin xyz="-0.028480000000000002 0.0 0.0" rpy="0.0 0.0 0.0"/></joint>
  <link name="index_base"/>
  <joint name="index_mount" type="fixed"><parent link="palm"/><child link="index_base"/>
    <origin xyz="0.1214548 -0.018595 -0.0045" rpy="-1.5707963267948966 -0.0 2.9897112048590087"/></joint>
  <link name="index_1"/>
  <joint name="index_j1" type="continuous"><parent link="index_base"/><child link="index_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="index_2"/>
  <joint name="index_j2" type="continuous"><parent link="index_1"/><child link="index_2"/>
    <origin xyz="-0.033 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0 0 1"/></joint>
  <link name="index_3"/>
  <joint name="index_j3" type="continuous"><parent link="index_2"/><child link="index_3"/>
    <origin xyz="-0.0265 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0 0 1"/></joint>
  <link name="index_tip"/>
  <joint name="index_tip_joint" type="fixed"><parent link="index_3"/><child link="index_tip"/>
    <origin xyz="-0.028480000000000002 0.0 0.0" rpy="0.0 0.0 0.0"/></joint>
  <link name="middle_base"/>
  <joint name="middle_mount" type="fixed"><parent link="palm"/><child link="middle_base"/>
    <origin xyz="0.1262 0.0105 -0.0045" rpy="-1.5707963267948966 -0.0 -3.0586008972900447"/></joint>
  <link name="middle_1"/>
  <joint name="middle_j1" type="continuous"><parent link="middle_base"/><child link="middle_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="middle_2"/>
  <joint name="middle_j2" type="continuous"><parent link="middle_1"/><child link="middle_2"/>
    <origin xyz="-0.033 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0 0 1"/></joint>
  <link name="middle_3"/>
  <joint name="middle_j3" type="continuous"><parent link="middle_2"/><child link="middle_3"/>
    <origin xyz="-0.0265 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0 0 1"/></joint>
  <link name="middle_tip"/>
  <joint name="middle_tip_joint" type="fixed"><parent link="middle_3"/><child link="middle_tip"/>
    <origin xyz="-0.028480000000000002 0.0 0.0" rpy="0.0 0.0 0.0"/></joint>
  <link name="ring_base"/>
  <joint name="ring_mount" type="fixed"><parent link="palm"/><child link="ring_base"/>
    <origin xyz="0.1206651 0.040939500000000004 -0.0045" rpy="-1.5707963267948966 -0.0 -2.814497938578599"/></joint>
  <link name="ring_1"/>
  <joint name="ring_j1" type="continuous"><parent link="ring_base"/><child link="ring_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="ring_2"/>
  <joint name="ring_j2" type="continuous"><parent link="ring_1"/><child link="ring_2"/>
    <origin xyz="-0.033 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0 0 1"/></joint>
  <link name="ring_3"/>
  <joint name="ring_j3" type="continuous"><parent link="ring_2"/><child link="ring_3"/>
    <origin xyz="-0.0265 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0 0 1"/></joint>
  <link name="ring_tip"/>
  <joint name="ring_tip_joint" type="fixed"><parent link="ring_3"/><child link="ring_tip"/>
    <origin xyz="-0.028480000000000002 0.0 0.0" rpy="0.0 0.0 0.0"/></joint>
</robot>
