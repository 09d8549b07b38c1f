<!-- The two tracking nodes, whatever the driver: path_planning_input and
     smooth_trajectory_generation with their config/*.yaml (documented there). Included by
     motomini_mock.launch and motomini_real.launch; an arg left at "yaml" (or empty) keeps the file's value. -->
<launch>
  <arg name="path_file" default="$(find motomini_dik)/config/paper_path_modified.txt" doc="data file to track (x y z [roll pitch yaw] per line); a relative path is taken from the folder roslaunch started in"/>
  <arg name="mode" default="yaml" doc="streaming (closed-loop DIK, a point every 25 ms on joint_command), position (one joint_path_command per data-file point, awaited) or trajectory (the same closed-loop DIK computed ahead, sent as one joint_path_command); yaml: the yaml's"/>
  <arg name="preset" default="yaml" doc="slow (K 2.0, k 0.05), fast (K 3.25, k 0.05) or custom; yaml: the yaml's"/>
  <arg name="gain" default="yaml" doc="K (1/s), overrides the preset; yaml: the yaml's"/>
  <arg name="damping" default="yaml" doc="k of eq. 19 (DLS damping), overrides the preset; yaml: the yaml's"/>
  <arg name="feedforward" default="yaml" doc="true: v_d + K e; false: the paper's eq. 23 (K e only); yaml: the yaml's"/>
  <arg name="latency_compensation" default="yaml" doc="auto, off, or a delay in seconds; yaml: the yaml's"/>
  <arg name="orientation" default="yaml" doc="tool_down, current, or [roll, pitch, yaw], for data files without roll/pitch/yaw columns; yaml: the yaml's"/>
  <arg name="on_fault" default="yaml" doc="exit or wait; yaml: the yaml's"/>
  <arg name="scene" default="none" doc="scene YAML whose spheres the online clearance guard keeps the whole arm clear of (arm.min_clearance_m); none: no static spheres (the `obstacles` topic still counts)"/>
  <arg name="on_path_collision" default="yaml" doc="refuse (a path the guard would halt on is refused before anything moves) or guard (start, and let the guard halt); yaml: the yaml's"/>
  <arg name="approach" default="yaml" doc="arm away from the path's start: plan (planned, checked and run with the path: the whole-arm planner with a scene, else the straight tool line) or refuse (nothing moves); yaml: the yaml's"/>
  <arg name="avoidance" default="yaml" doc="halt (the guard slows and halts before obstacles), damp (velocity dampers steer the arm around them, the path waits) or scale (MoveIt Servo-style exponential slowing near live obstacles); the guard still judges every command; yaml: the yaml's (halt)"/>
  <arg name="max_live_spheres" default="yaml" doc="most live spheres from the `obstacles` topic the clearance guard checks, in [1, 1024]; more hold the arm until fewer come; yaml: the yaml's (64)"/>
  <arg name="realtime_priority" default="yaml" doc="SCHED_FIFO priority of the trajectory node's threads, in [0, 99] (0: normal scheduling; not permitted: a warning and a raised nice value); yaml: the yaml's (50)"/>
  <arg name="exit_when_done" default="false" doc="end the trajectory node when the goal is reached"/>
  <arg name="output" default="screen" doc="screen or log: where the nodes' output goes"/>
  <arg name="required" default="true" doc="end the launch when a node ends (tests set false to watch the exit)"/>

  <node pkg="motomini_dik" type="path_planning_input" name="path_planning_input" output="$(arg output)" required="$(arg required)">
    <rosparam command="load" file="$(find motomini_dik)/config/path_planning_input.yaml"/>
    <param name="path_file" value="$(eval path_file if path_file[:1] in ('', '/') else env('PWD') + '/' + path_file)"/>
    <rosparam if="$(eval orientation not in ('', 'yaml'))" param="orientation" subst_value="true">$(arg orientation)</rosparam>
  </node>

  <node pkg="motomini_dik" type="smooth_trajectory_generation" name="smooth_trajectory_generation" output="$(arg output)" required="$(arg required)">
    <rosparam command="load" file="$(find motomini_dik)/config/smooth_trajectory_generation.yaml"/>
    <param if="$(eval mode not in ('', 'yaml'))" name="mode" value="$(arg mode)"/>
    <param if="$(eval preset not in ('', 'yaml'))" name="preset" value="$(arg preset)"/>
    <param if="$(eval gain not in ('', 'yaml'))" name="gain" value="$(arg gain)"/>
    <param if="$(eval damping not in ('', 'yaml'))" name="damping" value="$(arg damping)"/>
    <param if="$(eval feedforward not in ('', 'yaml'))" name="feedforward" value="$(arg feedforward)"/>
    <param if="$(eval latency_compensation not in ('', 'yaml'))" name="latency_compensation" type="str" value="$(arg latency_compensation)"/>
    <param if="$(eval on_fault not in ('', 'yaml'))" name="on_fault" value="$(arg on_fault)"/>
    <param if="$(eval scene not in ('', 'none'))" name="scene" value="$(eval scene if scene[:1] in ('', '/') else env('PWD') + '/' + scene)"/>
    <param if="$(eval on_path_collision not in ('', 'yaml'))" name="on_path_collision" value="$(arg on_path_collision)"/>
    <param if="$(eval approach not in ('', 'yaml'))" name="approach" value="$(arg approach)"/>
    <param if="$(eval avoidance not in ('', 'yaml'))" name="avoidance" value="$(arg avoidance)"/>
    <param if="$(eval max_live_spheres not in ('', 'yaml'))" name="max_live_spheres" value="$(arg max_live_spheres)"/>
    <param if="$(eval realtime_priority not in ('', 'yaml'))" name="realtime_priority" value="$(arg realtime_priority)"/>
    <param name="exit_when_done" value="$(arg exit_when_done)"/>
  </node>
</launch>
