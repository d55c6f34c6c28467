# The paper's plan as published (Luo et al. 2025, Section 7, Table 11): KYN28A-12 metal-clad switchgear
# inspected by AE, TEV and UHF, for the comparison with Table 12. It is NOT a plan a robot can run (it exits 1
# and lists the hits); missions/kyn28a.yaml is the same inspection planned safely.
# Cabinet frame: origin at the midpoint of the front face at floor level; x along the depth (front face
# x = 0, back face x = -1500), y along the width, z up. Millimetres and degrees throughout.
# Stations are omitted: each is derived by the rule of docs/paper-reading.md#stations (base on the
# surface's midline, the home-pose tool point 100 mm from the surface). A gap lists its start first (visit order).
name: KYN28A-12 PD inspection
seed: 2025
cabinet: {name: KYN28A-12, width: 650, depth: 1500, height: 2300}
methods: [ae, tev, uhf]
contact_stages: false  # the paper's plan has no approach, dwell or retreat: each target is reached straight from the last
pipeline:
  - solver: lm
    settings: {tolerance: 1.0e-6, max_iterations: 100, restarts: 64}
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
# The paper's plan as published: one station per surface, straight joint-space moves between the targets
# (no motion planning), and every pose or move that comes closer than the 20 mm clearance margin to the
# cabinet or the floor listed (HITS lines; the run exits 1, docs/safety.md). Most of them do: the paper's
# plan is not one a real arm could run.
detours: false
collisions: report
surfaces:
  - name: front
    plane: {axis: x, value: 0}
    normal: [1, 0, 0]
    features:
      - {name: upper observation window, kind: window, points: [[0, 0, 1878.33]]}
      - {name: upper-middle cabinet gap, kind: gap, points: [[0, -325, 1562.08], [0, 325, 1562.08]]}
      - {name: middle observation window, kind: window, points: [[0, 0, 1159.58]]}
      - {name: middle-lower cabinet gap, kind: gap, points: [[0, -325, 737.92], [0, 325, 737.92]]}
      - {name: lower observation window, kind: window, points: [[0, 0, 354.58]]}
  - name: lateral
    plane: {axis: y, value: 325}
    normal: [0, 1, 0]
    features:
      - {name: upper observation window, kind: window, points: [[-750, 325, 1878.33]]}
      - {name: upper-middle cabinet gap, kind: gap, points: [[0, 325, 1562.08], [-1500, 325, 1562.08]]}
      - {name: middle observation window, kind: window, points: [[-750, 325, 1159.58]]}
      - {name: middle-lower cabinet gap, kind: gap, points: [[0, 325, 737.92], [-1500, 325, 737.92]]}
      - {name: lower observation window, kind: window, points: [[-750, 325, 354.58]]}
  - name: back
    plane: {axis: x, value: -1500}
    normal: [-1, 0, 0]
    features:
      - {name: upper observation window, kind: window, points: [[-1500, 0, 1878.33]]}
      - {name: upper-middle cabinet gap, kind: gap, points: [[-1500, -325, 1562.08], [-1500, 325, 1562.08]]}
      - {name: middle observation window, kind: window, points: [[-1500, 0, 1159.58]]}
      - {name: middle-lower cabinet gap, kind: gap, points: [[-1500, -325, 737.92], [-1500, 325, 737.92]]}
      - {name: lower observation window, kind: window, points: [[-1500, 0, 354.58]]}
