# The KYN28A-12 inspection of Luo et al. 2025 (Section 7, Table 11) planned as a robot can run it: the paper's
# 42 targets (AE on the cabinet gaps, TEV on the gaps and windows, UHF on the windows), every sensor facing its
# surface (the tool axis along the inward normal within 2°), each target reached through its own approach,
# dwell and retreat (docs/safety.md#contact-stages), every transit planned clear of the cabinet and the floor by
# the 20 mm margin with the sensors' real housings, every joint limit kept by the timing. Stations from
# `pdmission stations`. missions/kyn28a-paper.yaml keeps the paper's plan as published, for Table 12.
name: KYN28A-12 PD inspection
seed: 2025
cabinet: {name: KYN28A-12, width: 650, depth: 1500, height: 2300}
methods: [ae, tev, uhf]
method_overrides:  # every sensor faces its surface: the tool axis along the inward normal, within 2°
  ae: {approach: normal, axis_tolerance: 2}
  tev: {approach: normal, axis_tolerance: 2}
  uhf: {approach: normal, axis_tolerance: 2}
branch_rule: motion  # of the exact branches, the one with the least joint motion from the pose before
pipeline:
  - solver: analytic
    settings: {tolerance: 1.0e-6}
  - solver: spline
    settings: {samples_per_move: 200}
energy:            # Table 7 and Section 5
  mean_speed: [2.0, 1.5, 1.0, 2.5, 3.0, 2.0]     # rad/s
  arm_mass: 35                                   # kg, without the sensor
  g: 9.81
  models:
    paper:         # the paper model's own constants
      inertia: [0.5, 0.3, 0.4, 0.6, 0.2, 0.4]    # kg·m², per joint
      friction: 0.05                             # k
station_clearance: 100
beside_paper: true  # the paper's Table 12 figures beside ours, cell by cell
arm:  # the paper's arm (Tables 1 and 2), with the joint speed and acceleration limits every timing keeps
  name: luo2025-pd
  dh:
    - {a: 0, alpha: -90, d: 895}
    - {a: 658, alpha: 0, d: 0}
    - {a: 35, alpha: -90, d: 0}
    - {a: 0, alpha: 90, d: 477}
    - {a: 0, alpha: -90, d: 0}
    - {a: 0, alpha: 0, d: 68}
  limits:
    - {min: -160, max: 160}
    - {min: -150, max: 15}
    - {min: -200, max: 80}
    - {min: -180, max: 180}
    - {min: -120, max: 120}
    - {min: -180, max: 180}
  home: [0, -90, 0, 180, -90, 0]
  # The paper gives no speed or acceleration limits (the paper arm's defaults are these). max_speed is 2.25 ×
  # Table 7's mean speeds, the peak of the rest-to-rest profile, rounded up to 0.01 deg/s, so the paper's own
  # timing never exceeds it; max_acceleration is assumed. Moves too fast for them are stretched.
  max_speed: [257.84, 193.38, 128.92, 322.29, 386.75, 257.84]   # deg/s
  max_acceleration: [180, 180, 180, 360, 360, 360]              # deg/s²
# Blocked moves are planned around the obstacles (detours, the default), and any pose or move closer than
# the margin fails the mission (collisions: fail, the default).
surfaces:
  - name: front
    plane: {axis: x, value: 0}
    normal: [1, 0, 0]
    stations:  # from `pdmission stations missions/kyn28a.yaml --replace --write`
      - x: 300
        y: -400
        z: 0
        heading: 180
        serves: ["tev: upper observation window #1", "uhf: upper observation window #1"]
      - x: 800
        y: 100
        z: 0
        heading: 180
        serves: ["ae: upper-middle cabinet gap #1", "ae: upper-middle cabinet gap #2", "tev: upper-middle cabinet gap #1", "tev: upper-middle cabinet gap #2", "tev: middle observation window #1", "tev: lower observation window #1", "uhf: middle observation window #1", "uhf: lower observation window #1"]
      - x: 1100
        y: -100
        z: 0
        heading: 180
        serves: ["ae: middle-lower cabinet gap #1", "ae: middle-lower cabinet gap #2", "tev: middle-lower cabinet gap #1", "tev: middle-lower cabinet gap #2"]
    features:
      - {name: upper observation window, kind: window, points: [[0, 0, 1878.33]]}
      - {name: upper-middle cabinet gap, kind: gap, points: [[0, -325, 1562.08], [0, 325, 1562.08]]}
      - {name: middle observation window, kind: window, points: [[0, 0, 1159.58]]}
      - {name: middle-lower cabinet gap, kind: gap, points: [[0, -325, 737.92], [0, 325, 737.92]]}
      - {name: lower observation window, kind: window, points: [[0, 0, 354.58]]}
  - name: lateral
    plane: {axis: y, value: 325}
    normal: [0, 1, 0]
    stations:  # from `pdmission stations missions/kyn28a.yaml --replace --write`
      - x: 50
        y: 925
        z: 0
        heading: -90
        serves: ["ae: upper-middle cabinet gap #1", "tev: upper-middle cabinet gap #1"]
      - x: -750
        y: 925
        z: 0
        heading: -90
        serves: ["ae: upper-middle cabinet gap #2", "tev: upper observation window #1", "tev: upper-middle cabinet gap #2", "uhf: upper observation window #1"]
      - x: -850
        y: 1125
        z: 0
        heading: -90
        serves: ["tev: middle observation window #1", "tev: lower observation window #1", "uhf: middle observation window #1", "uhf: lower observation window #1"]
      - x: -50
        y: 1325
        z: 0
        heading: -90
        serves: ["ae: middle-lower cabinet gap #1", "tev: middle-lower cabinet gap #1"]
      - x: -1550
        y: 1325
        z: 0
        heading: -90
        serves: ["ae: middle-lower cabinet gap #2", "tev: middle-lower cabinet gap #2"]
    features:
      - {name: upper observation window, kind: window, points: [[-750, 325, 1878.33]]}
      - {name: upper-middle cabinet gap, kind: gap, points: [[0, 325, 1562.08], [-1500, 325, 1562.08]]}
      - {name: middle observation window, kind: window, points: [[-750, 325, 1159.58]]}
      - {name: middle-lower cabinet gap, kind: gap, points: [[0, 325, 737.92], [-1500, 325, 737.92]]}
      - {name: lower observation window, kind: window, points: [[-750, 325, 354.58]]}
  - name: back
    plane: {axis: x, value: -1500}
    normal: [-1, 0, 0]
    stations:  # from `pdmission stations missions/kyn28a.yaml --replace --write`
      - x: -1800
        y: 400
        z: 0
        heading: 0
        serves: ["tev: upper observation window #1", "uhf: upper observation window #1"]
      - x: -2300
        y: -100
        z: 0
        heading: 0
        serves: ["ae: upper-middle cabinet gap #1", "ae: upper-middle cabinet gap #2", "tev: upper-middle cabinet gap #1", "tev: upper-middle cabinet gap #2", "tev: middle observation window #1", "tev: lower observation window #1", "uhf: middle observation window #1", "uhf: lower observation window #1"]
      - x: -2600
        y: 100
        z: 0
        heading: 0
        serves: ["ae: middle-lower cabinet gap #1", "ae: middle-lower cabinet gap #2", "tev: middle-lower cabinet gap #1", "tev: middle-lower cabinet gap #2"]
    features:
      - {name: upper observation window, kind: window, points: [[-1500, 0, 1878.33]]}
      - {name: upper-middle cabinet gap, kind: gap, points: [[-1500, -325, 1562.08], [-1500, 325, 1562.08]]}
      - {name: middle observation window, kind: window, points: [[-1500, 0, 1159.58]]}
      - {name: middle-lower cabinet gap, kind: gap, points: [[-1500, -325, 737.92], [-1500, 325, 737.92]]}
      - {name: lower observation window, kind: window, points: [[-1500, 0, 354.58]]}
