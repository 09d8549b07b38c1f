<?xml version="1.0"?>
<!-- STAND-IN, not the real driver: lets test/e2e_real_launch.test parse launch/motomini_real.launch
     where motoman_driver is not installed. Never on ROS_PACKAGE_PATH outside that test. -->
<package format="2">
  <name>motoman_driver</name>
  <version>0.0.0</version>
  <description>Stand-in for parsing tests only: the launch file's node names mirror upstream motoman_driver's robot_interface_streaming.launch; nothing here runs.</description>
  <maintainer email="dev@motomini-dik.invalid">motomini_dik developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
