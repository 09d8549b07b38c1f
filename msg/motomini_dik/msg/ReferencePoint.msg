# One sample of the timed end-effector reference, in the reference's frame (the robot's `base`).
# Made by path_planning_input from the data file: the path (p_e, dt) becomes (p_e, v_e) with
# the one-sided velocity v_i = (p_{i+1} - p_i) / dt_i (paper, section IV) and is split into
# samples `period_s` apart.
float64 time_from_start_s       # t_k = k * period_s (s), from the start of the path
geometry_msgs/Point position    # desired end-effector position p_d(t_k) (m)
geometry_msgs/Vector3 velocity  # desired linear velocity v_d(t_k) (m/s): v_i of the segment that holds t_k, zero at the goal
