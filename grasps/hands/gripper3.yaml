# gripper3: a three-finger underactuated hand given as URDF (docs/guides/hands.md, "URDF hands").
# The URDF carries the links, joints, limits and mimic couplings; this file adds the palm link
# (the grasp's world frame) and the closing options. Defaults: the fingers
# are the leaf links below the palm (f1_tip, f2_tip, f3_tip), the motors the joints that mimic
# nothing (f1_j1, f2_j1, f3_j1).
name: gripper3
urdf: gripper3.urdf
palm: palm
closing: {palm: true}    # surface detection (the default): capsules on the exact object
