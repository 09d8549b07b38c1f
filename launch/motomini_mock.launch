<!-- The whole pipeline on the bench, no robot needed (paper Fig. 1):
       data file -> path_planning_input -> smooth_trajectory_generation -> mock Motoman driver
     plus robot_state_publisher on urdf/motomini.urdf (TF for rviz).
     Run:  roslaunch motomini_dik motomini_mock.launch [exit_when_done:=true] [preset:=slow] ...
     Parameters: config/path_planning_input.yaml, config/smooth_trajectory_generation.yaml
     (documented there) and config/mock_driver.yaml (the mock). An arg left at "yaml" keeps the file's value.
     Nodes are required: when the trajectory node ends (exit_when_done, a fault) the launch ends. -->
<launch>
  <arg name="path_file" default="$(find motomini_dik)/config/paper_path_modified.txt" doc="data file to track (a relative path is taken from the folder roslaunch started in)"/>
  <arg name="mode" default="streaming" doc="streaming (closed-loop DIK), trajectory (the same DIK computed ahead, one joint_path_command) or position (one joint_path_command per point)"/>
  <arg name="preset" default="fast" doc="slow (K 2.0, k 0.05), fast (K 3.25, k 0.05) or custom"/>
  <arg name="gain" default="yaml" doc="K (1/s), overrides the preset; yaml: the yaml's"/>
  <arg name="damping" default="yaml" doc="k of eq. 19, overrides the preset"/>
  <arg name="feedforward" default="yaml" doc="true: v_d + K e; false: the paper's eq. 23 (K e only)"/>
  <arg name="latency_compensation" default="yaml" doc="auto, off, or a delay in seconds"/>
  <arg name="orientation" default="yaml" doc="tool_down, current, or [roll, pitch, yaw], for data files without roll/pitch/yaw columns (a file with them is followed point by point; current or an explicit list is then an error)"/>
  <arg name="on_fault" default="yaml" doc="exit or wait"/>
  <arg name="scene" default="none" doc="scene YAML for the online clearance guard (none: only live spheres from the obstacles topic; a relative path is taken from the folder roslaunch started in). The paper path's forearm passes through sphere 1: with scene:=config/paper_scene.yaml it is refused; track config/paper_path_whole_arm.txt"/>
  <arg name="on_path_collision" default="yaml" doc="refuse or guard (tracking.launch)"/>
  <arg name="avoidance" default="yaml" doc="halt, damp or scale: how the tracker meets obstacles near the arm (tracking.launch)"/>
  <arg name="approach" default="yaml" doc="plan or refuse the approach to the path's start (tracking.launch)"/>
  <arg name="max_live_spheres" default="yaml" doc="most live spheres the clearance guard checks (tracking.launch)"/>
  <arg name="realtime_priority" default="yaml" doc="SCHED_FIFO priority of the trajectory node (tracking.launch)"/>
  <arg name="exit_when_done" default="false" doc="end the launch when the goal is reached"/>
  <arg name="latency" default="yaml" doc="mock only: transport latency of its plant (s); the trajectory node never reads it"/>
  <arg name="noise" default="yaml" doc="mock only: joint position noise (rad, sd)"/>
  <arg name="initial_positions" default="yaml" doc="mock only: start joint positions (rad)"/>
  <arg name="rviz" default="false" doc="RViz: robot, obstacles, planned and actual path (launch/visualization.launch)"/>
  <arg name="record" default="false" doc="rosbag the run (launch/record.launch)"/>
  <arg name="bag" default="$(optenv ROS_HOME /tmp)/motomini_run.bag" doc="rosbag file of record:=true (a relative path is taken from the folder roslaunch started in)"/>
  <arg name="output" default="screen" doc="screen or log: where the nodes' output goes"/>
  <arg name="required" default="true" doc="end the launch when a tracking node ends (tests set false)"/>

  <param name="robot_description" textfile="$(find motomini_dik)/urdf/motomini.urdf"/>
  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher" output="log"/>

  <include file="$(find motomini_dik)/launch/mock_driver.launch">
    <arg name="transport_latency_s" value="$(arg latency)"/>
    <arg name="position_noise_rad" value="$(arg noise)"/>
    <arg name="initial_positions" value="$(arg initial_positions)"/>
    <arg name="output" value="$(arg output)"/>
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
    <arg name="output" value="$(arg output)"/>
    <arg name="required" value="$(arg required)"/>
  </include>

  <include if="$(arg rviz)" file="$(find motomini_dik)/launch/visualization.launch">
    <arg name="path_file" value="$(arg path_file)"/>
  </include>

  <include if="$(arg record)" file="$(find motomini_dik)/launch/record.launch">
    <arg name="bag" value="$(arg bag)"/>
  </include>
</launch>
