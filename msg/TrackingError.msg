# Tracking error of smooth_trajectory_generation, every cycle (topic `~tracking_error`).
# Measured: desired reference at the measurement's time vs the forward kinematics of the
# latest joint_states (what the arm really does, not the predicted state).
Header header                          # stamp: time of the joint_states used
geometry_msgs/Vector3 position_m       # p_d - p (m), base frame
float64 position_norm_m                # |p_d - p| (m)
geometry_msgs/Vector3 orientation_rad  # rotation vector of R_d R^T (rad), base frame
float64 orientation_norm_rad           # its angle (rad)
float64 reference_time_s               # reference time t the desired pose was taken at (s, -1 before the clock starts)
