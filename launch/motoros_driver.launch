<!-- The native MotoROS 1 driver alone (nodes/motoros_driver.rs): motoman_driver's streaming
     interface (topics, services, types, md5s of motoman_driver + the point-streaming patch) in the
     root namespace, over simple_message on TCP to a YRC1000micro, or to the emulator
     (scripts/motoros_sim) with robot_ip:=127.0.0.1. Nothing else to install.
       roslaunch motomini_dik motoros_driver.launch robot_ip:=192.168.255.1 -->
<launch>
  <arg name="robot_ip" doc="IP address of the YRC1000micro (127.0.0.1: scripts/motoros_sim on this machine)"/>
  <arg name="motion_port" default="50240" doc="MotoROS motion server port"/>
  <arg name="state_port" default="50241" doc="MotoROS state server port"/>
  <arg name="io_port" default="50242" doc="MotoROS I/O server port"/>
  <arg name="controller_joint_names" default="[joint_1_s, joint_2_l, joint_3_u, joint_4_r, joint_5_b, joint_6_t]" doc="the controller's joint names, in order (the ROS parameter controller_joint_names)"/>
  <arg name="output" default="screen" doc="screen or log: where the node's output goes"/>

  <param name="robot_ip_address" value="$(arg robot_ip)"/>
  <rosparam param="controller_joint_names" subst_value="true">$(arg controller_joint_names)</rosparam>
  <node pkg="motomini_dik" type="motoros_driver" name="motoros_driver" output="$(arg output)" required="true">
    <param name="robot_ip" value="$(arg robot_ip)"/>
    <param name="motion_port" value="$(arg motion_port)"/>
    <param name="state_port" value="$(arg state_port)"/>
    <param name="io_port" value="$(arg io_port)"/>
  </node>
</launch>
