# A multi-group trajectory point (motoman_msgs, vendored).
int16 num_groups
DynamicJointsGroup[] groups
