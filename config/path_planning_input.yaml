# Parameters of path_planning_input (private: loaded into ~ by the launch files).
# The node reads the data file once, builds the timed reference and publishes it latched on
# `reference` (motomini_dik/Reference). Every value here is also the node's built-in default,
# except path_file, which the launch file sets from its `path_file` arg.

# Data file: one point a line, `x y z [roll pitch yaw] dt` (m, rad, s), in the robot's `base`
# frame; dt on line i is the time of the move from point i to point i+1 (the last line's dt is
# not used). Set by the launch arg `path_file`. A bad file ends the node with status 1 and an
# error naming the file, line and field.
# path_file: config/paper_path_modified.txt

# Spacing of the reference samples (s): the paper's 25 ms, the MotoROS state period, and the
# trajectory node's control period. Must be in (0, 1].
period: 0.025

# Frame of the reference's positions and orientation (the controller's robot frame).
frame_id: base

# Tool orientation to hold over the whole path, for a data file WITHOUT roll/pitch/yaw columns:
#   tool_down            the tool's z axis straight down, its x along +x of base (diag(1, -1, -1),
#                        kinematics::tool_down_rotation, the paper's start and goal);
#   current              the orientation the arm has when tracking starts;
#   [roll, pitch, yaw]   fixed-axis angles (rad) in base.
# A data file WITH roll/pitch/yaw columns (e.g. a whole-arm plan whose tool tilts) is tracked
# point by point as planned: the file's columns win (the plan's clearance holds only with
# them). tool_down, the default, is then not used (the log says so); `current` or a list
# conflicts with the columns and is an error naming this parameter and the file (exit 1).
orientation: tool_down
