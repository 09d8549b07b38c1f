# The paper's scene (config/paper_scene.yaml) on a table with two boxes, for the whole-arm
# planner (`apf_plan --whole-arm`; the paper's APF planners take spheres only). Metres, frame `base`.
# The table is 0.16 m below `base`: the paper's goal lies 0.14 m below it, below the arm's own
# mounting plane (`base_link`, 0.103 m below `base`), so the arm stands on a pedestal.
frame: base
start: [0.207, 0.1, 0.015]
goal: [0.096, -0.201, -0.14]
obstacles:
  - {center: [0.168, 0.017, 0.04], radius: 0.03}
  - {center: [0.117, -0.143, -0.09], radius: 0.03}
shapes:
  - {id: table, kind: plane, height: -0.16, normal: [0, 0, 1], under_base: true}
  - {id: left_box, kind: box, center: [0.26, 0.16, -0.12], rpy: [0, 0, 0.4], half_extents: [0.03, 0.04, 0.04]}
  - {id: right_box, kind: box, center: [0.24, -0.16, -0.125], rpy: [0, 0, -0.3], half_extents: [0.04, 0.03, 0.035]}
goal_tolerance: 0.000585
max_iterations: 5000
traditional: {d0: 0.01, r_thick: 0.0005, k_att: 0.07, k_rep: 1.0e-7, lambda: 0.05}
modified: {d0: 0.01, r_thick: 0.005, k_att: 0.08, k_rep: 1.0e-3, alpha: 0.55, d1: 0.005, beta: [0.02, 0.0, 2.0]}
