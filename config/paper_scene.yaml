# The paper's scene (section V.A/B), in the controller's robot frame `base` (metres).
# Read by `apf_plan --scene config/paper_scene.yaml`; keys and defaults: README "Planning (APF)".
frame: base
start: [0.207, 0.1, 0.015]
goal: [0.096, -0.201, -0.14]
obstacles:
  - {center: [0.168, 0.017, 0.04], radius: 0.03}
  - {center: [0.117, -0.143, -0.09], radius: 0.03}
# Stop within 0.585 mm of the goal: the traditional attraction contracts d(p, goal) by
# (1 - λ k_att) per step, and 0.3563 m * (1 - 0.05 * 0.07)^1829 = 0.584 mm, so this is the
# tolerance at which the paper's 1829 iterations (λ = 0.05) follow.
goal_tolerance: 0.000585
max_iterations: 5000
traditional: {d0: 0.01, r_thick: 0.0005, k_att: 0.07, k_rep: 1.0e-7, lambda: 0.05}
modified: {d0: 0.01, r_thick: 0.005, k_att: 0.08, k_rep: 1.0e-3, alpha: 0.55, d1: 0.005, beta: [0.02, 0.0, 2.0]}
