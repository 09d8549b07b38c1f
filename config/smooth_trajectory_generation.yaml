# Parameters of smooth_trajectory_generation (private: loaded into ~ by the launch files).
# Every value here is also the node's built-in default. A bad value stops the node at start,
# before it waits for the reference or touches the robot, with an error naming the parameter. The launch args mode, preset, gain, damping, feedforward,
# latency_compensation and exit_when_done override the values below.

# --- route -------------------------------------------------------------------------------------
# streaming: closed-loop DIK, one point a message on joint_command every `period` (default).
# position:  the paper's traditional route (Fig. 13): each data-file point, through IK, sent as
#            its own joint_path_command (start at the current position, zero velocities) and
#            awaited until the arm is there and stopped. For the comparison only.
# trajectory: the streaming loop (same law, limits, tolerances) run ahead on an ideal,
#            latency-free plant from the current position at rest, and the whole joint
#            trajectory (a point every `period`, zero velocity at both ends) sent as ONE
#            joint_path_command: any motoman_driver, no streaming patch, runs the path in about
#            its planned time. The node watches it (tracking error, reference clock from the
#            motion's onset), calls stop_motion on the safety rules below (then exits: on_fault
#            wait does not apply), ends at the goal with robot_status.in_motion false, and
#            faults goal_timeout_s after the trajectory's duration.
mode: streaming

# Control period (s), in [0.004, 0.2]: 25 ms = 40 Hz, the MotoROS state rate.
period: 0.025

# --- control law (paper eqs. 19, 21, 23) ---------------------------------------------------------
# slow: K = 2.0, k = 0.05 (paper Fig. 14); fast: K = 3.25, k = 0.05 (Fig. 15);
# custom: set both gain and damping.
preset: fast
# gain (K, 1/s) and damping (k of eq. 19) override the preset when set:
# gain: 3.25
# damping: 0.05
# true: q_dot = J* (v_d + K e) (reference velocity fed forward); false: the paper's eq. 23 as
# printed, q_dot = J* K e.
feedforward: true
# Iterative-refinement steps of the DLS solve (0 = plain eq. 19): each removes most of the
# damping's bias on the commanded speed. With k = 0.05, a direction of singular value sigma gets
# 1 - (k^2 / (sigma^2 + k^2))^(steps + 1) of it: at a typical MotoMINI pose (sigma ~ 0.09)
# 76 % -> 94 % -> 99 % with 0, 1, 2 steps; near the wrist singularity (B ~ pi/2, where the paper
# path passes with sigma_min 0.011-0.05) 2 steps give only 60 % at sigma = 0.03 and the arm falls
# 0.9 mm behind there; 4 give 79 % (0.43 mm). |q_dot| <= (steps + 1) |v| / 2k stays bounded
# (and the joint velocity limit below applies). Integer in [0, 5].
dls_refinement: 4
# Cap on the feedback part K e: linear (m/s) and angular (rad/s). A far start or a large
# disturbance is closed at this speed at most.
max_correction_speed_m_s: 0.1
max_correction_rate_rad_s: 0.5

# --- limits ------------------------------------------------------------------------------------
# Joint velocity limit used: this fraction of the URDF's, in (0, 1]. The whole joint velocity
# vector is scaled down (direction kept) when a joint would exceed it; status VELOCITY_LIMIT.
velocity_limit_fraction: 0.9
# Joints brake before their URDF position limits at this deceleration (rad/s^2) and stop this
# far (rad) inside them; status JOINT_BOUND. Margin must be below half of every joint's range.
brake_accel_rad_s2: 10.0
joint_limit_margin_rad: 0.01
# Every command's joint accelerations (all three modes), rad/s^2: one number, or one per joint
# in chain order ([S, L, U, R, B, T]). The URDF gives none; the braking above uses a joint's own
# limit when it is lower. Streaming and trajectory: each joint's velocity changes by at most
# this times the period from one point to the next; position mode: each move lasts long enough
# for its cubic (peak acceleration 6 |dq| / T^2).
max_accel_rad_s2: 20.0
# Singularities, on the smallest singular value sigma of the 6x6 Jacobian:
#   sigma < singularity_warn: damping k^2 = k0^2 + (1 - (sigma/warn)^2) max_extra^2 (grows
#     smoothly, the motion slows); status DECELERATE_FOR_APPROACHING_SINGULARITY;
#   sigma < singularity_halt and the step would lower sigma: joint velocity zero; status
#     HALT_FOR_SINGULARITY (moving away from the singularity is always allowed).
# MotoMINI: sigma is about 0.09 in open poses, 0 at B = pi/2 (wrist) or U = pi/2 (elbow stretched).
singularity_warn: 0.02
singularity_halt: 0.004
singularity_max_extra_damping: 0.08

# --- latency -----------------------------------------------------------------------------------
# auto: estimate the command-to-motion delay online from the node's own commands and the joint
# feedback, and compensate it (Smith predictor + the reference clock of the arm); off: no
# compensation (the paper's loop on the measured state); or a fixed delay in seconds, e.g. 0.2.
latency_compensation: auto
# Delay assumed in auto mode until the arm has moved enough for the first estimate (s). It only
# labels the first measurements: the commands do not depend on it.
latency_prior_s: 0.2
# Largest delay the estimator considers (s), and the window of measurements it fits (s).
latency_max_s: 0.6
latency_window_s: 2.0

# --- streaming (MotoROS point streaming rules) --------------------------------------------------
# Every point after the first is timed this far ahead of the wall clock (s): the controller
# always holds about this much motion, so loop jitter never starves its interpolator.
# Must be below 0.5 s (the driver's 20-point queue).
stream_lead_s: 0.05
# If no point could be sent for this long (s, < 3.0, the driver's idle timeout), the stream is
# ended (empty message) and restarted with a zero-velocity point at the current position.
stream_max_gap_s: 0.5

# --- start and goal ----------------------------------------------------------------------------
# The reference clock starts when the arm is this close to the path's start (m, rad); before
# that it approaches the start (status APPROACHING_START).
start_tolerance_m: 0.001
start_tolerance_rad: 0.01
# Goal reached when within these (m, rad) for settle_time_s (s); then streaming ends (status DONE).
goal_tolerance_m: 0.0002
goal_tolerance_rad: 0.002
settle_time_s: 0.5
# Fault (stop, exit 1 or wait) if the start is not reached, or the goal not settled, this long
# (s) after the approach began / the planned arrival. Trajectory mode: the trajectory is not
# computed if its start or goal is not reached within it, and the run faults if the arm is not
# at the goal this long after the trajectory's duration (from the joint_path_command).
goal_timeout_s: 10.0
# Arrival time reported in the final log: the first time the arm is within this of the goal (m).
arrival_tolerance_m: 0.0005
# When the goal is reached: true ends the node (status 0), so launches of tests and benches end
# by themselves; false keeps it running (status DONE), not streaming.
exit_when_done: false

# --- safety ------------------------------------------------------------------------------------
# Watchdog: a fault (stop, then exit or wait) when a joint is more than this (rad) from the
# position commanded one estimated delay earlier for 10 cycles in a row (0.25 s): the driver
# has stopped executing the stream (e.g. it refused a point) or the arm is blocked.
max_deviation_rad: 0.05
# joint_states older than this (s) -> stop streaming at once (robot_status: older than
# max(this, 0.5 s)). MotoROS publishes every 25 ms.
stale_state_timeout_s: 0.2
# On stale state, in_error (alarm), e_stopped or drives off, streaming stops at once (the empty
# joint_command) and the reason is logged and published on ~status; then
#   exit: the node exits with status 1;
#   wait: it waits until the state is fresh, no alarm, no e-stop and the servos on again (the
#         node never re-enables them itself: the operator clears the cause and calls
#         `rosservice call /robot_enable`), then restarts with a zero-velocity point at the
#         current position and resumes the path from where the arm stopped.
on_fault: exit
# Every phase of a session has a timeout (s), so the node always ends (or, with
# exit_when_done false, reaches DONE or a fault):
#   startup_timeout_s   reference, joint_states and robot_status; the robot_enable service; a
#                       subscriber on joint_command (streaming);
#   enable_timeout_s    after robot_enable, until robot_status says motion is possible;
#   service_timeout_s   the joint_path_command service (position and trajectory modes);
#   goal_timeout_s      the approach to the start, and the goal after the planned arrival (above);
#   position_mode_timeout_s  each point in position mode (below).
startup_timeout_s: 60.0
enable_timeout_s: 10.0
service_timeout_s: 10.0

# --- before any motion -------------------------------------------------------------------------
# Before robot_enable the whole reference (every sample, not only the data-file points) is
# checked (motomini_dik::arm::feasibility): an IK solution with the tool orientation, inside the
# joint limits less joint_limit_margin_rad, on one continuous joint path from the arm's
# configuration (no elbow or wrist flip). A sample that fails ends the node with status 1 and an
# error naming the data-file line, the sample's time and the joint; robot_enable is not called
# and nothing is sent. Where the planned timing needs more than the joint speed limits in use,
# a warning says how much later the arm will arrive (the loop's velocity scaling keeps the
# limits; not a refusal).
# A path shorter than this in total (m), e.g. a one-point data file, is degenerate: if the tool
# is within it of the path's point (and within start_tolerance_rad of the orientation), the run
# ends at once as "already at the goal" (status DONE; exit_when_done ends the node); otherwise
# it is refused (a single point has no timing for a move).
degenerate_path_m: 0.001

# --- kinematics --------------------------------------------------------------------------------
# Parameter holding the URDF (the launch files load urdf/motomini.urdf there); if it is not set,
# the bundled MotoMINI URDF is used (a warning says so); set with another type than a string
# (e.g. an integer) it is an error naming the parameter.
robot_description_param: robot_description
base_frame: base
tip_frame: tool0

# --- position mode -----------------------------------------------------------------------------
# A point counts as reached when every joint is within this (rad) and the robot is not in motion.
position_mode_tolerance_rad: 0.001
# A point not reached this long (s) after its planned duration is a fault.
position_mode_timeout_s: 20.0

# --- Online whole-arm clearance guard (dik::guard). Every streamed command is checked against
# the spheres of `scene` and the live ones on the `obstacles` topic (visualization_msgs/MarkerArray
# of SPHERE, CUBE, CYLINDER, SPHERE_LIST, CUBE_LIST markers in frame base, bounded by spheres;
# a refused marker is logged and skipped, a marker in another frame or of another type holds the
# arm until a usable message: docs/tracking.md): below collision_slow_distance_m the approach is slowed
# (the clearance decays at most as exp(-t / collision_approach_time_s) towards the margin, the
# scene's arm.min_clearance_m, 5 mm by default), a step that would come within the margin is not
# sent (HALT_FOR_COLLISION), and held longer than collision_halt_timeout_s the node stops
# (STOPPED_COLLISION, exit 1). Trajectory and position mode check each trajectory before it is sent.
scene: ""                        # scene YAML (its obstacles and arm.min_clearance_m); "": live spheres only
avoidance: halt                  # halt: the guard slows and halts before obstacles; damp: velocity dampers steer the arm around them; scale: MoveIt Servo-style exponential slowing near live obstacles (docs/tracking.md)
on_path_collision: refuse        # refuse: a path the guard would halt on is refused before robot_enable; guard: start anyway
collision_slow_distance_m: 0.02  # m, >= the margin
collision_approach_time_s: 0.2   # s, > 0
collision_halt_timeout_s: 5.0    # s, > 0
realtime_priority: 50            # SCHED_FIFO priority of the node's threads (0: normal scheduling); not permitted: a warning, a raised nice value
approach: plan                   # arm away from the path's start: plan (whole-arm planner with a scene, else the straight tool line; checked and run with the path) or refuse
max_live_spheres: 64             # most live spheres from `obstacles` (more hold the arm), in [1, 1024]
# Moving obstacles: a marker key's velocity comes from its successive stamped poses (unstamped:
# it stands still); each command is certified against where a moving obstacle can be while the
# command is carried out (the measured delay + the period + servo_settle_s), and the measured
# arm within the margin of any obstacle ends the run (STOPPED_COLLISION). docs/tracking.md.
max_obstacle_speed_m_s: 2.0      # m/s, > 0: a faster estimate holds the arm; unknown motion grows at it
obstacle_timeout_s: 0.25         # s, > 0: a moving obstacle not updated this long has unknown motion
servo_settle_s: 0.06             # s, >= 0: the servo's settling after its command holds, beyond the delay
# The depth camera, `obstacle_cloud` (sensor_msgs/PointCloud2, any frame tf places): each cloud
# reduced in its subscriber's thread to at most cloud_max_volumes live spheres (voxels of
# cloud_voxel_m, doubled until they fit), the arm's own points removed; the guard checks
# max_live_spheres + cloud_max_volumes live spheres.
cloud_voxel_m: 0.02              # m, in [0.001, 1]
cloud_max_volumes: 128           # in [1, 1024]; with max_live_spheres at most 1024 together
cloud_min_points: 2              # points a voxel needs to be an obstacle (fewer: noise), >= 1
cloud_self_padding_m: 0.01       # m, in [0, 0.5]: padding of the arm's capsules for the self filter
cloud_timeout_s: 0.5             # s, > 0: once a cloud has come, no new one for longer holds the arm

