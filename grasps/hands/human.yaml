# SynGrasp's paradigmatic human hand (docs/method.md §11). Format: docs/guides/hands.md.
# Five fingers of four revolute joints plus the virtual wrist (joint 0): 21 joints. The joints are
# linear in the three synergies (the first three columns of Santello's matrix, SynGrasp's
# S_matrix.mat); offset = the mean posture qm (qm.mat), the pose at synergies (0, 0, 0).
name: human
motors: [s1, s2, s3]
closing: {start: [0, 0, 0]}
fingers:
  - name: thumb
    base: [[0, -1, 0, -37], [1, 0, 0, 45], [0, 0, 1, 0], [0, 0, 0, 1]]
    joints:   # dh: (alpha, a, theta offset, d); q = offset + synergies · (s1, s2, s3)
      - {dh: [-1.5707963267948966, 0, 0, 0], offset: -0.982587, synergies: [-0.078923, 0.096156, -0.070841]}
      - {dh: [0, 25, 0, 0], offset: 1.759568, synergies: [0.252759, -0.071506, 0.014003]}
      - {dh: [1.5707963267948966, 15, 0, 0], offset: -0.430463, synergies: [0.173508, -0.168171, 0.034120]}
      - {dh: [0, 10, 0, 0], offset: 0.091592, synergies: [-0.052446, 0.088756, 0.017470]}
  - name: index
    base: [[0, -1, 0, -24], [1, 0, 0, 73], [0, 0, 1, 0], [0, 0, 0, 1]]
    joints:
      - {dh: [-1.5707963267948966, 0, 0, 0], offset: 0.453336, synergies: [0.143788, -0.013089, 0.582212]}
      - {dh: [0, 37, 0, 0], offset: 0.466532, synergies: [-0.242862, -0.218255, -0.150803]}
      - {dh: [0, 30, 0, 0], offset: 1.059789, synergies: [-0.232164, 0.260380, -0.072236]}
      - {dh: [0, 15, 0, 0], offset: 0.706526, synergies: [-0.154776, 0.173587, -0.048157]}
  - name: middle
    base: [[0, -1, 0, -8], [1, 0, 0, 73], [0, 0, 1, 0], [0, 0, 0, 1]]
    joints:
      - {dh: [-1.5707963267948966, 0, 0, 0], offset: 0.000000, synergies: [0.000000, 0.000000, 0.000000]}
      - {dh: [0, 40, 0, 0], offset: 0.495398, synergies: [-0.341985, -0.206204, -0.163698]}
      - {dh: [0, 35, 0, 0], offset: 1.060067, synergies: [-0.196034, 0.317607, 0.039662]}
      - {dh: [0, 17, 0, 0], offset: 0.706711, synergies: [-0.130689, 0.211738, 0.026441]}
  - name: ring
    base: [[0, -1, 0, 8], [1, 0, 0, 73], [0, 0, 1, 0], [0, 0, 0, 1]]
    joints:
      - {dh: [-1.5707963267948966, 0, 0, 0], offset: -0.222911, synergies: [-0.200510, 0.088857, -0.469604]}
      - {dh: [0, 37, 0, 0], offset: 0.591391, synergies: [-0.385866, -0.392180, 0.126195]}
      - {dh: [0, 30, 0, 0], offset: 1.268146, synergies: [-0.303495, 0.282997, 0.146793]}
      - {dh: [0, 15, 0, 0], offset: 0.845431, synergies: [-0.202330, 0.188665, 0.097862]}
  - name: little
    base: [[0, -1, 0, 24], [1, 0, 0, 73], [0, 0, 1, 0], [0, 0, 0, 1]]
    joints:
      - {dh: [-1.5707963267948966, 0, 0, 0], offset: -0.528273, synergies: [-0.355218, 0.050023, -0.823430]}
      - {dh: [0, 27, 0, 0], offset: 0.839388, synergies: [-0.352163, -0.521897, 0.295468]}
      - {dh: [0, 25, 0, 0], offset: 1.151324, synergies: [-0.423001, 0.418103, 0.357100]}
      - {dh: [0, 10, 0, 0], offset: 0.767549, synergies: [-0.282000, 0.278735, 0.238067]}
