# The whole timed end-effector reference for one run: published latched by path_planning_input
# on `reference`, read once by smooth_trajectory_generation (late joiners and rosbag get it too).
Header header                          # frame_id: frame of positions and orientation (`base`); stamp: when made
string path_file                       # data file the reference was made from
float64 period_s                       # spacing of the samples (s), the control period
float64 duration_s                     # planned time from the first sample to the goal (s)
geometry_msgs/Quaternion orientation   # tool orientation R_d to hold over the whole path (base frame), when per_point_orientation is false
bool hold_current_orientation          # true: ignore `orientation`, hold the tool orientation the arm has when tracking starts (never with per_point_orientation)
bool per_point_orientation             # true: the data file has roll/pitch/yaw columns: track each point's orientation and angular_velocity (R_d(t), w_d(t)), and `orientation`, hold_current_orientation are not used; false: hold one orientation
ReferencePoint[] points                # samples at t = 0, period_s, 2 period_s, ...; the last one is the goal with zero velocity
geometry_msgs/Point[] path_points     # the data file's points p_e (m), for the position-level route (one joint_path_command each)
geometry_msgs/Quaternion[] path_orientations  # the data file's orientation of each point (its roll, pitch, yaw; base frame) when per_point_orientation is true, for the position-level route; empty otherwise
float64[] path_times_s                 # planned time of each data-file point from the start (s)
uint32[] path_lines                    # data-file line (1-based) of each path point, for errors that name the line (empty: unknown)
