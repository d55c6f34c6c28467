# A substation row: twenty KYN28A-12 cabinets side by side, inspected by AE, TEV and UHF from the front
# and the back (the sides face their neighbours, so the type lists no lateral surface). One cabinet type,
# defined once under lineup.cabinet_types and reused; everything outside `lineup` (methods, pipeline,
# energy, seed) applies to every cabinet, as in missions/kyn28a.yaml. Row frame: a cabinet frame
# (docs/paper-reading.md#frames) shifted along y; each cabinet's `position` is the y of its front face's midpoint, mm.
name: Substation row of 20 KYN28A-12
seed: 2025
methods: [ae, tev, uhf]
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
detours: false             # each cabinet is the paper's KYN28A-12 plan (see missions/kyn28a-paper.yaml)
contact_stages: false
collisions: report
lineup:
  # an assumption, not the paper's: a 200 kg tracked chassis at rolling resistance 0.05 (0.05 × 200 × 9.81 N)
  travel_energy_per_metre: 98.1
  cabinet_types:
    kyn28a:
      cabinet: {name: KYN28A-12, width: 650, depth: 1500, height: 2300}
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
        - name: back
          plane: {axis: x, value: -1500}
          normal: [-1, 0, 0]
          features:
            - {name: upper observation window, kind: window, points: [[-1500, 0, 1878.33]]}
            - {name: upper-middle cabinet gap, kind: gap, points: [[-1500, -325, 1562.08], [-1500, 325, 1562.08]]}
            - {name: middle observation window, kind: window, points: [[-1500, 0, 1159.58]]}
            - {name: middle-lower cabinet gap, kind: gap, points: [[-1500, -325, 737.92], [-1500, 325, 737.92]]}
            - {name: lower observation window, kind: window, points: [[-1500, 0, 354.58]]}
  # the robot's path: along the row, Q01 to Q20 (the default order; written out to show the field)
  cabinets:
    - {name: Q01, type: kyn28a, position: 0}
    - {name: Q02, type: kyn28a, position: 650}
    - {name: Q03, type: kyn28a, position: 1300}
    - {name: Q04, type: kyn28a, position: 1950}
    - {name: Q05, type: kyn28a, position: 2600}
    - {name: Q06, type: kyn28a, position: 3250}
    - {name: Q07, type: kyn28a, position: 3900}
    - {name: Q08, type: kyn28a, position: 4550}
    - {name: Q09, type: kyn28a, position: 5200}
    - {name: Q10, type: kyn28a, position: 5850}
    - {name: Q11, type: kyn28a, position: 6500}
    - {name: Q12, type: kyn28a, position: 7150}
    - {name: Q13, type: kyn28a, position: 7800}
    - {name: Q14, type: kyn28a, position: 8450}
    - {name: Q15, type: kyn28a, position: 9100}
    - {name: Q16, type: kyn28a, position: 9750}
    - {name: Q17, type: kyn28a, position: 10400}
    - {name: Q18, type: kyn28a, position: 11050}
    - {name: Q19, type: kyn28a, position: 11700}
    - {name: Q20, type: kyn28a, position: 12350}
  path: [Q01, Q02, Q03, Q04, Q05, Q06, Q07, Q08, Q09, Q10, Q11, Q12, Q13, Q14, Q15, Q16, Q17, Q18, Q19, Q20]
