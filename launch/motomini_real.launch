<!-- The tracking pipeline against a real MotoMINI on a YRC1000micro (MotoROS 1, point-streaming
     patch: motoman PR #215): motoman_driver's streaming interface + both tracking nodes +
     robot_state_publisher.
       roslaunch motomini_dik motomini_real.launch robot_ip:=192.168.255.1 [preset:=slow] ...
     Needs the motoman_driver package (with its joint_command streaming) on ROS_PACKAGE_PATH;
     test/e2e_real_launch.test checks that this file parses and starts the right nodes, with a
     stand-in motoman_driver where the real one is not installed.
     Same tracking args as motomini_mock.launch; no mock args (latency, noise). -->
<launch>
  <arg name="robot_ip" doc="IP address of the YRC1000micro (required)"/>
  <arg name="controller" default="yrc1000" doc="motoman_driver controller type"/>
  <arg name="path_file" default="$(find motomini_dik)/config/paper_path_modified.txt"/>
  <arg name="mode" default="streaming"/>
  <arg name="preset" default="fast"/>
  <arg name="gain" default=""/>
  <arg name="damping" default=""/>
  <arg name="feedforward" default=""/>
  <arg name="latency_compensation" default=""/>
  <arg name="orientation" default=""/>
  <arg name="on_fault" default=""/>
  <arg name="exit_when_done" default="false"/>
  <arg name="rviz" default="false" doc="RViz: robot, obstacles, planned and actual path (launch/visualization.launch)"/>
  <arg name="record" default="false"/>
  <arg name="bag" default="$(optenv ROS_HOME /tmp)/motomini_run.bag"/>
  <arg name="output" default="screen"/>

  <param name="robot_description" textfile="$(find motomini_dik)/urdf/motomini.urdf"/>
  <rosparam param="controller_joint_names">[joint_1_s, joint_2_l, joint_3_u, joint_4_r, joint_5_b, joint_6_t]</rosparam>
  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher" output="log"/>

  <!-- The real driver: only in this file. -->
  <include file="$(find motoman_driver)/launch/robot_interface_streaming_$(arg controller).launch">
    <arg name="robot_ip" value="$(arg robot_ip)"/>
  </include>

  <include file="$(find motomini_dik)/launch/tracking.launch">
    <arg name="path_file" value="$(arg path_file)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="preset" value="$(arg preset)"/>
    <arg name="gain" value="$(arg gain)"/>
    <arg name="damping" value="$(arg damping)"/>
    <arg name="feedforward" value="$(arg feedforward)"/>
    <arg name="latency_compensation" value="$(arg latency_compensation)"/>
    <arg name="orientation" value="$(arg orientation)"/>
    <arg name="on_fault" value="$(arg on_fault)"/>
    <arg name="exit_when_done" value="$(arg exit_when_done)"/>
    <arg name="output" value="$(arg output)"/>
  </include>

  <include if="$(arg rviz)" file="$(find motomini_dik)/launch/visualization.launch">
    <arg name="path_file" value="$(arg path_file)"/>
  </include>

  <include if="$(arg record)" file="$(find motomini_dik)/launch/record.launch">
    <arg name="bag" value="$(arg bag)"/>
  </include>
</launch>
