<!-- rosbag of a run: everything that explains it, a refused or halted one too. Included by
     motomini_mock.launch / motomini_real.launch with record:=true; bench_report reads the bag:
       bench_report (options out, run: see src/bin/bench_report.rs) reads it
     Recorded (names relative to this launch's namespace, so a namespaced pipeline records its
     own): the reference, the commands (joint_command, joint_path_command), the joint states,
     the driver's feedback_states / robot_status / motion_refused / command_result, the
     trajectory node's tracking_error, status, desired and actual pose, the live obstacles,
     tf and tf_static, the FollowJointTrajectory action's goal/cancel/status/feedback/result,
     and /rosout (every node's log lines, the reasons of a refusal or a halt).
     rosbag closes the bag when roslaunch ends (exit_when_done, Ctrl-C). -->
<launch>
  <arg name="bag" default="$(optenv ROS_HOME /tmp)/motomini_run.bag" doc="output bag file (an absolute path; default $ROS_HOME/motomini_run.bag, i.e. .ros/ of the checkout under scripts/ros)"/>
  <arg name="trajectory_node" default="smooth_trajectory_generation" doc="name of the trajectory node whose ~tracking_error, ~status, ~desired_pose, ~actual_pose are recorded"/>

  <!-- a relative bag resolves against the folder roslaunch was started from ($PWD), not ROS_HOME -->
  <arg name="bag_path" value="$(eval bag if bag[:1] in ('', '/') else env('PWD') + '/' + bag)"/>

  <node pkg="rosbag" type="record" name="record" output="log"
        args="--output-name=$(arg bag_path) --tcpnodelay
              reference joint_states feedback_states robot_status joint_command joint_path_command
              motion_refused obstacles tf tf_static /rosout
              mock_motoman_driver/command_result motoros_driver/command_result
              joint_trajectory_action/goal joint_trajectory_action/cancel joint_trajectory_action/status
              joint_trajectory_action/feedback joint_trajectory_action/result
              $(arg trajectory_node)/tracking_error $(arg trajectory_node)/status
              $(arg trajectory_node)/desired_pose $(arg trajectory_node)/actual_pose"/>
</launch>
