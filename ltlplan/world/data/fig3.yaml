# Reconstruction of the environment of [PPFM Fig. 3] (grid MDP synthesis, [PPFM §5.3]).
# The report publishes no coordinates: every number below is our own drawing after the figure's
# description: D = [0, 1]^2 cut into 0.1 x 0.1 cells, six obstacles R1-R6, the goal R7 (goal1), the
# rest free (the report's R8 is the implicit free region), the start cell q0 in the lower-left corner.
# All geometry lies on the 0.1 grid, so the cell labels come out exactly as drawn.
# A wall (R1, R2) splits D; its only opening is the one-cell gap at (0.4-0.5, 0.6-0.7), with R3 in front
# of it. Every way through the gap risks a sideways slip into the wall, so with the report's noise
# (0.8 intended, 0.1 to each side, bounce back at the border of D) the maximum probability of
# "!obstacle U goal1" from q0 is 0.8041 (the report reports 0.79 for its own map).
name: fig3
bounds: [[0.0, 1.0], [0.0, 1.0]]
initial: [0.05, 0.05]
free_label: free
regions:
  - name: R1
    labels: [obstacle]
    polygon: [[0.4, 0.0], [0.6, 0.0], [0.6, 0.5], [0.5, 0.5], [0.5, 0.6], [0.4, 0.6]]
  - name: R2
    labels: [obstacle]
    polygon: [[0.4, 0.7], [0.5, 0.7], [0.5, 0.8], [0.6, 0.8], [0.6, 1.0], [0.4, 1.0]]
  - name: R3
    labels: [obstacle]
    box: [[0.2, 0.3], [0.4, 0.6]]
  - name: R4
    labels: [obstacle]
    box: [[0.7, 0.9], [0.9, 1.0]]
  - name: R5
    labels: [obstacle]
    box: [[0.2, 0.3], [0.7, 0.9]]
  - name: R6
    labels: [obstacle]
    box: [[0.7, 0.8], [0.2, 0.5]]
  - name: R7
    labels: [goal1]
    box: [[0.8, 1.0], [0.0, 0.2]]
