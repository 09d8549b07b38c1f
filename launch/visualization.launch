<!-- RViz view of a run: the robot model (robot_description and TF from the including launch's
     robot_state_publisher), the planned path and the actual tool path as lines (scene_visualizer,
     latched visualization_marker_array in the planning frame), and what the clearance guard
     checks, from the trajectory node's own state (its latched
     /smooth_trajectory_generation/guarded_scene: the scene's and the live spheres, the arm's
     clearance, the last halt) beside the raw `obstacles` topic.
     Included by motomini_mock.launch / motomini_real.launch with rviz:=true; alone:
       roslaunch motomini_dik visualization.launch path_file:=FILE
     Args: frame (the planning frame), path_file (planned data file, "" = none),
     rviz (false: markers only, e.g. for a headless recording), rviz_config. -->
<launch>
  <arg name="frame" default="base" doc="the planning frame: the paths' markers' frame"/>
  <arg name="path_file" default="$(find motomini_dik)/config/paper_path_modified.txt" doc="planned data file drawn as a line (empty: none)"/>
  <arg name="rviz" default="true" doc="false: markers only (e.g. for a headless recording)"/>
  <arg name="rviz_config" default="$(find motomini_dik)/config/motomini.rviz" doc="RViz configuration file"/>

  <node pkg="motomini_dik" type="scene_visualizer" name="scene_visualizer" output="screen">
    <param name="frame" value="$(arg frame)"/>
    <param name="path_file" value="$(eval path_file if path_file[:1] in ('', '/') else env('PWD') + '/' + path_file)"/>
    <param name="rate" value="5"/>  <!-- an integer: read as a number like every float parameter -->
    <param name="min_step" value="0.001"/>
  </node>

  <arg name="rviz_config_path" value="$(eval rviz_config if rviz_config[:1] in ('', '/') else env('PWD') + '/' + rviz_config)"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(arg rviz_config_path)" output="log"/>
</launch>
