# Three goals of 0.08 x 0.08 (0.64 % of D each) among four obstacles; the robot patrols all three.
name: small_goals
bounds: [[0, 1], [0, 1]]
initial: [0.5, 0.05]
regions:
  - name: O1
    labels: [obstacle]
    box: [[0.2, 0.4], [0.3, 0.5]]
  - name: O2
    labels: [obstacle]
    box: [[0.6, 0.8], [0.3, 0.5]]
  - name: O3
    labels: [obstacle]
    polygon: [[0.35, 0.65], [0.65, 0.65], [0.5, 0.85]]
  - name: O4
    labels: [obstacle]
    box: [[0.45, 0.55], [0.1, 0.25]]
  - name: G1
    labels: [goal1]
    box: [[0.05, 0.13], [0.85, 0.93]]
  - name: G2
    labels: [goal2]
    box: [[0.87, 0.95], [0.87, 0.95]]
  - name: G3
    labels: [goal3]
    box: [[0.46, 0.54], [0.38, 0.46]]
