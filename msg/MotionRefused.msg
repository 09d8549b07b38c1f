# A request the controller (MotoROS) refused: a MOTOMAN_MOTION_REPLY whose result is neither
# SUCCESS (0) nor BUSY (1). Published by motoros_driver and mock_motoman_driver on
# `motion_refused`; the trajectory node stops at once on one. robot_status never shows these
# (a 3011 is a reply subcode, not a controller alarm: motoros-simple-message.md section 3.5).
Header header
string request        # what was refused: "joint_command point", "joint_path_command point", "START_TRAJ_MODE"
int32 sequence        # the point's sequence number in its trajectory; -1 for a control command
int32 result          # MOTION_REPLY result: 2 FAILURE, 3 INVALID, 5 NOT_READY, ...
string result_name    # "INVALID"
int32 subcode         # 3011, 5005, ...
string subcode_name   # "DATA_START_POS" ("" when the subcode has no name)
string text           # "INVALID (3) / 3011 DATA_START_POS: Trajectory start position doesn't match current robot position"
