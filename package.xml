<?xml version="1.0"?>
<package format="2">
  <name>motomini_dik</name>
  <version>0.1.0</version>
  <description>
    APF path planning among spherical obstacles and closed-loop differential inverse kinematics
    (damped least squares) streaming joint commands to a Yaskawa MotoMINI on a YRC1000micro
    running MotoROS; with a faithful mock Motoman driver for the bench. Nodes are written in
    Rust (rosrust) and built with cargo (the Rust toolchain comes from rustup: Debian's cargo is
    older than the crates need): see docs/ros-package.md.
  </description>
  <maintainer email="dev@motomini-dik.invalid">motomini_dik developers</maintainer>
  <license>BSD-3-Clause</license>

  <!-- Checked by tests/ros_package.rs (test/check_package_deps.py): every package a launch or
       test file starts (pkg=), every Python import of test/ and scripts/, and the message
       dependencies of msg/ and msg_packages/ are declared here. -->
  <buildtool_depend>catkin</buildtool_depend>

  <!-- messages: msg/ (catkin's genmsg) and msg_packages/ (scripts/gen_msg_classes: genpy, gencpp) -->
  <build_depend>message_generation</build_depend>
  <build_depend>genpy</build_depend>
  <build_depend>gencpp</build_depend>
  <build_depend>genmsg</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>trajectory_msgs</depend>
  <depend>actionlib_msgs</depend>

  <!-- what the nodes speak and the launch files start -->
  <exec_depend>rosout</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>roscpp</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rviz</exec_depend>
  <!-- scripts/ros, scripts/live_plot: rostopic echo / hz, matplotlib's live plot -->
  <exec_depend>rostopic</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <!-- test/*.test (rostest) and their rospy peers -->
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>actionlib</test_depend>
  <test_depend>rosnode</test_depend>
  <test_depend>rosgraph</test_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>rospkg</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>python3-numpy</test_depend>
  <!-- test/rviz_render.test: RViz rendered off-screen -->
  <test_depend>xvfb</test_depend>
</package>
