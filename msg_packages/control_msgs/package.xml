<?xml version="1.0"?>
<!-- A subset of ros-controls' control_msgs (Debian ships none): the FollowJointTrajectory
     action's messages and JointTolerance, which motomini_dik's joint_trajectory_action and
     ros-industrial's industrial_robot_client use, with upstream's definitions (the same
     md5sums). A catkin package: scripts/link_msg_packages puts it into a workspace that has no
     control_msgs of its own (msg_packages/README.md). -->
<package format="2">
  <name>control_msgs</name>
  <version>0.0.0</version>
  <description>Subset of control_msgs (FollowJointTrajectory action messages, JointTolerance), vendored by motomini_dik.</description>
  <maintainer email="dev@motomini-dik.invalid">motomini_dik developers</maintainer>
  <license>BSD</license>
  <url type="repository">https://github.com/ros-controls/control_msgs</url>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>actionlib_msgs</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>
  <export>
    <architecture_independent />
  </export>
</package>
