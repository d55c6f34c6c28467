# A UR5e read from its URDF (arms/ur5e.urdf) inspecting the front of a compact cabinet within its reach.
name: UR5e demo, compact cabinet
seed: 7
cabinet: {name: compact RMU, width: 600, depth: 700, height: 1100}
methods: [ae, tev, uhf]
arm:
  urdf: ../arms/ur5e.urdf
  base_link: base_link
  tip_link: tool0
  home: [147.84, -25.69, -90.16, 115.85, 57.84, 0]   # tool at (350, 0, 600) mm, facing +x (the surface)
  max_acceleration: [300, 300, 300, 600, 600, 600]   # deg/s², assumed (a URDF has no acceleration limits)
pipeline:
  - solver: lm
  - solver: spline
energy:  # the UR5e's own values for the paper's model; the paper's defaults are for its own arm
  # Each joint's moment of inertia: the links beyond it as point masses (UR5e's published masses, 3.761,
  # 8.058, 2.846, 1.37, 1.3, 0.365 kg) at the middle of their DH segments, about the joint's axis at home.
  # 1.2 rad/s: the rest-to-rest profile then peaks at 2.7 rad/s, under the UR5e's 180°/s (3.14 rad/s).
  mean_speed: [1.2, 1.2, 1.2, 1.2, 1.2, 1.2]                  # rad/s
  arm_mass: 17.7                                              # kg: the six moving links' published masses
  models:
    paper:
      inertia: [0.7294, 1.9036, 0.5071, 0.0075, 0.0009, 0.0]  # kg·m² (joint 6 turns its point mass on its axis)
station_clearance: 100
surfaces:
  - name: front
    plane: {axis: x, value: 0}
    normal: [1, 0, 0]
    features:
      - {name: upper observation window, kind: window, points: [[0, 0, 850]]}
      - {name: cabinet gap, kind: gap, points: [[0, -300, 600], [0, 300, 600]]}
      - {name: lower observation window, kind: window, points: [[0, 0, 350]]}
