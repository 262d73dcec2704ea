# A serpentine maze: four walls 0.04 thick with gaps 0.15 wide at alternating ends, and two baffles that
# narrow the second and fourth corridors to 0.08; the goal is at the far end.
name: maze
bounds: [[0, 1], [0, 1]]
initial: [0.05, 0.05]
regions:
  - name: wall1
    labels: [obstacle]
    box: [[0.0, 0.85], [0.18, 0.22]]
  - name: wall2
    labels: [obstacle]
    box: [[0.15, 1.0], [0.38, 0.42]]
  - name: wall3
    labels: [obstacle]
    box: [[0.0, 0.85], [0.58, 0.62]]
  - name: wall4
    labels: [obstacle]
    box: [[0.15, 1.0], [0.78, 0.82]]
  - name: baffle2
    labels: [obstacle]
    box: [[0.48, 0.52], [0.22, 0.30]]
  - name: baffle4
    labels: [obstacle]
    box: [[0.48, 0.52], [0.62, 0.70]]
  - name: goal
    labels: [goal1]
    box: [[0.88, 0.98], [0.88, 0.98]]
