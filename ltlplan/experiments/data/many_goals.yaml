# Six goals of 0.1 x 0.1 (1 % of D each) on a ring around an octagonal obstacle, with two bars that leave
# gaps 0.1 wide beside it; the formula asks for all six in order, counter-clockwise.
name: many_goals
bounds: [[0, 1], [0, 1]]
initial: [0.3, 0.05]
regions:
  - name: centre
    labels: [obstacle]
    polygon: [[0.45, 0.35], [0.55, 0.35], [0.65, 0.45], [0.65, 0.55], [0.55, 0.65], [0.45, 0.65],
              [0.35, 0.55], [0.35, 0.45]]
  - name: bar_left
    labels: [obstacle]
    box: [[0.0, 0.25], [0.48, 0.52]]
  - name: bar_right
    labels: [obstacle]
    box: [[0.75, 1.0], [0.48, 0.52]]
  - name: G1
    labels: [goal1]
    box: [[0.85, 0.95], [0.1, 0.2]]
  - name: G2
    labels: [goal2]
    box: [[0.85, 0.95], [0.7, 0.8]]
  - name: G3
    labels: [goal3]
    box: [[0.45, 0.55], [0.85, 0.95]]
  - name: G4
    labels: [goal4]
    box: [[0.05, 0.15], [0.7, 0.8]]
  - name: G5
    labels: [goal5]
    box: [[0.05, 0.15], [0.1, 0.2]]
  - name: G6
    labels: [goal6]
    box: [[0.45, 0.55], [0.2, 0.3]]
