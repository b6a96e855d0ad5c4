# The pose-uncertainty study (docs/method.md §9) on the URDF hand grasps/hands/gripper3.yaml:
# a 50 mm cube resting on the palm, over a small x/y grid around the palm axis.
#   pgr posegrid grasps/urdf_cube.yaml -o urdf_cube_grid.parquet --plots figs/
hand: hands/gripper3.yaml
object: {type: cube, dims: [50, 50, 50]}
grid:
  x: {start: -4, stop: 4, step: 4}     # mm
  y: {start: -4, stop: 4, step: 4}     # mm
  z: 30
grasp_type: power
variation: {method: per_side, pos_step_mm: 2, rot_step_deg: 2, kmax: 3, psi: 3}
heuristic: bf
