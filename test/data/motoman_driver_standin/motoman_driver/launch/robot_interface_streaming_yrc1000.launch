<!-- STAND-IN (parsing tests only): the args and node names of upstream motoman_driver's
     robot_interface_streaming_yrc1000.launch -> robot_interface_streaming.launch. -->
<launch>
  <arg name="robot_ip"/>
  <arg name="use_bswap" default="false"/>
  <arg name="version0" default="false"/>
  <param name="robot_ip_address" type="str" value="$(arg robot_ip)"/>
  <param name="version0" type="bool" value="$(arg version0)"/>
  <node pkg="motoman_driver" type="robot_state" name="joint_state"/>
  <node pkg="motoman_driver" type="motion_streaming_interface" name="motion_streaming_interface"/>
  <node pkg="industrial_robot_client" type="joint_trajectory_action" name="joint_trajectory_action"/>
</launch>
