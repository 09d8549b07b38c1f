# Parameters of mock_motoman_driver (private: loaded into ~ by launch/mock_driver.launch): the
# native driver (core/src/motoros/driver/motoman.rs) against the emulated controller (core/src/motoros/emulator/firmware.rs).
# Every value is the node's built-in default too (tolerances rounded); change them here or with the launch args.
# `controller_joint_names` (root namespace, as for the real driver) is set by the launch file.

# --- state ---------------------------------------------------------------------------------
# Period of joint_states, feedback_states and robot_status (s). MotoROS' firmware publishes
# every STATE_UPDATE_MIN_PERIOD = 25 ms: 40 Hz.
state_period: 0.025

# Start position (rad, controller joint order). The paper's start pose: tool0 at
# (0.207, 0.1, 0.015) m in `base`, tool pointing straight down (x along +x of base); computed
# with kinematics::ik on urdf/motomini.urdf. A cargo test checks FK of these values.
initial_positions: [0.4500297738086902, 0.4612176557953227, -0.13579926600132586, 0.0, 0.5970169217966892, -0.4500297738086963]

# URDF the joint position and velocity limits are read from ("" = the package's urdf/motomini.urdf).
urdf_file: ""

# Pendant mode: true = PLAY/remote (robot_status.mode 2 AUTO), as MotoROS needs to run INIT_ROS.
auto_mode: true

# Servos on at start-up. false, as the real controller: call robot_enable before motion.
start_enabled: false

# --- plant model -----------------------------------------------------------------------------
# Firmware interpolation period (s): the YRC1000micro's 4 ms interpolation clock.
interpolation_period_s: 0.004

# Time from a streamed point's arrival to the start of its motion (s). Real controllers show
# ~150-250 ms from command to motion (motoman issues #219, #252): 0.18 s plus the servo lag's
# ~0.02 s is 0.20 s, the middle of that range.
transport_latency_s: 0.18

# First-order servo lag between commanded and actual position (s): a position loop gain of
# 50 1/s, typical of small Yaskawa servo axes. 0 disables it.
servo_time_constant_s: 0.02

# Time from a joint_path_command to the start of its motion (s). Fitted to the paper's Fig. 13:
# 133 points sent one trajectory each and awaited took ~100 s for 14.2 s of motion, i.e.
# (100 - 14.2) / 133 = 0.65 s lost per point, ~0.15 s of which is the awaiting node's
# completion check (servo settling until in_motion clears, 40 Hz polling): 0.5 s replays
# Fig. 13 at ~0.75 s per point, ~100 s in all (cargo test ..._reproduce_fig_13).
path_start_overhead_s: 0.5

# Measurement noise added to the published positions (rad) and velocities (rad/s), standard
# deviation. 0: the real encoders resolve ~1e-5 rad, below anything a node should care about.
# Note: noise on positions above the start tolerance below makes streaming starts fail (3011),
# as on a real robot whose feedback is not its position.
position_noise_rad: 0.0
velocity_noise_rad_s: 0.0
noise_seed: 1

# --- MotoROS rules -----------------------------------------------------------------------------
# The firmware's increment queue (entries of one interpolation period: 200 x 4 ms = 0.8 s of motion).
# A streamed point is answered BUSY while it does not fit; the driver resends it (fact sheet section 4.4).
firmware_queue_size: 200

# How long the firmware's START_TRAJ_MODE (robot_enable) takes (s, 0..60). A real controller
# takes about 1.5 s (motoros_sim's default, --enable-delay-s); the mock answers at once (0) so
# that the in-process tests keep their timing. Set it to rehearse a slow enable.
enable_delay_s: 0.0

# The PC-side driver's point-streaming queue: one more point stops streaming.
stream_queue_size: 20

# Streaming goes back to IDLE after this long without a new point, queue empty (s).
stream_timeout_s: 3.0

# A streaming start point must be within 30 firmware pulses of the current position, else 3011.
# Per axis (rad): 30 pulses at 2^17 pulses per motor turn and a gear ratio estimated as motor
# top speed (6000 rpm) / axis max speed (URDF): S, L 1.26e-5; U 1.68e-5; R, B, T 2.40e-5.
# Yaskawa does not publish the MotoMINI pulse ratios; this is the high-resolution end, so a
# start the mock accepts is one the controller accepts. Put the controller's values here if known.
stream_start_tolerance_rad: [1.2583e-5, 1.2583e-5, 1.6778e-5, 2.3968e-5, 2.3968e-5, 2.3968e-5]

# joint_path_command: first point vs current position (rad), and the largest age of the
# current position it accepts (s): motoman_driver's 1e-4 rad and 1.0 s.
path_start_tolerance_rad: 1.0e-4
max_state_age_s: 1.0

# --- fault injection (tests) -------------------------------------------------------------------
# At start-up: e-stop pressed, an alarm raised (code, 0 = none), drop every n-th command (0 = none).
# At run time use the services ~set_estop, ~set_hold, ~set_remote (std_srvs/SetBool), ~inject_alarm (std_srvs/Trigger,
# code from fault/inject_alarm_code), ~inject_stale_state (std_srvs/Trigger, no state for
# fault/stale_duration_s), ~set_drop_commands (std_srvs/SetBool: drop every command).
fault:
  estop: false
  alarm_code: 0
  drop_every_nth: 0
  inject_alarm_code: 4100
  stale_duration_s: 2.0
