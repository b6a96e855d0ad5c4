# The Vizzy humanoid's underactuated hand (docs/method.md §7). Format: docs/guides/hands.md.
# Four fingers of three revolute joints plus the virtual wrist (joint 0, never moves); three
# motors: thumb, index, middle + ring (the ring finger copies the middle finger's tables).
name: vizzy
motors: [thumb, index, middle_ring]
fingers:
  - name: thumb
    base: [[-0.2982, 0.0799, -0.9512, 17.5949],
           [0.9187, -0.2462, -0.3087, -54.2112],
           [-0.2588, -0.9659, 0.0, -4.5],
           [0, 0, 0, 1]]
    joints:   # dh: (alpha, a, theta offset, d); theta = offset + joint angle
      - dh: [1.5707963267948966, -22.5, 0, 0]
        motor: thumb
        segments: [[0.000000, 1.810484, 0.579028, 0.275135], [1.810484, 3.141593, 0.294205, 0.752880]]
      - dh: [0, -33.0, 0, 0]
        motor: thumb
        segments: [[0.000000, 1.192873, 0.190406, 0.083243], [1.192873, 1.894231, 0.458570, -0.227541],
                   [1.894231, 3.141593, 0.551197, -0.392337]]
      - dh: [0, -28.48, 0, 0]
        motor: thumb
        segments: [[0.000000, 0.813940, -0.105613, 0.091279], [0.813940, 1.315092, 0.032859, -0.018439],
                   [1.315092, 2.328917, 0.139323, -0.155778], [2.328917, 3.141593, 0.568184, -1.154506]]
  - name: index
    base: [[-0.9885, 0.0, -0.1513, 121.4548],
           [0.1513, 0.0, -0.9885, -18.5950],
           [0.0, -1.0, -0.0, -4.5],
           [0, 0, 0, 1]]
    joints:
      - dh: [0, -33.0, 0, 0]
        motor: index
        segments: [[0.000000, 0.368213, -0.010687, 0.491122], [0.368213, 2.031109, 0.701941, 0.237090],
                   [2.031109, 3.141593, 0.030511, 1.527349]]
      - dh: [0, -26.5, 0, 0]
        motor: index
        segments: [[0.000000, 0.375000, 0.000929, -0.011004], [0.375000, 0.947581, 0.283933, -0.101879],
                   [0.947581, 1.786290, 0.123278, 0.031678], [1.786290, 2.084677, 0.323322, -0.311375],
                   [2.084677, 3.141593, 0.750463, -1.171696]]
      - dh: [0, -28.48, 0, 0]
        motor: index
        segments: [[0.000000, 0.342742, 0.000090, -0.058196], [0.342742, 0.745968, 0.226523, -0.129435],
                   [0.745968, 1.600806, 0.145127, -0.078231], [1.600806, 2.076613, 0.269532, -0.267570],
                   [2.076613, 3.141593, 0.316310, -0.337549]]
  - name: middle
    base: [[-0.9966, -0.0, 0.0829, 126.2000],
           [-0.0829, 0.0, -0.9966, 10.5000],
           [-0.0, -1.0, -0.0, -4.5],
           [0, 0, 0, 1]]
    joints: &middle_joints
      - dh: [0, -33.0, 0, 0]
        motor: middle_ring
        segments: [[0.000000, 1.535068, 0.484096, 0.445686], [1.535068, 2.145928, 0.537484, 0.394534],
                   [2.145928, 3.141593, 0.199398, 1.101102]]
      - dh: [0, -26.5, 0, 0]
        motor: middle_ring
        segments: [[0.000000, 1.443548, 0.401235, -0.384232], [1.443548, 1.941244, 0.191752, -0.092145],
                   [1.941244, 3.141593, 0.588012, -0.884812]]
      - dh: [0, -28.48, 0, 0]
        motor: middle_ring
        segments: [[0.000000, 3.141593, 0.256112, -0.215066]]
  - name: ring
    base: [[-0.9470, -0.0, 0.3213, 120.6651],
           [-0.3213, 0.0, -0.9470, 40.9395],
           [-0.0, -1.0, -0.0, -4.5],
           [0, 0, 0, 1]]
    joints: *middle_joints
# The closing procedure of §8 (motor angles in rad).
closing:
  detection: reference     # the reference procedure of §8, which the reference grasps come from
  reference_quirks: true  # and its quirks (the ring finger tested at the previous pose, ...)
  start: [0, 0, 0]
  step: 0.783             # 90 * 0.0087
  stop_step: 0.00875
  max_motor: 3.14
  restart_step: 0.0175
  max_rounds: 1000
  slow_down:
    - {motor: thumb, above: 1.5, step: 0.0873}
