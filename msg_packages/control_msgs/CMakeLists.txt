# A subset of control_msgs (msg_packages/README.md): the FollowJointTrajectory action's
# messages as plain message files (what genaction would generate from the .action file).
cmake_minimum_required(VERSION 3.0.2)
project(control_msgs)

find_package(catkin REQUIRED COMPONENTS actionlib_msgs message_generation std_msgs trajectory_msgs)

add_message_files(
  FILES
  FollowJointTrajectoryAction.msg
  FollowJointTrajectoryActionFeedback.msg
  FollowJointTrajectoryActionGoal.msg
  FollowJointTrajectoryActionResult.msg
  FollowJointTrajectoryFeedback.msg
  FollowJointTrajectoryGoal.msg
  FollowJointTrajectoryResult.msg
  JointTolerance.msg)

generate_messages(DEPENDENCIES actionlib_msgs std_msgs trajectory_msgs)

catkin_package(CATKIN_DEPENDS actionlib_msgs message_runtime std_msgs trajectory_msgs)
