# test/rviz_render.test: a user scene of two spheres in view of config/motomini.rviz's camera,
# clear of the arm along the paper's path (frame `base`, m). RViz must draw them red.
frame: base
start: [0.207, 0.1, 0.015]
goal: [0.096, -0.201, -0.14]
obstacles:
  - {center: [0.3, 0.22, 0.0], radius: 0.04}
  - {center: [-0.12, -0.25, 0.0], radius: 0.04}
