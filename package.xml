<?xml version="1.0"?>
<package format="2">
  <name>motomini_dik</name>
  <version>0.1.0</version>
  <description>
    APF path planning among spherical obstacles and closed-loop differential inverse kinematics
    (damped least squares) streaming joint commands to a Yaskawa MotoMINI on a YRC1000micro
    running MotoROS; with a faithful mock Motoman driver for the bench. Nodes are written in
    Rust (rosrust) and built with cargo: see README.md.
  </description>
  <maintainer email="dev@motomini-dik.invalid">motomini_dik developers</maintainer>
  <license>BSD-3-Clause</license>

  <exec_depend>rosout</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
</package>
