# A wall 0.1 thick across the middle of the unit square with one gap 0.03 wide; with the suggested
# radius 0.12 an edge can hardly jump the wall, so a crossing needs vertices in or next to the gap.
# The robot must shuttle between home and a goal behind the wall.
name: narrow_passage
bounds: [[0, 1], [0, 1]]
initial: [0.1, 0.5]
regions:
  - name: home
    labels: [home]
    box: [[0.05, 0.15], [0.45, 0.55]]
  - name: wall_low
    labels: [obstacle]
    box: [[0.45, 0.55], [0.0, 0.485]]
  - name: wall_high
    labels: [obstacle]
    box: [[0.45, 0.55], [0.515, 1.0]]
  - name: goal
    labels: [goal1]
    box: [[0.85, 0.95], [0.45, 0.55]]
