# Grasps of the URDF hand grasps/hands/gripper3.yaml: the hand closes on a cube and
# a cylinder standing on its palm (the reference procedure of §8 on the URDF's finger chains).
#   pgr grasp grasps/urdf_example.yaml -o urdf_example.parquet
#   pgr evaluate urdf_example.parquet -H bf -H h4
hand: hands/gripper3.yaml
object: {type: cube, dims: [50, 50, 50]}
poses:
  - {id: cube-centre, center: [0, 0, 30]}
  - {id: cube-off, center: [4, -3, 30]}
  - {id: cube-yaw20, center: [0, 0, 30], rpy_deg: [0, 0, 20]}
  - {id: cylinder, center: [0, 0, 45], object: {type: cylinder, radius: 22, height: 80}}
  - {id: cylinder-off, center: [3, 2, 45], object: {type: cylinder, radius: 22, height: 80}}
