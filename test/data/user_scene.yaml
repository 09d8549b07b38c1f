# test/guarded_scene.test: a user scene of three spheres (none of the paper scene's), a table
# plane and a box, frame `base` (m): the trajectory node must draw these on ~guarded_scene, as
# its guard checks them.
frame: base
start: [0.207, 0.1, 0.015]
goal: [0.207, -0.1, 0.015]
obstacles:
  - {center: [0.25, 0.15, 0.1], radius: 0.02}
  - {center: [-0.1, 0.2, 0.05], radius: 0.035}
  - {center: [0.0, -0.25, 0.2], radius: 0.015}
shapes:
  - {id: table, kind: plane, height: -0.16, under_base: true}
  - {id: crate, kind: box, center: [0.3, -0.2, -0.1], rpy: [0, 0, 0.3], half_extents: [0.03, 0.02, 0.05]}
arm: {min_clearance_m: 0.005}
