<!-- gripper3 as an MJCF model: the hand of gripper3.urdf (the same bodies, joints, limits and
     couplings) written the MuJoCo way. Each finger's middle and distal joints follow through
     joint equalities (middle = 0.8 x proximal, distal = 0.6 x middle); one position actuator per
     finger drives its proximal joint. Angles in radians. -->
<mujoco model="gripper3">
  <compiler angle="radian"/>
  <default>
    <joint type="hinge" axis="0 -1 0" limited="true" range="-0.3 1.6"/>
  </default>
  <worldbody>
    <body name="palm">
      <body name="f1_base" pos="0.045000 0.000000 0.005" euler="0 0 0">
        <body name="f1_proximal">
          <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/><joint name="f1_j1"/>
          <body name="f1_middle" pos="0 0 0.050">
            <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/><joint name="f1_j2"/>
            <body name="f1_distal" pos="0 0 0.035">
              <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/><joint name="f1_j3"/>
              <body name="f1_tip" pos="0 0 0.025"/>
            </body>
          </body>
        </body>
      </body>
      <body name="f2_base" pos="-0.022500 0.038971 0.005" euler="0 0 2.0943951023932">
        <body name="f2_proximal">
          <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/><joint name="f2_j1"/>
          <body name="f2_middle" pos="0 0 0.050">
            <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/><joint name="f2_j2"/>
            <body name="f2_distal" pos="0 0 0.035">
              <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/><joint name="f2_j3"/>
              <body name="f2_tip" pos="0 0 0.025"/>
            </body>
          </body>
        </body>
      </body>
      <body name="f3_base" pos="-0.022500 -0.038971 0.005" euler="0 0 4.18879020478639">
        <body name="f3_proximal">
          <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/><joint name="f3_j1"/>
          <body name="f3_middle" pos="0 0 0.050">
            <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/><joint name="f3_j2"/>
            <body name="f3_distal" pos="0 0 0.035">
              <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/><joint name="f3_j3"/>
              <body name="f3_tip" pos="0 0 0.025"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="f1_j2" joint2="f1_j1" polycoef="0 0.8 0 0 0"/>
    <joint joint1="f1_j3" joint2="f1_j2" polycoef="0 0.6 0 0 0"/>
    <joint joint1="f2_j2" joint2="f2_j1" polycoef="0 0.8 0 0 0"/>
    <joint joint1="f2_j3" joint2="f2_j2" polycoef="0 0.6 0 0 0"/>
    <joint joint1="f3_j2" joint2="f3_j1" polycoef="0 0.8 0 0 0"/>
    <joint joint1="f3_j3" joint2="f3_j2" polycoef="0 0.6 0 0 0"/>
  </equality>
  <actuator>
    <position name="f1_j1" joint="f1_j1" kp="1"/>
    <position name="f2_j1" joint="f2_j1" kp="1"/>
    <position name="f3_j1" joint="f3_j1" kp="1"/>
  </actuator>
</mujoco>
