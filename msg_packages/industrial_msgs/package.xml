<?xml version="1.0"?>
<!-- The industrial_msgs types motomini_dik's nodes use (Debian ships no industrial_msgs), with
     ros-industrial's fields and md5sums (tests/md5.rs). A catkin package of its own:
     scripts/link_msg_packages puts it into a workspace that has no industrial_msgs (from
     industrial_core) of its own (msg_packages/README.md). -->
<package format="2">
  <name>industrial_msgs</name>
  <version>0.0.0</version>
  <description>The industrial_msgs types motomini_dik uses (RobotStatus and its enums, StopMotion, CmdJointTrajectory), wire-compatible with ros-industrial's.</description>
  <maintainer email="dev@motomini-dik.invalid">motomini_dik developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>
  <export>
    <architecture_independent />
  </export>
</package>
