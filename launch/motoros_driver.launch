<!-- The native MotoROS 1 driver alone (nodes/motoros_driver.rs): motoman_driver's streaming
     interface (topics, services, types, md5s of motoman_driver + the point-streaming patch) in the
     root namespace, over simple_message on TCP to a YRC1000micro, or to the emulator
     (scripts/motoros_sim) with robot_ip:=127.0.0.1. Nothing else to install.
       roslaunch motomini_dik motoros_driver.launch robot_ip:=192.168.255.1 -->
<launch>
  <arg name="robot_ip" doc="IP address of the YRC1000micro (127.0.0.1: scripts/motoros_sim on this machine)"/>
  <arg name="motion_port" default="50240" doc="MotoROS motion server port (1..65535; MotoROS listens on 50240)"/>
  <arg name="state_port" default="50241" doc="MotoROS state server port (1..65535; MotoROS: 50241)"/>
  <arg name="io_port" default="50242" doc="MotoROS I/O server port (1..65535; MotoROS: 50242)"/>
  <arg name="controller_joint_names" default="[joint_1_s, joint_2_l, joint_3_u, joint_4_r, joint_5_b, joint_6_t]" doc="the controller's joint names, in order (the ROS parameter controller_joint_names)"/>
  <arg name="output" default="screen" doc="screen or log: where the node's output goes"/>
  <arg name="required" default="true" doc="end the launch when the driver ends (tests that stop the driver set false)"/>
  <!-- Ports outside 1..65535 (or not a number) end roslaunch at once, with the arg named. -->
  <arg name="_motion_port_checked" value="$(eval motion_port if str(motion_port).isdigit() and 1 &lt;= int(motion_port) &lt;= 65535 else arg('ERROR: motion_port must be a TCP port in 1..65535, got ' + str(motion_port)))"/>
  <arg name="_state_port_checked" value="$(eval state_port if str(state_port).isdigit() and 1 &lt;= int(state_port) &lt;= 65535 else arg('ERROR: state_port must be a TCP port in 1..65535, got ' + str(state_port)))"/>
  <arg name="_io_port_checked" value="$(eval io_port if str(io_port).isdigit() and 1 &lt;= int(io_port) &lt;= 65535 else arg('ERROR: io_port must be a TCP port in 1..65535, got ' + str(io_port)))"/>

  <param name="robot_ip_address" value="$(arg robot_ip)"/>
  <rosparam param="controller_joint_names" subst_value="true">$(arg controller_joint_names)</rosparam>
  <node pkg="motomini_dik" type="motoros_driver" name="motoros_driver" output="$(arg output)" required="$(arg required)">
    <param name="robot_ip" value="$(arg robot_ip)"/>
    <param name="motion_port" value="$(arg _motion_port_checked)"/>
    <param name="state_port" value="$(arg _state_port_checked)"/>
    <param name="io_port" value="$(arg _io_port_checked)"/>
  </node>
</launch>
