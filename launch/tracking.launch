<!-- The two tracking nodes, whatever the driver: path_planning_input and
     smooth_trajectory_generation with their config/*.yaml (documented there). Included by
     motomini_mock.launch and motomini_real.launch; an empty arg keeps the file's value. -->
<launch>
  <arg name="path_file" default="$(find motomini_dik)/config/paper_path_modified.txt"/>
  <arg name="mode" default="" doc="streaming (closed-loop DIK, a point every 25 ms on joint_command), position (one joint_path_command per data-file point, awaited) or trajectory (the same closed-loop DIK computed ahead, sent as one joint_path_command); empty: the yaml's"/>
  <arg name="preset" default=""/>
  <arg name="gain" default=""/>
  <arg name="damping" default=""/>
  <arg name="feedforward" default=""/>
  <arg name="latency_compensation" default=""/>
  <arg name="orientation" default=""/>
  <arg name="on_fault" default=""/>
  <arg name="scene" default="" doc="scene YAML whose spheres the online clearance guard keeps the whole arm clear of (arm.min_clearance_m); empty: no static spheres (the `obstacles` topic still counts)"/>
  <arg name="on_path_collision" default="" doc="refuse (a path the guard would halt on is refused before anything moves) or guard (start, and let the guard halt); empty: the yaml's"/>
  <arg name="exit_when_done" default="false"/>
  <arg name="output" default="screen"/>
  <arg name="required" default="true" doc="end the launch when a node ends (tests set false to watch the exit)"/>

  <node pkg="motomini_dik" type="path_planning_input" name="path_planning_input" output="$(arg output)" required="$(arg required)">
    <rosparam command="load" file="$(find motomini_dik)/config/path_planning_input.yaml"/>
    <param name="path_file" value="$(eval path_file if path_file[:1] in ('', '/') else env('PWD') + '/' + path_file)"/>
    <rosparam if="$(eval orientation != '')" param="orientation" subst_value="true">$(arg orientation)</rosparam>
  </node>

  <node pkg="motomini_dik" type="smooth_trajectory_generation" name="smooth_trajectory_generation" output="$(arg output)" required="$(arg required)">
    <rosparam command="load" file="$(find motomini_dik)/config/smooth_trajectory_generation.yaml"/>
    <param if="$(eval mode != '')" name="mode" value="$(arg mode)"/>
    <param if="$(eval preset != '')" name="preset" value="$(arg preset)"/>
    <param if="$(eval gain != '')" name="gain" value="$(arg gain)"/>
    <param if="$(eval damping != '')" name="damping" value="$(arg damping)"/>
    <param if="$(eval feedforward != '')" name="feedforward" value="$(arg feedforward)"/>
    <param if="$(eval latency_compensation != '')" name="latency_compensation" type="str" value="$(arg latency_compensation)"/>
    <param if="$(eval on_fault != '')" name="on_fault" value="$(arg on_fault)"/>
    <param if="$(eval scene != '')" name="scene" value="$(eval scene if scene[:1] in ('', '/') else env('PWD') + '/' + scene)"/>
    <param if="$(eval on_path_collision != '')" name="on_path_collision" value="$(arg on_path_collision)"/>
    <param name="exit_when_done" value="$(arg exit_when_done)"/>
  </node>
</launch>
