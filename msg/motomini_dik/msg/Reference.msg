# The whole timed end-effector reference for one run: published latched by path_planning_input
# on `reference`, read once by smooth_trajectory_generation (late joiners and rosbag get it too).
Header header                          # frame_id: frame of positions and orientation (`base`); stamp: when made
string path_file                       # data file the reference was made from
float64 period_s                       # spacing of the samples (s), the control period
float64 duration_s                     # planned time from the first sample to the goal (s)
geometry_msgs/Quaternion orientation   # tool orientation R_d to hold over the whole path (base frame)
ReferencePoint[] points                # samples at t = 0, period_s, 2 period_s, ...; the last one is the goal with zero velocity
