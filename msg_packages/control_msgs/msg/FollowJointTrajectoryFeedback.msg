# Joint feedback, as MotoROS publishes it on feedback_states (control_msgs, vendored).
Header header
string[] joint_names
trajectory_msgs/JointTrajectoryPoint desired
trajectory_msgs/JointTrajectoryPoint actual
trajectory_msgs/JointTrajectoryPoint error
