# A UR5e read from its URDF (arms/ur5e.urdf) inspecting the front of a compact cabinet within its reach.
name: UR5e demo, compact cabinet
seed: 7
cabinet: {name: compact RMU, width: 600, depth: 700, height: 1100}
methods: [ae, tev, uhf]
method_overrides:  # every sensor faces its surface: the tool axis along the inward normal, within 2°
  ae: {approach: normal, axis_tolerance: 2}
  tev: {approach: normal, axis_tolerance: 2}
  uhf: {approach: normal, axis_tolerance: 2}
arm:
  urdf: ../arms/ur5e.urdf
  base_link: base_link
  tip_link: tool0
  home: [147.84, -25.69, -90.16, 115.85, 57.84, 0]   # tool 350 mm ahead, 300 mm up, facing +x (the surface)
  # Narrower than the URDF's ±360° (the mission's limits win): one elbow-up, wrist-up branch around home,
  # so that no move swings the arm through a full turn.
  limits:
    - {min: 60, max: 240}
    - {min: -120, max: 90}
    - {min: -170, max: -10}
    - {min: 0, max: 240}
    - {min: 0, max: 120}
    - {min: -180, max: 180}
  max_acceleration: [300, 300, 300, 600, 600, 600]   # deg/s², assumed (a URDF has none); max_speed is its velocity
pipeline:
  - solver: lm
  - solver: spline
energy:  # the UR5e's own values for the paper's model; the paper's defaults are for its own arm
  # 1.2 rad/s: the rest-to-rest profile then peaks at 2.7 rad/s, under the UR5e's 180°/s (3.14 rad/s).
  mean_speed: [1.2, 1.2, 1.2, 1.2, 1.2, 1.2]                  # rad/s
  arm_mass: 17.7                                              # kg: the six moving links' published masses
  models:
    paper:
      # Each joint's moment of inertia: the links beyond it as point masses (UR5e's published masses, 3.761,
      # 8.058, 2.846, 1.37, 1.3, 0.365 kg) at the middle of their DH segments, about the joint's axis at home.
      inertia: [0.7294, 1.9036, 0.5071, 0.0075, 0.0009, 0.0]  # kg·m² (joint 6 turns its point mass on its axis)
station_clearance: 100
# A compact cart for the 20 kg UR5e (an assumption, as is the paper arm's default chassis): 500 × 400 mm, 150 mm
# tall, the arm's axis 100 mm ahead of its centre, and a 180 × 180 mm lifting column under a raised station.
chassis: {length: 500, width: 400, height: 150, offset: -100, pedestal: {length: 180, width: 180}}
surfaces:
  - name: front
    plane: {axis: x, value: 0}
    normal: [1, 0, 0]
    stations:  # from `pdmission stations missions/ur5e-demo.yaml --replace --heights 0,150,300,450 --write`
      - x: 800
        y: 0
        z: 150
        heading: 180
        serves: ["ae: door gap #1", "ae: door gap #2", "tev: door gap #1", "tev: door gap #2", "tev: lower observation window #1", "uhf: lower observation window #1"]
      - x: 500
        y: 100
        z: 300
        heading: 180
        serves: ["tev: upper observation window #1", "uhf: upper observation window #1"]
    features:
      - {name: upper observation window, kind: window, points: [[0, 0, 850]]}
      - {name: door gap, kind: gap, points: [[0, -200, 600], [0, 200, 600]]}
      - {name: lower observation window, kind: window, points: [[0, 0, 350]]}
