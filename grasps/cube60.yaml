# The paper's pose-uncertainty study (docs/method.md §9, the paper's §V-B): the Vizzy hand closing on a
# 60 mm cube resting on the palm (power grasp), centre z = 30.5 mm, over an x/y grid.
#   pgr posegrid grasps/cube60.yaml -o cube60_grid.parquet --plots figs/
hand: hands/vizzy.yaml
object: {type: cube, dims: [60, 60, 60], rpy_deg: [0, 0, 0]}
grid:
  x: {start: 65, stop: 83, step: 3}    # mm
  y: {start: -25, stop: 3, step: 4}    # mm
  z: 30.5
grasp_type: power                      # power: x, y (against the palm); precision: x, y, z
variation:
  # per_side, kmax 5: each side of each axis grows independently, at most 5 steps of 3 mm / 1.6°.
  # This is the count the paper's figures follow: it gives (71, -5) PGR 40.22, 18.97 mm,
  # 0.30 rad, the best by PGRPoseVar, and (83, -5) 6.7 mm = sqrt(6² + 3²) exactly. The count of
  # §9's text ("symmetric", 2(k-1)·step, kmax 10) gives only even step counts and picks (68, -9).
  method: per_side                     # symmetric | per_side | window (the reference scripts')
  pos_step_mm: 3
  rot_step_deg: 1.6
  kmax: 5
  psi: 3
  palm_lift: true                      # rolled / pitched cube keeps its lowest edge on the palm
heuristic: bf
objective: syngrasp
compat: syngrasp                       # the reference's state-2 quirk: the paper's PGR values
reference_quirks: true                 # ring finger tested at the previous pose (§8)
mu: 0.8
fmin: 1.0
fmax: 30.0
