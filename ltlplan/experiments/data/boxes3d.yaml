# The unit cube with four pillars and a floating slab; two goals of 0.15^3 (0.34 % of D each).
name: boxes3d
bounds: [[0, 1], [0, 1], [0, 1]]
initial: [0.05, 0.05, 0.05]
regions:
  - name: pillar1
    labels: [obstacle]
    box: [[0.25, 0.35], [0.25, 0.35], [0.0, 1.0]]
  - name: pillar2
    labels: [obstacle]
    box: [[0.65, 0.75], [0.25, 0.35], [0.0, 1.0]]
  - name: pillar3
    labels: [obstacle]
    box: [[0.25, 0.35], [0.65, 0.75], [0.0, 1.0]]
  - name: pillar4
    labels: [obstacle]
    box: [[0.65, 0.75], [0.65, 0.75], [0.0, 1.0]]
  - name: slab
    labels: [obstacle]
    box: [[0.35, 0.65], [0.35, 0.65], [0.4, 0.6]]
  - name: G1
    labels: [goal1]
    box: [[0.8, 0.95], [0.8, 0.95], [0.8, 0.95]]
  - name: G2
    labels: [goal2]
    box: [[0.8, 0.95], [0.05, 0.2], [0.4, 0.55]]
