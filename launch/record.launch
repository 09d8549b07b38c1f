<!-- rosbag of a run: the reference, the commands, the joint states, the driver's status and the
     trajectory node's tracking error, status, desired and actual pose. Included by
     motomini_mock.launch / motomini_real.launch with record:=true; bench_report reads the bag:
       bench_report (options out, run: see src/bin/bench_report.rs) reads it
     Args: bag (output file; default $ROS_HOME/motomini_run.bag, i.e. .ros/ of the checkout).
     rosbag closes the bag when roslaunch ends (exit_when_done, Ctrl-C). -->
<launch>
  <arg name="bag" default="$(optenv ROS_HOME /tmp)/motomini_run.bag"/>
  <arg name="trajectory_node" default="smooth_trajectory_generation"/>

  <node pkg="rosbag" type="record" name="record" output="log"
        args="--output-name=$(arg bag) --tcpnodelay
              /reference /joint_states /feedback_states /robot_status /joint_command /joint_path_command
              /$(arg trajectory_node)/tracking_error /$(arg trajectory_node)/status
              /$(arg trajectory_node)/desired_pose /$(arg trajectory_node)/actual_pose"/>
</launch>
