# The example grasps shipped in grasps/example.parquet: the Vizzy hand (docs/method.md §7) closed on
# objects by the reference procedure of §8.
#   pgr grasp grasps/example.yaml -o grasps/example.parquet
hand: hands/vizzy.yaml
object: {type: cube, dims: [60, 60, 60]}
poses:
  - {id: cube-71-5, center: [71, -5, 30.5]}          # the paper's best pose by PGRPoseVar
  - {id: cube-83-5, center: [83, -5, 30.5]}          # the paper's best PGR
  - {id: cube-80-25, center: [80, -25, 30.5]}
  - {id: cube-yaw5, center: [74, -17, 30.5], rpy_deg: [0, 0, 5]}
  - {id: cube-yaw10, center: [60, -10, 30], rpy_deg: [0, 0, 10]}
  - {id: cube50, center: [75, -8, 25.5], object: {type: cube, dims: [50, 50, 50]}}
  - {id: cylinder-upright, center: [70, -5, 35], object: {type: cylinder, radius: 30, height: 80}}
