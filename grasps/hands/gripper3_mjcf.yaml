# gripper3 given as MJCF (docs/guides/hands.md, "MJCF hands"): the hand of gripper3.yaml from
# gripper3.xml, compiled by MuJoCo. The motors are the model's actuators (one per finger, on the
# proximal joints), the middle and distal joints follow through its joint equalities.
name: gripper3
mjcf: gripper3.xml
palm: palm
closing: {palm: true}    # surface detection (the default): capsules on the exact object
