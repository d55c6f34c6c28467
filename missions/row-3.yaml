# A safe line-up: three KYN28A-12 cabinets side by side, inspected by AE, TEV and UHF from the front and the
# back as a robot can run it (missions/substation-20.yaml is the paper's plan repeated twenty times). Each
# cabinet's neighbours are obstacles, the chassis keeps the margin from them, every sensor faces its surface,
# every target is reached through its approach, dwell and retreat. The stations live in the cabinet type,
# one set for every cabinet of the type: `pdmission stations missions/row-3.yaml --replace --write` placed them
# against the neighbours of all three cabinets at once.
name: Safe row of 3 KYN28A-12
seed: 2025
methods: [ae, tev, uhf]
method_overrides:  # every sensor faces its surface: the tool axis along the inward normal, within 2°
  ae: {approach: normal, axis_tolerance: 2}
  tev: {approach: normal, axis_tolerance: 2}
  uhf: {approach: normal, axis_tolerance: 2}
branch_rule: motion
pipeline:
  - solver: analytic
    settings: {tolerance: 1.0e-6}
  - solver: spline
    settings: {samples_per_move: 200}
lineup:
  travel_energy_per_metre: 98.1  # an assumption: a 200 kg tracked chassis at rolling resistance 0.05
  cabinet_types:
    kyn28a:
      cabinet: {name: KYN28A-12, width: 650, depth: 1500, height: 2300}
      surfaces:
        - name: front
          plane: {axis: x, value: 0}
          normal: [1, 0, 0]
          stations:  # from `pdmission stations missions/row-3.yaml --replace --write`
            - x: 600
              y: 0
              z: 0
              heading: 180
              serves: ["ae: upper-middle cabinet gap #1", "tev: upper observation window #1", "uhf: upper observation window #1"]
            - x: 800
              y: 100
              z: 0
              heading: 180
              serves: ["ae: upper-middle cabinet gap #2", "tev: upper-middle cabinet gap #1", "tev: upper-middle cabinet gap #2", "tev: middle observation window #1", "tev: lower observation window #1", "uhf: middle observation window #1", "uhf: lower observation window #1"]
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
        - name: back
          plane: {axis: x, value: -1500}
          normal: [-1, 0, 0]
          stations:  # from `pdmission stations missions/row-3.yaml --replace --write`
            - x: -2100
              y: 0
              z: 0
              heading: 0
              serves: ["ae: upper-middle cabinet gap #2", "tev: upper observation window #1", "uhf: upper observation window #1"]
            - x: -2300
              y: -100
              z: 0
              heading: 0
              serves: ["ae: upper-middle cabinet gap #1", "tev: upper-middle cabinet gap #1", "tev: upper-middle cabinet gap #2", "tev: middle observation window #1", "tev: lower observation window #1", "uhf: middle observation window #1", "uhf: lower observation window #1"]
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
  cabinets:
    - {name: Q01, type: kyn28a, position: 0}
    - {name: Q02, type: kyn28a, position: 650}
    - {name: Q03, type: kyn28a, position: 1300}
