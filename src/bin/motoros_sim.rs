//! motoros_sim: an emulated YRC1000micro running MotoROS 1.9.12 for any simple_message client
//! (motoman_driver, our `motoros_driver`, a test), on TCP, with no ROS master needed.
//!
//! Ports as on the controller (motion 50240, state 50241, I/O 50242; fact sheet
//! `/work/shared/motoros-simple-message.md` §1.1) plus a text control port (50243) for fault
//! injection, documented in `motomini_dik::motoros::emulator::server`. Servos are OFF at start, as on a
//! real controller: `robot_enable` (START_TRAJ_MODE) switches them on.
//!
//! `--help` lists every link behaviour with its source in MotoROS and the control commands
//! (the same as docs/motoros-emulator.md).
//!
//! roslaunch appends `__name:=...`, `__log:=...` and remappings `a:=b`: every argument
//! containing `:=` is dropped before parsing. Bad arguments: a message and exit code 2.
//! SIGINT / SIGTERM: the server stops and the process exits 0.

use std::process::ExitCode;
use std::sync::mpsc;
use std::sync::{Arc, Mutex};

use clap::Parser;

use motomini_dik::kinematics::{Chain, JointVector, DOF};
use motomini_dik::motoros::emulator::firmware::{
    Firmware, FirmwareConfig, FirmwareConfigError, FirmwareError, CONTROLLER_ENERGY_SAVING_WAKE_S,
    CONTROLLER_INIT_ROS_PULSE_DELAY_S, CONTROLLER_START_TRAJ_MODE_S, MAX_START_TRAJ_MODE_S,
};
use motomini_dik::motoros::emulator::plant::CONTROLLER_DEAD_TIME_S;
use motomini_dik::motoros::emulator::server::{Server, ServerConfig, CONTROL_PORT};
use motomini_dik::motoros::emulator::sim_link::Clock;
use motomini_dik::motoros::wire::simple_message::port;
use motomini_dik::robot::PAPER_START_Q_RAD;

/// Every link event and what the emulator does, with its source in MotoROS 1.9.12
/// (ros-industrial/motoman, motoman_driver/MotoPlus/; fact sheet
/// /work/shared/motoros-simple-message.md, section in brackets). docs/motoros-emulator.md says
/// the same.
const LINK_BEHAVIOURS: &str = "\
LINK BEHAVIOURS (MotoROS 1.9.12; source file and function in motoman_driver/MotoPlus/):
  clients per port      motion 1, state 4, I/O 1 (Controller.h MAX_*_CONNECTIONS) [1.1]
  second client         a second motion/I/O client (a fifth state one) is closed at once while the
                        motion queue holds data, else the oldest connection is closed and the new one
                        served (MotionServer.c Ros_MotionServer_StartNewConnection; StateServer.c,
                        IoServer.c likewise) [1.1]
  motion close          the client closes, recv <= 0, a send fails, DISCONNECT succeeds, a type
                        13/15/2002/2017 arrives, or `drop`: the increment tasks are deleted, so no
                        increment reaches the arm from now on (it holds); the rest of a pending point
                        not yet decomposed is lost (hasDataToProcess = FALSE); the increment queue
                        (<= 200 entries: 0.714 s of 25 ms points, 0.8 s of whole-tick ones),
                        trajectory mode, INIT_ROS and motion_possible
                        STAY (MotionServer.c Ros_MotionServer_StopConnection: no ClearQ;
                        Ros_MotionServer_WaitForSimpleMsg) [1.1, 6]
  slot hold             the motion slot stays taken 50 ms after a motion connection ends, however it
                        ends: a motion client that comes meanwhile while the queue holds data is
                        closed at once, and nothing changes; with an empty queue the old slot is
                        freed for it; a connection the controller closes itself has its socket closed
                        at the end of the 50 ms (MotionServer.c Ros_MotionServer_WaitForSimpleMsg
                        ~415-418: Ros_Sleep(50) then Ros_MotionServer_StopConnection;
                        Ros_MotionServer_StartNewConnection ~103-110: no free slot and
                        HasDataInQueue, mpClose(sd); ~111-116: else StopConnection(0)) [1.1]; the
                        ended connection's increment tasks live until StopConnection at the end of
                        the hold: they feed the arm 12-13 more 4 ms entries of the queue and go on
                        decomposing a pending point; status rest= counts them
  reconnect replay      a new motion connection starts the increment tasks again and plays what is
                        left in the queue, with no point sent (MotionServer.c
                        Ros_MotionServer_StartNewConnection, Ros_MotionServer_IncMoveLoopStart: runs
                        while IsMotionReady && HasDataInQueue) [1.1]; a client must send STOP_MOTION
                        first on every connection
  STOP_MOTION           empties every queue and drops the pending point; trajectory mode stays
                        (MotionServer.c Ros_MotionServer_StopMotion) [4.6]
  STOP_TRAJ_MODE        FAILURE (2) while the queue holds data; else STOP_MOTION and OT#890, INIT_ROS
                        ends (MotionServer.c Ros_MotionServer_StopTrajMode) [3.1]; DISCONNECT: the
                        same, then the socket closes without a reply (Ros_MotionServer_MotionCtrlProcess)
  START_TRAJ_MODE time  servo on, INIT_ROS started, motion-ready polled (MotionServer.c
                        Ros_MotionServer_StartTrajMode ~893-1058), the motion port's one handler busy
                        meanwhile: servos off: on after half of --enable-delay-s (default 1.5 s,
                        `enable-delay`; subcode 5006 before, ~989), INIT_ROS started at its end (5008
                        before, mpStartJob ~1034), then 5009 until OT#889 rises (the poll ~1042);
                        already ready: SUCCESS at once (~915). MotionServer.h MOTION_START_TIMEOUT
                        5000 ms, MOTION_START_CHECK_PERIOD 50 ms: four 5 s waits in the source (alarm
                        reset ~951, energy saving off ~2133, servo on ~989, motion-ready ~1042) [3.1, 6]
  OT#889 pulse          INIT_ROS.JBI: OT#890 off, OT#889 off, TIMER 0.05 s, OT#889 on, WAIT OT#890; it
                        leaves OT#889 on at its end. bRobotJobReady follows OT#889's edges (Controller.c
                        Ros_Controller_StatusUpdate ~756-766; a falling edge empties the queue), so a
                        re-enable (START_TRAJ_MODE after STOP_TRAJ_MODE, an E-stop, ...) answers
                        SUCCESS as the job starts, and --init-ros-pulse-delay-s later (default 0.02 s;
                        `off`: no pulse) motion is not ready for 50 ms (5009, CHECK_MOTION_READY
                        FALSE) and the queue is emptied. The first enable after power-up (OT#889 off,
                        Controller.c ~111) answers after the pulse instead
  5008                  INIT_ROS job missing (`init-ros missing`): START_TRAJ_MODE switches the servos
                        on, mpStartJob fails, NOT_READY 5008 NOT_STARTED right after the servo on,
                        without the motion-ready wait (MotionServer.c ~1035-1039 goto updateStatus;
                        Controller.c Ros_Controller_GetNotReadySubcode) [3.4]
  stop conditions       an alarm, an error, E-stop, HOLD, servo off, leaving PLAY or REMOTE empty the
                        queue and end INIT_ROS, connected or not (Controller.c
                        Ros_Controller_StatusUpdate: ClearQ_All when REMOTE, operating or OT#889
                        drops) [4.6]
  pulled cable          no FIN: MotoROS notices nothing for about two hours (SO_KEEPALIVE; comment in
                        Ros_MotionServer_StartNewConnection) and plays its queue to the end; `cable
                        pull` stops every read, write and accept (control port excepted), nothing is
                        closed; `cable plug` resumes on the same sockets [1.1]
  comm_type 3           a request with comm_type 3 is processed but not answered (MotionServer.c
                        Ros_MotionServer_WaitForSimpleMsg) [1.4]
  framing               one recv, one message: sized by msg_type (length ignored); fewer bytes -> INVALID
                        3001 at once and dropped, nothing waits for the rest (a frame split over two
                        writes with a pause: 3001 for the head, its tail judged on its own bytes);
                        an unknown type -> 3003; the connection stays open; bytes past a whole message
                        start the next one; the I/O port the same (MotionServer.c
                        Ros_MotionServer_WaitForSimpleMsg ~328-404,
                        Ros_MotionServer_GetExpectedByteSizeForMessageType ~250-311; IoServer.c
                        Ros_IoServer_WaitForSimpleMsg ~237-311) [1.2]
  state port            never read; every 25 ms a JOINT_FEEDBACK per control group (groupNo = the
                        group's index), a JOINT_FEEDBACK_EX (2017: groups_number, 4 blocks, each a
                        copy of that group's JOINT_FEEDBACK, the rest zero) only with 2 or more
                        groups, then ROBOT_STATUS; each its own send (StateServer.c
                        Ros_StateServer_SendState ~132-175, ~167 numGroup < 2: no 2017;
                        SimpleMessage.c Ros_SimpleMsg_JointFeedbackEx_Build ~109) [4.8, 2.7]
  control groups        one (the arm, group 0); --external-axis M adds group 1, an external axis
                        (one linear axis, a track's carriage) standing at M metres: its
                        JOINT_FEEDBACK has valid_fields 6, pos[0] = M, speed 0. A group is valid
                        when 0 <= groupNo < numGroup (Controller.c Ros_Controller_IsValidGroupNo
                        ~261): JOINT_TRAJ_PT_FULL / 2016 for any other group -> INVALID 3004
                        (MotionServer.c ~1114-1121, ~536-549), CHECK_QUEUE_CNT -> FAILURE -1 (~640,
                        Ros_MotionServer_GetQueueCnt ~1610-1617), SELECT_TOOL -> INVALID 3004 (~2221).
                        Not modelled: the external axis never moves; its CHECK_QUEUE_CNT is 0 and
                        its SELECT_TOOL succeeds, but a trajectory point for group 1 is answered
                        INVALID 3004 too (MotoROS would queue it)
  queue entries         each segment is cut into 4 ms entries from the leftover of the last one, the
                        entry that reaches the segment's end being the end point (a partial entry
                        unless it falls on the tick): a 25 ms point is 7 entries, a 10 ms one 3, a
                        4 ms one 1 (2 off the tick grid), a 1e-4 s one 0 or 1 (whole ms); the queue
                        holds 200 entries (Q_SIZE), so 0.714 s of 25 ms points; BUSY, CHECK_QUEUE_CNT
                        and the queue kept on a close count entries; a partial entry plays in one
                        tick with the next one queued in time, alone when nothing follows; a point
                        is picked up on the tick after it arrives, and on an empty queue its first
                        entry is fed on the tick after that (MotionServer.c
                        Ros_MotionServer_JointTrajDataToIncQueue ~1436-1485,
                        Ros_MotionServer_AddToIncQueueProcess ~1340-1362,
                        Ros_MotionServer_AddPulseIncPointToQ ~1513-1530,
                        Ros_MotionServer_IncMoveLoopStart ~1758-1815; CtrlGroup.h Q_SIZE) [4.3, 4.4]
  dynamics              the queue feeds the interpolation tick directly: each 4 ms entry goes to
                        mpExRcsIncrementMove on the next tick (MotionServer.c
                        Ros_MotionServer_IncMoveLoopStart); after it, on the controller's side, the
                        dead time (--latency-s, default 0.13 s), the first-order servo lag
                        (--servo-lag-s, 0.02 s) and the braking limit (--brake-accel-rad-s2, 20
                        rad/s2; the URDF has no accelerations): 0.15 s from command to motion, the
                        low end of motoman issues #219, #252. STOP_MOTION, a close, a stop condition
                        or a halt only empty MotoROS' queue (Ros_MotionServer_StopMotion,
                        Ros_MotionServer_StopConnection): what was fed plays out, and the arm comes
                        to rest at the last increment (status rest=, stop_rest=)
  refused increment     an increment past a joint limit, or over the axis' speed in one 4 ms period,
                        is refused (mpExRcsIncrementMove fails), never clamped: bMpIncMoveError is
                        set, StopMotion empties the queue, motion_possible 0 (drives stay on), and
                        every point gets NOT_READY 5012 until START_TRAJ_MODE, which resets it and
                        answers SUCCESS at once while INIT_ROS still waits (MotionServer.c
                        Ros_MotionServer_IncMoveLoopStart, Ros_MotionServer_StartTrajMode;
                        Controller.c Ros_Controller_IsMotionReady,
                        Ros_Controller_GetNotReadySubcode) [3.4]; `reject-increment` refuses the next
                        one, whatever it is
  energy saving         `energy-saving on|off` or --energy-saving-s S of idle servos (default off):
                        drives_powered 0 while motion_possible stays 1 (Controller.c
                        Ros_Controller_IsServoOn ~504: servo on AND NOT eco mode;
                        Ros_Controller_IsMotionReady ~520 ignores the servos), so CHECK_MOTION_READY
                        and START_TRAJ_MODE answer SUCCESS at once; a trajectory's sequence 0 runs
                        STOP_TRAJ_MODE + START_TRAJ_MODE inside the point handler and its reply comes
                        after --energy-saving-wake-s (default 1.5 s), the motion port busy and
                        motion_possible 0 (5009) meanwhile (MotionServer.c ~1146, ~570,
                        Ros_MotionServer_EnsureEcoModeIsDisabled ~2226-2243); START_SERVOS,
                        STOP_SERVOS or a START_TRAJ_MODE from servo off end it (~786, ~976)
  I/O port              READ/WRITE_SINGLE_IO (2003/2005), READ/WRITE_GROUP_IO (2007/2009: the 8 bits
                        from address x 10), READ/WRITE_MREGISTER (2012/2013, replies with the same
                        ids; register n < 1000000 is 1000000 + n); YRC1000micro read and write ranges,
                        bit and group addresses ending in 8 or 9 refused (a group's after x 10), values
                        <= 1 / 255 / 0xFFFF; result 1001 read address, 1002 write address (checked
                        first), 1003 value, 1004 / 1005 a failed mpReadIO / mpWriteIO (`io-api-error
                        on`); reply_code 1 on 0, else 2 (IoServer.c, IoServer.h) [2.10]; group I/O
                        is served on the motion port too
  SELECT_TOOL           2018 on the motion port: SUCCESS for a valid group (0; 1 too with
                        --external-axis) and tool 0..63, the
                        tool kept per group (status tool=); INVALID 3004 a bad group, then 3017 a bad
                        tool (MotionServer.c Ros_MotionServer_SetSelectedTool) [2.8]
  not modelled          SO_KEEPALIVE is not set; an E-stop or alarm cutting the servo power plays
                        out the dead time like any stop (no mechanical brake)

CONTROL PORT (text, one command a line, one `ok ...`/`error ...` reply line; --control-port):
  estop on|off, alarm <int32>, hold on|off, remote on|off, play on|off, servo on|off
  stale <s>             no state for s seconds (0 < s <= 3600)
  offset <rad>          joint 1's feedback off the commanded position (3011 for a start taken from it)
  drop                  close every motion, state and I/O connection now (a close with FIN)
  enable-delay <s>      START_TRAJ_MODE takes s seconds (0..60)
  energy-saving on|off  energy saving now (with the servos on) / off (see above)
  init-ros missing|present
  cable pull|plug       a pulled cable without FIN (see above)
  reply bad-header|none|normal
                        each motion reply from now on: comm_type 3 with reply_code 0 (not SUCCESS) /
                        not sent at all (the request is still processed) / normal
  accept-close on|off   the motion and state ports accept each connection and close it at once
  wire-status <field> <int32> | wire-status clear
                        send that raw value for a ROBOT_STATUS field (drives_powered, e_stopped,
                        error_code, in_error, in_motion, mode, motion_possible), e.g. 7 or -1
  reject-increment      the next increment fed is refused (5012 until START_TRAJ_MODE)
  io-api-error on|off   the controller's I/O calls fail: an accepted read answers 1004, a write 1005
  status                one line: servo, estop, hold, remote, play, alarm, ready, subcode, traj_mode,
                        in_motion, queue (increments), motion_connected, starting, enable_delay,
                        init_ros, cable, reply, accept_close, wire_status, q=[6 rad], rest=[6 rad]
                        (where the arm comes to rest if no further increment is fed), stops (how
                        often the queue was emptied), stop_at=[6 rad] and stop_rest=[6 rad] (the
                        last time: where the arm was, where that stop brings it to rest),
                        energy_saving (on/off), io_api_error (on/off), tool (group 0's selected tool)
  help";

/// The emulated YRC1000micro (MotoROS 1.9 simple_message on TCP).
#[derive(Parser, Debug)]
#[command(
    name = "motoros_sim",
    version,
    override_usage = "motoros_sim [--address A] [--motion-port P] [--state-port P] [--io-port P] [--control-port P] \
[--servo-on] [--enable-delay-s S] [--init-ros-pulse-delay-s S|off] [--energy-saving-s S] [--energy-saving-wake-s S] [--latency-s S] [--servo-lag-s S] [--brake-accel-rad-s2 A] [--position-noise-rad X] \
[--initial-positions a,b,c,d,e,f] [--external-axis M] [--urdf FILE]",
    after_help = LINK_BEHAVIOURS
)]
struct Args {
    /// Address every port binds (0.0.0.0: reachable from other hosts).
    #[arg(long, default_value = "127.0.0.1")]
    address: String,
    /// Motion port (MotoROS 50240).
    #[arg(long, default_value_t = port::MOTION)]
    motion_port: u16,
    /// State port (MotoROS 50241).
    #[arg(long, default_value_t = port::STATE)]
    state_port: u16,
    /// I/O port (MotoROS 50242).
    #[arg(long, default_value_t = port::IO)]
    io_port: u16,
    /// Fault-injection control port (ours; send `help`).
    #[arg(long, default_value_t = CONTROL_PORT)]
    control_port: u16,
    /// Start with the servos on (a real controller starts with them off).
    #[arg(long)]
    servo_on: bool,
    /// How long START_TRAJ_MODE takes (s, 0..60; also `enable-delay` on the control port).
    #[arg(long, value_name = "S", default_value_t = CONTROLLER_START_TRAJ_MODE_S, allow_negative_numbers = true)]
    enable_delay_s: f64,
    /// Energy saving after this much idle time with the servos on (s, > 0; default: off, only
    /// `energy-saving on` on the control port).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    energy_saving_s: Option<f64>,
    /// From INIT_ROS' start to its OT#889 pulse (s, 0..60; `off`: no pulse, OT#889 on as the
    /// job starts). The pulse itself lasts the job's TIMER, 0.05 s.
    #[arg(long, value_name = "S|off", default_value_t = CONTROLLER_INIT_ROS_PULSE_DELAY_S.to_string())]
    init_ros_pulse_delay_s: String,
    /// What a trajectory's first point takes when it finds energy saving on (s, 0..60).
    #[arg(long, value_name = "S", default_value_t = CONTROLLER_ENERGY_SAVING_WAKE_S, allow_negative_numbers = true)]
    energy_saving_wake_s: f64,
    /// Dead time from an increment leaving MotoROS' queue to the axes acting on it (s; default
    /// 0.13, with the servo lag 0.15 s from command to motion). Nothing cancels it.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    latency_s: Option<f64>,
    /// Time constant of the servo lag (s); 0: none.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    servo_lag_s: Option<f64>,
    /// Braking (and acceleration) limit of every axis (rad/s², default 20).
    #[arg(long, value_name = "A", allow_negative_numbers = true)]
    brake_accel_rad_s2: Option<f64>,
    /// Standard deviation of the position noise in the feedback (rad).
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    position_noise_rad: Option<f64>,
    /// Initial joint positions, six comma-separated values (rad; default: the paper's start pose).
    #[arg(long, value_name = "a,b,c,d,e,f", value_delimiter = ',', allow_hyphen_values = true)]
    initial_positions: Option<Vec<f64>>,
    /// Joint 1's published feedback this far off the commanded position (rad): an encoder
    /// offset, so a start point taken from the feedback gets INVALID 3011 (also `offset` on the
    /// control port).
    #[arg(long, value_name = "RAD", allow_negative_numbers = true)]
    feedback_offset_rad: Option<f64>,
    /// A second control group (group 1): an external axis, one linear axis standing at M
    /// metres (finite), reported in its own JOINT_FEEDBACK and in a JOINT_FEEDBACK_EX each
    /// state cycle (default: the arm's group only).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    external_axis: Option<f64>,
    /// URDF of the arm (default: the bundled MotoMINI), chain base -> tool0.
    #[arg(long, value_name = "FILE")]
    urdf: Option<String>,
}

/// A usage error: message and exit code 2.
fn usage_error(msg: &str) -> ExitCode {
    eprintln!("motoros_sim: error: {msg}");
    eprintln!("Try 'motoros_sim --help' for more information.");
    ExitCode::from(2)
}

/// The command line, roslaunch's `__name:=`, `__log:=` and remappings `a:=b` dropped (they are
/// not ours); `--help` / `--version` print and exit 0, errors exit 2.
fn parse_args() -> Args {
    let argv = std::env::args_os().filter(|a| !a.to_string_lossy().contains(":="));
    match Args::try_parse_from(argv) {
        Ok(a) => a,
        Err(e) => e.exit(),
    }
}

/// The arm's chain: `--urdf`'s, else the bundled MotoMINI.
fn chain_of(args: &Args) -> Result<Chain, String> {
    match &args.urdf {
        Some(path) => Chain::from_urdf_file(path, "base", "tool0").map_err(|e| format!("--urdf {path}: {e}")),
        None => Chain::motomini().map_err(|e| format!("the bundled MotoMINI URDF: {e}")),
    }
}

/// The MotoMINI's firmware settings with the command line's plant and START_TRAJ_MODE time.
fn firmware_config(args: &Args, chain: &Chain) -> FirmwareConfig {
    let mut config = FirmwareConfig::motomini(chain);
    config.plant.transport_latency_s = args.latency_s.unwrap_or(CONTROLLER_DEAD_TIME_S);
    if let Some(a) = args.brake_accel_rad_s2 {
        config.plant.brake_accel_rad_s2 = a;
    }
    if let Some(s) = args.servo_lag_s {
        config.plant.servo_time_constant_s = s;
    }
    if let Some(x) = args.position_noise_rad {
        config.plant.position_noise_rad = x;
    }
    config.start_traj_mode_s = args.enable_delay_s;
    config.energy_saving_s = args.energy_saving_s;
    config.energy_saving_wake_s = args.energy_saving_wake_s;
    if let Some(m) = args.external_axis {
        config.control_groups = 2;
        config.external_axis_m = m;
    }
    config
}

/// `--init-ros-pulse-delay-s`: seconds, or `off` (None); Err names the option and the value.
fn init_ros_pulse_delay_s(arg: &str) -> Result<Option<f64>, String> {
    if arg.eq_ignore_ascii_case("off") {
        return Ok(None);
    }
    match arg.parse::<f64>() {
        Ok(d) if d.is_finite() && (0.0..=MAX_START_TRAJ_MODE_S).contains(&d) => Ok(Some(d)),
        _ => Err(format!("--init-ros-pulse-delay-s: '{arg}' must be seconds in [0, {MAX_START_TRAJ_MODE_S}] or off")),
    }
}

/// The emulated firmware as the command line sets it up (servos, feedback offset) and its wall
/// clock; the usage error's message when an argument is refused.
fn firmware(args: &Args) -> Result<(Firmware, Clock), String> {
    let chain = chain_of(args)?;
    let mut config = firmware_config(args, &chain);
    config.init_ros_pulse_delay_s = init_ros_pulse_delay_s(&args.init_ros_pulse_delay_s)?;
    let q0 = match &args.initial_positions {
        None => JointVector::from_row_slice(&PAPER_START_Q_RAD),
        Some(v) if v.len() == DOF && v.iter().all(|x| x.is_finite()) => JointVector::from_row_slice(v),
        Some(v) => return Err(format!("--initial-positions: {DOF} finite numbers expected, got {v:?}")),
    };
    let clock = Clock::wall();
    let mut fw = match Firmware::new(config, q0, clock.now_s()) {
        Ok(fw) => fw,
        Err(e @ FirmwareError::Config(FirmwareConfigError::StartTrajMode(_))) => {
            return Err(format!("--enable-delay-s: {e}"))
        }
        Err(e @ FirmwareError::Config(FirmwareConfigError::EnergySaving { .. })) => {
            return Err(format!("--energy-saving-s: {e}"))
        }
        Err(e @ FirmwareError::Config(FirmwareConfigError::EnergySavingWake { .. })) => {
            return Err(format!("--energy-saving-wake-s: {e}"))
        }
        Err(e @ FirmwareError::Config(FirmwareConfigError::ExternalAxis { .. })) => {
            return Err(format!("--external-axis: {e}"))
        }
        Err(e) => return Err(format!("invalid simulation settings: {e}")),
    };
    if args.servo_on {
        fw.set_servo_power(clock.now_s(), true);
    }
    if let Some(x) = args.feedback_offset_rad {
        if let Err(e) = fw.set_feedback_offset(JointVector::new(x, 0.0, 0.0, 0.0, 0.0, 0.0)) {
            return Err(format!("--feedback-offset-rad: {e}"));
        }
    }
    Ok((fw, clock))
}

/// The server's ports from the command line.
fn server_config(args: &Args) -> ServerConfig {
    ServerConfig {
        address: args.address.clone(),
        motion_port: args.motion_port,
        state_port: args.state_port,
        io_port: args.io_port,
        control_port: Some(args.control_port),
        ..ServerConfig::default()
    }
}

/// Serves until SIGINT / SIGTERM, then stops the server (exit 0); 1 when the signals cannot
/// be handled.
fn serve_until_signal(args: &Args, server: Server) -> ExitCode {
    let (tx, rx) = mpsc::channel::<()>();
    if let Err(e) = ctrlc::set_handler(move || {
        let _ = tx.send(());
    }) {
        eprintln!("motoros_sim: error: cannot handle SIGINT/SIGTERM: {e}");
        return ExitCode::from(1);
    }
    let control = server.control_addr().map(|a| format!(", control {a}")).unwrap_or_default();
    let groups = match args.external_axis {
        Some(m) => format!("2 control groups (the arm, an external axis at {m} m)"),
        None => "1 control group".to_string(),
    };
    println!(
        "motoros_sim: emulated YRC1000micro (MotoROS 1.9.12) listening: motion {}, state {}, I/O {}{control}; servos {}; START_TRAJ_MODE takes {} s; {groups}",
        server.motion_addr(),
        server.state_addr(),
        server.io_addr(),
        if args.servo_on { "on" } else { "off" },
        args.enable_delay_s,
    );
    // Blocks until a signal; a dropped sender (cannot happen while the handler lives) ends too.
    let _ = rx.recv();
    println!("motoros_sim: stopping");
    server.shutdown();
    ExitCode::SUCCESS
}

fn main() -> ExitCode {
    let args = parse_args();
    let (fw, clock) = match firmware(&args) {
        Ok((fw, clock)) => (Arc::new(Mutex::new(fw)), clock),
        Err(e) => return usage_error(&e),
    };
    let events = Arc::new(|line: &str| println!("motoros_sim: {line}"));
    let server = match Server::start_with_events(fw, clock, &server_config(&args), events) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("motoros_sim: error: {e}");
            return ExitCode::from(1);
        }
    };
    serve_until_signal(&args, server)
}
