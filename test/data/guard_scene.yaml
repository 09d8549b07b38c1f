# test/e2e_guard_into_obstacle.test: a sphere straight across the tool's path (the data file
# test/data/guard_into_obstacle.txt runs along -y through it). Frame `base` (m).
frame: base
start: [0.207, 0.1, 0.015]
goal: [0.207, -0.1, 0.015]
obstacles:
  - {center: [0.207, 0.0, 0.015], radius: 0.02}
arm: {min_clearance_m: 0.005}
