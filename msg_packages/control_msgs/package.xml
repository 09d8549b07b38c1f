<?xml version="1.0"?>
<!-- The vendored control_msgs definitions motomini_dik uses (Debian ships no control_msgs): a package for rospack
     only (scripts/ros puts msg_packages/ on ROS_PACKAGE_PATH, so rosmsg show finds it). Not
     built by catkin: motomini_dik's CMakeLists.txt generates its classes (catkin does not look
     inside a package for others). -->
<package format="2">
  <name>control_msgs</name>
  <version>0.0.0</version>
  <description>Vendored message definitions of control_msgs for motomini_dik (see msg_packages/ in motomini_dik).</description>
  <maintainer email="dev@motomini-dik.invalid">motomini_dik developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
