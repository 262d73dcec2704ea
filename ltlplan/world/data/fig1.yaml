# Reconstruction of the environment of [PPFM Fig. 1] (PRM planning, [PPFM §4.4]).
# The report publishes no coordinates: every number below is our own drawing after the figure's
# description. R1, R3, R4, R5, R7 are obstacles; R2, R6, R8 are the goals goal1, goal2, goal3.
# The report's R9 is the free space: here it is the implicit free region (free_label "free"), so only
# R1-R8 are listed. R5 is a thin L-shaped wall (0.05 wide): a short edge of length < 0.2 between two
# free points can cross its boundary twice, which is the report's rejected edge (v, u).
name: fig1
bounds: [[0.0, 1.0], [0.0, 1.0]]
initial: [0.02, 0.02]
free_label: free
regions:
  - name: R1
    labels: [obstacle]
    polygon: [[0.2, 0.15], [0.4, 0.15], [0.45, 0.3], [0.3, 0.4], [0.15, 0.3]]
  - name: R2
    labels: [goal1]
    box: [[0.55, 0.75], [0.08, 0.26]]
  - name: R3
    labels: [obstacle]
    box: [[0.8, 0.9], [0.3, 0.55]]
  - name: R4
    labels: [obstacle]
    polygon: [[0.0, 0.48], [0.2, 0.46], [0.28, 0.6], [0.0, 0.66]]
  - name: R5
    labels: [obstacle]
    polygon: [[0.4, 0.45], [0.7, 0.45], [0.7, 0.5], [0.45, 0.5], [0.45, 0.66], [0.4, 0.66]]
  - name: R6
    labels: [goal2]
    box: [[0.05, 0.25], [0.78, 0.95]]
  - name: R7
    labels: [obstacle]
    polygon: [[0.4, 0.78], [0.6, 0.74], [0.66, 0.88], [0.46, 0.93]]
  - name: R8
    labels: [goal3]
    box: [[0.76, 0.95], [0.7, 0.9]]
