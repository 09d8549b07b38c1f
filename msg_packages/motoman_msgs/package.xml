<?xml version="1.0"?>
<!-- The motoman_msgs types motomini_dik's driver offers (Debian ships no motoman_msgs), with
     ros-industrial/motoman's fields and md5sums (tests/md5.rs). A catkin package of its own:
     scripts/link_msg_packages puts it into a workspace that has no motoman_msgs (from a
     clone of motoman) of its own (msg_packages/README.md). -->
<package format="2">
  <name>motoman_msgs</name>
  <version>0.0.0</version>
  <description>The motoman_msgs types motomini_dik uses (the multi-group trajectory, the I/O, M-register and select_tool services), wire-compatible with ros-industrial/motoman's.</description>
  <maintainer email="dev@motomini-dik.invalid">motomini_dik developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>industrial_msgs</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>
  <export>
    <architecture_independent />
  </export>
</package>
