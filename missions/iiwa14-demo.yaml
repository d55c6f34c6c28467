# A KUKA LBR iiwa 14 R820 (7 joints) read from its URDF (arms/iiwa14.urdf) inspecting the front of a compact
# cabinet. No energy block: the URDF's inertials and speed limits give the energy constants (docs/urdf-arms.md).
name: iiwa 14 demo, compact cabinet
seed: 7
cabinet: {name: compact RMU, width: 600, depth: 700, height: 1100}
methods: [ae, tev, uhf]
method_overrides:  # every sensor faces its surface: the tool axis along the inward normal, within 2°
  ae: {approach: normal, axis_tolerance: 2}
  tev: {approach: normal, axis_tolerance: 2}
  uhf: {approach: normal, axis_tolerance: 2}
arm:
  urdf: ../arms/iiwa14.urdf
  base_link: iiwa_link_0
  tip_link: iiwa_link_ee
  # Elbow up, the tool 550 mm ahead and 600 mm up, facing +x (the surface); the all-zero pose is singular.
  home: [0, 8.81, 0, -107.14, 0, -25.95, 0]
  max_acceleration: [300, 300, 300, 300, 600, 600, 600]   # deg/s², assumed (a URDF has none)
pipeline:
  - solver: lm
  - solver: spline
station_clearance: 100
# A compact cart for the 30 kg iiwa (an assumption): 600 × 450 mm, 150 mm tall, the arm's axis 100 mm ahead of its
# centre, and a 200 × 200 mm lifting column under a raised station.
chassis: {length: 600, width: 450, height: 150, offset: -100, pedestal: {length: 200, width: 200}}
surfaces:
  - name: front
    plane: {axis: x, value: 0}
    normal: [1, 0, 0]
    stations:  # from `pdmission stations missions/iiwa14-demo.yaml --replace --heights 0,150,300,450 --write`
      - x: 700
        y: 0
        z: 0
        heading: 180
        serves: ["ae: door gap #1", "ae: door gap #2", "tev: upper observation window #1", "tev: door gap #1", "tev: door gap #2", "tev: lower observation window #1", "uhf: upper observation window #1", "uhf: lower observation window #1"]
    features:
      - {name: upper observation window, kind: window, points: [[0, 0, 850]]}
      - {name: door gap, kind: gap, points: [[0, -200, 600], [0, 200, 600]]}
      - {name: lower observation window, kind: window, points: [[0, 0, 350]]}
