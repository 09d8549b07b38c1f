# One sample of the timed end-effector reference, in the reference's frame (the robot's `base`).
# Made by path_planning_input from the data file: the path (p_e, dt) becomes (p_e, v_e) with
# the one-sided velocity v_i = (p_{i+1} - p_i) / dt_i (paper, section IV) and is split into
# samples `period_s` apart. With the data file's roll/pitch/yaw columns the orientation follows
# the same rule on SO(3) (Reference.per_point_orientation true; src/reference).
float64 time_from_start_s                 # t_k = k * period_s (s), from the start of the path
geometry_msgs/Point position              # desired end-effector position p_d(t_k) (m)
geometry_msgs/Vector3 velocity            # desired linear velocity v_d(t_k) (m/s): v_i of the segment that holds t_k, zero at the goal
geometry_msgs/Quaternion orientation      # desired tool orientation R_d(t_k) (base frame): R_i slerped towards R_{i+1} by the fraction the position moves by; the goal's R_{n-1} at the goal. Used only when Reference.per_point_orientation is true (else the held Reference.orientation, copied here)
geometry_msgs/Vector3 angular_velocity    # desired angular velocity w_d(t_k) (rad/s, base frame): w_i = rotation vector of R_{i+1} R_i^T / dt_i of the segment that holds t_k, zero at the goal (and zero when per_point_orientation is false)
