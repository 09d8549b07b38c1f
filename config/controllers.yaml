# MoveIt's simple controller manager (moveit_simple_controller_manager) for this package's
# FollowJointTrajectory action server on the driver (mock_motoman_driver or motoros_driver):
# the action's topics are /joint_trajectory_action/{goal,cancel,status,feedback,result}, as
# ros-industrial's industrial_robot_client names them (name "" + action_ns). Load it in the
# MoveIt config's <robot>_moveit_controller_manager.launch.xml:
#   <param name="moveit_controller_manager" value="moveit_simple_controller_manager/MoveItSimpleControllerManager"/>
#   <rosparam file="$(find motomini_dik)/config/controllers.yaml"/>
# and set the execution margins of docs/moveit.md (the arm starts ~0.8 s after a goal).
controller_list:
  - name: ""
    action_ns: joint_trajectory_action
    type: FollowJointTrajectory
    default: true
    joints: [joint_1_s, joint_2_l, joint_3_u, joint_4_r, joint_5_b, joint_6_t]

# MoveIt's trajectory execution monitor (trajectory_execution.launch.xml params): a goal of
# duration T is aborted by MoveIt after T * scaling + margin. test/trajectory_action.test
# measures on the mock: the arm moves 0.78 s after the goal, and a 1.0 s goal SUCCEEDS after
# 1.77 s (T + 0.77 s), so MoveIt's default margin 0.5 s aborts every goal shorter than about
# 1.35 s. 1.5 s = the 0.77 s overhead + MoveIt's own 0.5 s + some: docs/moveit.md.
trajectory_execution:
  allowed_execution_duration_scaling: 1.2
  allowed_goal_duration_margin: 1.5
  # The driver refuses a trajectory whose first point is off the current position (REJECTED,
  # "Trajectory doesn't start at current position"); MoveIt checks its own start first.
  allowed_start_tolerance: 0.01
