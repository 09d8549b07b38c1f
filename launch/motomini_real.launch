<!-- The tracking pipeline against a real MotoMINI on a YRC1000micro running MotoROS 1: the driver,
     both tracking nodes and robot_state_publisher.
       scripts/ros roslaunch motomini_dik motomini_real.launch robot_ip:=192.168.255.1 [preset:=slow] ...
     driver:=native (default): this project's own driver (nodes/motoros_driver.rs) speaks MotoROS'
       simple_message over TCP itself: nothing else to install. With robot_ip:=127.0.0.1 and the
       emulator running (scripts/motoros_sim) the same launch rehearses everything over real TCP
       (test/e2e_tcp_*.test do exactly that).
     driver:=motoman_driver: ros-industrial's motoman_driver with the point-streaming patch
       (motoman PR #215) on ROS_PACKAGE_PATH instead.
     Same tracking args as motomini_mock.launch; no mock args (latency, noise). -->
<launch>
  <arg name="robot_ip" doc="IP address of the YRC1000micro (required)"/>
  <arg name="driver" default="native" doc="native (this project's MotoROS driver) or motoman_driver (ros-industrial's, patched)"/>
  <arg name="controller" default="yrc1000" doc="motoman_driver controller type (driver:=motoman_driver only)"/>
  <arg name="motion_port" default="50240" doc="the controller's motion port (driver:=native; 1..65535): a real MotoROS listens on 50240; an emulator elsewhere (scripts/motoros_sim --motion-port) lets tests run side by side"/>
  <arg name="state_port" default="50241" doc="the controller's state port (driver:=native; 1..65535; MotoROS: 50241)"/>
  <arg name="io_port" default="50242" doc="the controller's I/O port (driver:=native; 1..65535; MotoROS: 50242)"/>
  <!-- Out-of-range ports end roslaunch at once naming the arg; motoman_driver's launch files
       take no port arguments, so other ports with driver:=motoman_driver are refused too. -->
  <arg name="_motion_port_checked" value="$(eval motion_port if str(motion_port).isdigit() and 1 &lt;= int(motion_port) &lt;= 65535 and (driver == 'native' or int(motion_port) == 50240) else arg('ERROR: motion_port must be a TCP port in 1..65535, got ' + str(motion_port) + ('' if driver == 'native' else ' (driver:=motoman_driver takes only 50240)')))"/>
  <arg name="_state_port_checked" value="$(eval state_port if str(state_port).isdigit() and 1 &lt;= int(state_port) &lt;= 65535 and (driver == 'native' or int(state_port) == 50241) else arg('ERROR: state_port must be a TCP port in 1..65535, got ' + str(state_port) + ('' if driver == 'native' else ' (driver:=motoman_driver takes only 50241)')))"/>
  <arg name="_io_port_checked" value="$(eval io_port if str(io_port).isdigit() and 1 &lt;= int(io_port) &lt;= 65535 and (driver == 'native' or int(io_port) == 50242) else arg('ERROR: io_port must be a TCP port in 1..65535, got ' + str(io_port) + ('' if driver == 'native' else ' (driver:=motoman_driver takes only 50242)')))"/>
  <arg name="path_file" default="$(find motomini_dik)/config/paper_path_modified.txt" doc="data file to track (a relative path is taken from the folder roslaunch started in)"/>
  <arg name="mode" default="streaming" doc="streaming (closed-loop DIK), trajectory (the same DIK computed ahead, one joint_path_command: runs on an unpatched motoman_driver too) or position"/>
  <arg name="preset" default="fast" doc="slow (K 2.0, k 0.05), fast (K 3.25, k 0.05) or custom"/>
  <arg name="gain" default="yaml" doc="K (1/s), overrides the preset; yaml: the yaml's"/>
  <arg name="damping" default="yaml" doc="k of eq. 19, overrides the preset; yaml: the yaml's"/>
  <arg name="feedforward" default="yaml" doc="true: v_d + K e; false: the paper's eq. 23 (K e only); yaml: the yaml's"/>
  <arg name="latency_compensation" default="yaml" doc="auto, off, or a delay in seconds; yaml: the yaml's"/>
  <arg name="orientation" default="yaml" doc="tool_down, current, or [roll, pitch, yaw] for data files without rpy columns (see motomini_mock.launch)"/>
  <arg name="on_fault" default="yaml" doc="exit or wait; yaml: the yaml's"/>
  <arg name="scene" default="none" doc="scene YAML: the online clearance guard keeps the whole arm at least arm.min_clearance_m from its spheres (and from live ones on the obstacles topic); give the scene your objects are in"/>
  <arg name="on_path_collision" default="yaml" doc="refuse (default) or guard"/>
  <arg name="avoidance" default="yaml" doc="halt (default: the guard slows and halts), damp (velocity dampers steer the arm around obstacles) or scale (MoveIt Servo-style slowing near live obstacles; tracking.launch)"/>
  <arg name="approach" default="yaml" doc="plan (the approach to the path's start planned and checked with the path) or refuse (tracking.launch)"/>
  <arg name="max_live_spheres" default="yaml" doc="most live spheres from the obstacles topic the clearance guard checks, in [1, 1024] (tracking.launch)"/>
  <arg name="realtime_priority" default="yaml" doc="SCHED_FIFO priority of the trajectory node's threads, in [0, 99], 0: normal scheduling (tracking.launch)"/>
  <arg name="exit_when_done" default="false" doc="end the launch when the goal is reached"/>
  <arg name="required" default="true" doc="end the launch when a tracking node ends (tests set false)"/>
  <arg name="rviz" default="false" doc="RViz: robot, obstacles, planned and actual path (launch/visualization.launch)"/>
  <arg name="record" default="false" doc="rosbag the run (launch/record.launch)"/>
  <arg name="bag" default="$(optenv ROS_HOME /tmp)/motomini_run.bag" doc="rosbag file of record:=true (a relative path is taken from the folder roslaunch started in)"/>
  <arg name="output" default="screen" doc="screen or log: where the nodes' output goes"/>

  <param name="robot_description" textfile="$(find motomini_dik)/urdf/motomini.urdf"/>
  <rosparam param="controller_joint_names">[joint_1_s, joint_2_l, joint_3_u, joint_4_r, joint_5_b, joint_6_t]</rosparam>
  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher" output="log"/>

  <!-- The real driver: only in this file. -->
  <include if="$(eval driver == 'native')" file="$(find motomini_dik)/launch/motoros_driver.launch">
    <arg name="robot_ip" value="$(arg robot_ip)"/>
    <arg name="motion_port" value="$(arg _motion_port_checked)"/>
    <arg name="state_port" value="$(arg _state_port_checked)"/>
    <arg name="io_port" value="$(arg _io_port_checked)"/>
    <arg name="output" value="$(arg output)"/>
  </include>
  <include if="$(eval driver == 'motoman_driver')" file="$(find motoman_driver)/launch/robot_interface_streaming_$(arg controller).launch">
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
    <arg name="scene" value="$(arg scene)"/>
    <arg name="on_path_collision" value="$(arg on_path_collision)"/>
    <arg name="avoidance" value="$(arg avoidance)"/>
    <arg name="approach" value="$(arg approach)"/>
    <arg name="max_live_spheres" value="$(arg max_live_spheres)"/>
    <arg name="realtime_priority" value="$(arg realtime_priority)"/>
    <arg name="exit_when_done" value="$(arg exit_when_done)"/>
    <arg name="required" value="$(arg required)"/>
    <arg name="output" value="$(arg output)"/>
  </include>

  <include if="$(arg rviz)" file="$(find motomini_dik)/launch/visualization.launch">
    <arg name="path_file" value="$(arg path_file)"/>
  </include>

  <include if="$(arg record)" file="$(find motomini_dik)/launch/record.launch">
    <arg name="bag" value="$(arg bag)"/>
  </include>
</launch>
