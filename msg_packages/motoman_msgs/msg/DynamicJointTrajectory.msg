# A multi-group trajectory (motoman_msgs, vendored).
Header header
string[] joint_names
DynamicJointPoint[] points
