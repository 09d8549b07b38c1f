<!-- The mock Motoman driver alone: MotoROS' topics and services in the root namespace, as
     motoman_driver's robot_interface_streaming_yrc1000.launch gives them.
     Parameters: config/mock_driver.yaml (documented there); every arg left empty keeps the
     file's value. robot_ip, controller and version0 are accepted (and ignored) so that a launch
     file can include either this or the real driver's launch with the same args. -->
<launch>
  <arg name="robot_ip" default="" doc="ignored (real driver: controller IP)"/>
  <arg name="controller" default="yrc1000" doc="ignored (real driver: controller type)"/>
  <arg name="version0" default="true" doc="ignored (real driver: MotoROS 1 protocol)"/>
  <arg name="config" default="$(find motomini_dik)/config/mock_driver.yaml" doc="parameter file"/>
  <arg name="controller_joint_names" default="[joint_1_s, joint_2_l, joint_3_u, joint_4_r, joint_5_b, joint_6_t]"/>
  <arg name="state_period" default="" doc="state period (s)"/>
  <arg name="initial_positions" default="" doc="start joint positions (rad), e.g. [0, 0, 0, 0, 0, 0]"/>
  <arg name="start_enabled" default="" doc="servos on at start (true/false)"/>
  <arg name="transport_latency_s" default="" doc="command-to-motion latency (s)"/>
  <arg name="servo_time_constant_s" default="" doc="servo lag (s)"/>
  <arg name="path_start_overhead_s" default="" doc="joint_path_command start overhead (s)"/>
  <arg name="position_noise_rad" default="" doc="position noise (rad, sd)"/>
  <arg name="velocity_noise_rad_s" default="" doc="velocity noise (rad/s, sd)"/>
  <arg name="firmware_queue_size" default="" doc="points buffered by the firmware"/>
  <arg name="stream_queue_size" default="" doc="driver streaming queue (points)"/>
  <arg name="stream_timeout_s" default="" doc="streaming timeout (s)"/>
  <arg name="drop_every_nth" default="" doc="fault: drop every n-th command (0: none)"/>
  <arg name="estop" default="" doc="fault: e-stop pressed at start"/>
  <arg name="alarm_code" default="" doc="fault: alarm raised at start (0: none)"/>
  <arg name="interpolation_period_s" default="" doc="firmware interpolation period (s)"/>
  <arg name="noise_seed" default="" doc="noise seed"/>
  <arg name="stream_start_tolerance_rad" default="" doc="streaming start tolerance per axis (rad), a list of 6"/>
  <arg name="path_start_tolerance_rad" default="" doc="joint_path_command start tolerance (rad)"/>
  <arg name="max_state_age_s" default="" doc="joint_path_command: oldest current position accepted (s)"/>
  <arg name="auto_mode" default="" doc="PLAY/remote (true) or TEACH (false)"/>
  <arg name="urdf_file" default="" doc="URDF for the joint limits (empty: the package's)"/>
  <arg name="output" default="screen"/>

  <rosparam param="controller_joint_names" subst_value="true">$(arg controller_joint_names)</rosparam>

  <node pkg="motomini_dik" type="mock_motoman_driver" name="mock_motoman_driver" output="$(arg output)" required="true">
    <rosparam command="load" file="$(arg config)"/>
    <param if="$(eval state_period != '')" name="state_period" value="$(arg state_period)"/>
    <rosparam if="$(eval initial_positions != '')" param="initial_positions" subst_value="true">$(arg initial_positions)</rosparam>
    <param if="$(eval start_enabled != '')" name="start_enabled" value="$(arg start_enabled)"/>
    <param if="$(eval transport_latency_s != '')" name="transport_latency_s" value="$(arg transport_latency_s)"/>
    <param if="$(eval servo_time_constant_s != '')" name="servo_time_constant_s" value="$(arg servo_time_constant_s)"/>
    <param if="$(eval path_start_overhead_s != '')" name="path_start_overhead_s" value="$(arg path_start_overhead_s)"/>
    <param if="$(eval position_noise_rad != '')" name="position_noise_rad" value="$(arg position_noise_rad)"/>
    <param if="$(eval velocity_noise_rad_s != '')" name="velocity_noise_rad_s" value="$(arg velocity_noise_rad_s)"/>
    <param if="$(eval firmware_queue_size != '')" name="firmware_queue_size" value="$(arg firmware_queue_size)"/>
    <param if="$(eval stream_queue_size != '')" name="stream_queue_size" value="$(arg stream_queue_size)"/>
    <param if="$(eval stream_timeout_s != '')" name="stream_timeout_s" value="$(arg stream_timeout_s)"/>
    <param if="$(eval interpolation_period_s != '')" name="interpolation_period_s" value="$(arg interpolation_period_s)"/>
    <param if="$(eval noise_seed != '')" name="noise_seed" value="$(arg noise_seed)"/>
    <rosparam if="$(eval stream_start_tolerance_rad != '')" param="stream_start_tolerance_rad" subst_value="true">$(arg stream_start_tolerance_rad)</rosparam>
    <param if="$(eval path_start_tolerance_rad != '')" name="path_start_tolerance_rad" value="$(arg path_start_tolerance_rad)"/>
    <param if="$(eval max_state_age_s != '')" name="max_state_age_s" value="$(arg max_state_age_s)"/>
    <param if="$(eval auto_mode != '')" name="auto_mode" value="$(arg auto_mode)"/>
    <param if="$(eval urdf_file != '')" name="urdf_file" value="$(eval urdf_file if urdf_file[:1] in ('', '/') else env('PWD') + '/' + urdf_file)"/>
    <param if="$(eval drop_every_nth != '')" name="fault/drop_every_nth" value="$(arg drop_every_nth)"/>
    <param if="$(eval estop != '')" name="fault/estop" value="$(arg estop)"/>
    <param if="$(eval alarm_code != '')" name="fault/alarm_code" value="$(arg alarm_code)"/>
  </node>
</launch>
