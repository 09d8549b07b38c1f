<!-- The mock Motoman driver alone: MotoROS' topics and services in the root namespace, as
     motoman_driver's robot_interface_streaming_yrc1000.launch gives them.
     Parameters: config/mock_driver.yaml (documented there); every arg left at its default
     "yaml" keeps the file's value (an empty value does too). robot_ip, controller and version0 are accepted (and ignored) so that a launch
     file can include either this or the real driver's launch with the same args. -->
<launch>
  <arg name="robot_ip" default="ignored" doc="ignored (real driver: controller IP)"/>
  <arg name="controller" default="yrc1000" doc="ignored (real driver: controller type)"/>
  <arg name="version0" default="true" doc="ignored (real driver: MotoROS 1 protocol)"/>
  <arg name="config" default="$(find motomini_dik)/config/mock_driver.yaml" doc="parameter file (config/mock_driver.yaml documents every parameter)"/>
  <arg name="controller_joint_names" default="[joint_1_s, joint_2_l, joint_3_u, joint_4_r, joint_5_b, joint_6_t]" doc="the controller's joint names, in order (the ROS parameter controller_joint_names)"/>
  <arg name="state_period" default="yaml" doc="state period (s)"/>
  <arg name="initial_positions" default="yaml" doc="start joint positions (rad), e.g. [0, 0, 0, 0, 0, 0]"/>
  <arg name="start_enabled" default="yaml" doc="servos on at start (true/false)"/>
  <arg name="transport_latency_s" default="yaml" doc="command-to-motion latency (s)"/>
  <arg name="servo_time_constant_s" default="yaml" doc="servo lag (s)"/>
  <arg name="path_start_overhead_s" default="yaml" doc="joint_path_command start overhead (s)"/>
  <arg name="position_noise_rad" default="yaml" doc="position noise (rad, sd)"/>
  <arg name="velocity_noise_rad_s" default="yaml" doc="velocity noise (rad/s, sd)"/>
  <arg name="firmware_queue_size" default="yaml" doc="points buffered by the firmware"/>
  <arg name="stream_queue_size" default="yaml" doc="driver streaming queue (points)"/>
  <arg name="stream_timeout_s" default="yaml" doc="streaming timeout (s)"/>
  <arg name="drop_every_nth" default="yaml" doc="fault: drop every n-th command (0: none)"/>
  <arg name="estop" default="yaml" doc="fault: e-stop pressed at start"/>
  <arg name="alarm_code" default="yaml" doc="fault: alarm raised at start (0: none)"/>
  <arg name="interpolation_period_s" default="yaml" doc="firmware interpolation period (s)"/>
  <arg name="noise_seed" default="yaml" doc="noise seed"/>
  <arg name="stream_start_tolerance_rad" default="yaml" doc="streaming start tolerance per axis (rad), a list of 6"/>
  <arg name="path_start_tolerance_rad" default="yaml" doc="joint_path_command start tolerance (rad)"/>
  <arg name="max_state_age_s" default="yaml" doc="joint_path_command: oldest current position accepted (s)"/>
  <arg name="auto_mode" default="yaml" doc="PLAY/remote (true) or TEACH (false)"/>
  <arg name="urdf_file" default="package" doc="URDF for the joint limits (&quot;package&quot;: urdf/motomini.urdf); a relative path is taken from the folder roslaunch started in"/>
  <arg name="output" default="screen" doc="screen or log: where the node's output goes"/>

  <rosparam param="controller_joint_names" subst_value="true">$(arg controller_joint_names)</rosparam>

  <node pkg="motomini_dik" type="mock_motoman_driver" name="mock_motoman_driver" output="$(arg output)" required="true">
    <rosparam command="load" file="$(arg config)"/>
    <param if="$(eval state_period not in ('', 'yaml'))" name="state_period" value="$(arg state_period)"/>
    <rosparam if="$(eval initial_positions not in ('', 'yaml'))" param="initial_positions" subst_value="true">$(arg initial_positions)</rosparam>
    <param if="$(eval start_enabled not in ('', 'yaml'))" name="start_enabled" value="$(arg start_enabled)"/>
    <param if="$(eval transport_latency_s not in ('', 'yaml'))" name="transport_latency_s" value="$(arg transport_latency_s)"/>
    <param if="$(eval servo_time_constant_s not in ('', 'yaml'))" name="servo_time_constant_s" value="$(arg servo_time_constant_s)"/>
    <param if="$(eval path_start_overhead_s not in ('', 'yaml'))" name="path_start_overhead_s" value="$(arg path_start_overhead_s)"/>
    <param if="$(eval position_noise_rad not in ('', 'yaml'))" name="position_noise_rad" value="$(arg position_noise_rad)"/>
    <param if="$(eval velocity_noise_rad_s not in ('', 'yaml'))" name="velocity_noise_rad_s" value="$(arg velocity_noise_rad_s)"/>
    <param if="$(eval firmware_queue_size not in ('', 'yaml'))" name="firmware_queue_size" value="$(arg firmware_queue_size)"/>
    <param if="$(eval stream_queue_size not in ('', 'yaml'))" name="stream_queue_size" value="$(arg stream_queue_size)"/>
    <param if="$(eval stream_timeout_s not in ('', 'yaml'))" name="stream_timeout_s" value="$(arg stream_timeout_s)"/>
    <param if="$(eval interpolation_period_s not in ('', 'yaml'))" name="interpolation_period_s" value="$(arg interpolation_period_s)"/>
    <param if="$(eval noise_seed not in ('', 'yaml'))" name="noise_seed" value="$(arg noise_seed)"/>
    <rosparam if="$(eval stream_start_tolerance_rad not in ('', 'yaml'))" param="stream_start_tolerance_rad" subst_value="true">$(arg stream_start_tolerance_rad)</rosparam>
    <param if="$(eval path_start_tolerance_rad not in ('', 'yaml'))" name="path_start_tolerance_rad" value="$(arg path_start_tolerance_rad)"/>
    <param if="$(eval max_state_age_s not in ('', 'yaml'))" name="max_state_age_s" value="$(arg max_state_age_s)"/>
    <param if="$(eval auto_mode not in ('', 'yaml'))" name="auto_mode" value="$(arg auto_mode)"/>
    <param if="$(eval urdf_file not in ('', 'package'))" name="urdf_file" value="$(eval urdf_file if urdf_file[:1] in ('', '/') else env('PWD') + '/' + urdf_file)"/>
    <param if="$(eval drop_every_nth not in ('', 'yaml'))" name="fault/drop_every_nth" value="$(arg drop_every_nth)"/>
    <param if="$(eval estop not in ('', 'yaml'))" name="fault/estop" value="$(arg estop)"/>
    <param if="$(eval alarm_code not in ('', 'yaml'))" name="fault/alarm_code" value="$(arg alarm_code)"/>
  </node>
</launch>
