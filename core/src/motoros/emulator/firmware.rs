//! # MotoROS 1.9.12 on a single-group YRC1000micro, controller side, sans-IO
//!
//! What the controller does with each simple_message it receives on the motion port (50240) and
//! the I/O port (50242), and what it pushes on the state port (50241), over the simulated arm
//! ([`Plant`]). Rules and numbers are those of the fact sheet
//! `/work/shared/motoros-simple-message.md` (cited as "§n"). No sockets, no threads, no clock:
//! every call takes the time `now_s` (s, non-decreasing; an earlier or non-finite time counts as
//! the last one) and first advances the plant to it. Every wire input is untrusted: no input
//! panics.
//!
//! ## Model
//! - Controller status (§3.4, §5): servo power, E-stop, HOLD, REMOTE, PLAY, alarm (with its
//!   code), error, and the INIT_ROS job. `init_ros` true means INIT_ROS runs and waits at its WAIT
//!   with OT#889 on, which is what motion-ready needs (§3.1). Whatever stops a job on a Yaskawa
//!   controller (E-stop, alarm, error, HOLD, servo off, leaving PLAY) also ends INIT_ROS here, so
//!   `START_TRAJ_MODE` is needed again. Leaving REMOTE ends it too (an inference: motion-ready
//!   needs REMOTE, and the queues are emptied, §4.6).
//! - The 200-increment queue (§4.3, §4.4) is the plant's queued motion: `queue_increments *
//!   interpolation_period_s` seconds ([`Plant::queued_motion_s`]). An accepted point k > 0 becomes a
//!   plant segment at once (from point k-1, lasting t_k - t_(k-1), starting no earlier than
//!   now + `transport_latency_s`) and stays "pending" (the next point gets BUSY) until the queue
//!   holds at most its capacity, i.e. until MotoROS would have put the point's last increment
//!   into the queue (`Ros_MotionServer_AddPulseIncPointToQ` blocks while the queue is full).
//!   The up-to-one-period delay before the background task picks a point up is not modelled.
//! - `STOP_MOTION`, alarms etc. stop the plant at once ([`Plant::stop`]): MotoROS makes no ramp
//!   (§4.6); the servo lag brings the axes to rest at the held command.
//! - The motion connection (§1.1, `Ros_MotionServer_StartNewConnection` /
//!   `Ros_MotionServer_StopConnection` in MotionServer.c): increments are fed to the arm only
//!   while a motion connection exists (the IncMove and AddToIncQueue tasks live with it). Closing
//!   it deletes those tasks and sets `hasDataToProcess = FALSE`: the rest of a pending point that
//!   was not yet decomposed is lost, but the increment queue (at most 200 increments, 0.8 s) is
//!   kept, and so are trajectory mode, INIT_ROS and `motion_possible` (no `ClearQ` call). The arm
//!   holds ([`Plant::set_feeding`]). The next connection plays what is left in the queue, unless
//!   STOP_MOTION, START_TRAJ_MODE or a stop condition of §4.6 empties it first.
//! - START_TRAJ_MODE takes [`FirmwareConfig::start_traj_mode_s`] (servo on, INIT_ROS start, the
//!   wait for motion-ready; §3.1): [`MotionOutcome::Deferred`] until then, the reply from
//!   [`Firmware::motion_deferred`]. With the INIT_ROS job missing ([`Firmware::set_init_ros_job`])
//!   it ends in NOT_READY 5008.
//! - Fault injection beyond MotoROS (for a client's tests): hostile replies ([`ReplyMode`]) and
//!   raw ROBOT_STATUS fields on the wire ([`Firmware::set_wire_status`]).

use std::collections::HashMap;

use crate::kinematics::{Chain, JointLimit, JointVector, DOF};

use super::plant::{Plant, PlantConfig, PlantConfigError};
use crate::motoros::wire::simple_message::{
    invalid, io_address, io_result, msg_type, not_ready, valid_fields, Body, CommType, Command, JointFeedback,
    JointTrajPtFull, Message, MotionCtrl, MotionReply, ReadSingleIoReply, ReplyCode, ResultCode, RobotStatus,
    WriteSingleIoReply, HEADER_LEN, MAX_FRAME_LEN, MAX_TOOL_NO, MAX_TRAJECTORY_TIME_S, PREFIX_LEN, WIRE_JOINTS,
};

/// Pulses of position error the firmware tolerates between a trajectory's first point and the
/// commanded position, per axis (else INVALID 3011; §3.5, `START_MAX_PULSE_DEVIATION`).
pub const FIRMWARE_START_TOLERANCE_PULSES: f64 = 30.0;
/// Assumed encoder resolution used to turn pulses into radians: 2^17 pulses per motor turn.
pub const ASSUMED_PULSES_PER_MOTOR_REV: f64 = 131_072.0;
/// Assumed motor top speed used to estimate each axis' gear ratio (rad/s): 6000 rpm.
pub const ASSUMED_MOTOR_MAX_SPEED_RAD_S: f64 = 6000.0 * std::f64::consts::TAU / 60.0;

/// The firmware's 30-pulse start tolerance in radians, per axis. Yaskawa does not publish the
/// MotoMINI's pulse ratios, so they are estimated: gear ratio = motor top speed (6000 rpm) /
/// axis max speed (URDF), 2^17 pulses per motor turn. This gives 1.3e-5 rad (S, L), 1.7e-5 (U),
/// 2.4e-5 (R, B, T): the high-resolution end of what the controller can be, so a start point
/// the mock accepts is one the controller accepts. Override with `~stream_start_tolerance_rad`
/// when the controller's pulse ratios are known.
pub fn firmware_start_tolerance_rad(limits: &[JointLimit; DOF]) -> JointVector {
    JointVector::from_fn(|j, _| {
        let gear_ratio = ASSUMED_MOTOR_MAX_SPEED_RAD_S / limits[j].velocity_rad_s;
        FIRMWARE_START_TOLERANCE_PULSES * std::f64::consts::TAU / (ASSUMED_PULSES_PER_MOTOR_REV * gear_ratio)
    })
}

/// Entries of the per-group increment queue (§4.4, `Q_SIZE`).
pub const QUEUE_INCREMENTS: usize = 200;
/// What START_TRAJ_MODE takes on a real controller from a servo-off start (s): "about 1-2 s"
/// (§6; servo on, INIT_ROS started, motion-ready polled every 50 ms). The emulator's default
/// (`motoros_sim --enable-delay-s`); the in-process default is 0 ([`FirmwareConfig::motomini`]).
pub const CONTROLLER_START_TRAJ_MODE_S: f64 = 1.5;
/// The longest START_TRAJ_MODE time accepted (s). MotoROS' own worst case is three 5 s waits
/// (eco mode, servo on, motion-ready; `MOTION_START_TIMEOUT` in MotionServer.h) plus the alarm
/// reset's; 60 s leaves room to test a client's timeout well past it.
pub const MAX_START_TRAJ_MODE_S: f64 = 60.0;

/// What the motion port does with each reply (fault injection for a client's tests; MotoROS
/// itself always answers [`ReplyMode::Normal`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplyMode {
    Normal,
    /// The reply is sent with a bad header: comm_type 3 (SERVICE_REPLY) with reply_code 0,
    /// which is not SUCCESS (§1.4); the body is the normal one.
    BadHeader,
    /// No reply is sent (the request is still processed).
    Withheld,
}

impl ReplyMode {
    /// The control port's word: `normal`, `bad-header`, `none`.
    pub fn name(self) -> &'static str {
        match self {
            ReplyMode::Normal => "normal",
            ReplyMode::BadHeader => "bad-header",
            ReplyMode::Withheld => "none",
        }
    }

    pub fn parse(word: &str) -> Option<ReplyMode> {
        [ReplyMode::Normal, ReplyMode::BadHeader, ReplyMode::Withheld].into_iter().find(|m| m.name() == word)
    }
}

/// A ROBOT_STATUS field (§5), in wire order, for [`Firmware::set_wire_status`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StatusField {
    DrivesPowered,
    EStopped,
    ErrorCode,
    InError,
    InMotion,
    Mode,
    MotionPossible,
}

impl StatusField {
    pub const ALL: [StatusField; 7] = [
        StatusField::DrivesPowered,
        StatusField::EStopped,
        StatusField::ErrorCode,
        StatusField::InError,
        StatusField::InMotion,
        StatusField::Mode,
        StatusField::MotionPossible,
    ];

    /// The field's name in industrial_msgs/RobotStatus (and on the control port).
    pub fn name(self) -> &'static str {
        match self {
            StatusField::DrivesPowered => "drives_powered",
            StatusField::EStopped => "e_stopped",
            StatusField::ErrorCode => "error_code",
            StatusField::InError => "in_error",
            StatusField::InMotion => "in_motion",
            StatusField::Mode => "mode",
            StatusField::MotionPossible => "motion_possible",
        }
    }

    pub fn parse(name: &str) -> Option<StatusField> {
        StatusField::ALL.into_iter().find(|f| f.name() == name)
    }

    fn slot(self, s: &mut RobotStatus) -> &mut i32 {
        match self {
            StatusField::DrivesPowered => &mut s.drives_powered,
            StatusField::EStopped => &mut s.e_stopped,
            StatusField::ErrorCode => &mut s.error_code,
            StatusField::InError => &mut s.in_error,
            StatusField::InMotion => &mut s.in_motion,
            StatusField::Mode => &mut s.mode,
            StatusField::MotionPossible => &mut s.motion_possible,
        }
    }
}

/// The firmware's parameters; [`FirmwareConfig::motomini`] gives the defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct FirmwareConfig {
    /// URDF joint limits (the plant clamps positions and speeds to them).
    pub limits: [JointLimit; DOF],
    /// Axis maximum speed (rad/s) for INVALID 3013 (§4.2). The controller derives it from its
    /// parameters; default: the URDF velocity limits. Compared strictly (`|v| > max`).
    pub max_speed_rad_s: JointVector,
    /// The 30 pulses of §3.5 in rad, per axis: the first point's tolerance (3011) and the
    /// feedback-vs-command threshold of `in_motion` (§5).
    pub start_tolerance_rad: JointVector,
    /// Entries of the increment queue (§4.4): 200.
    pub queue_increments: usize,
    /// What START_TRAJ_MODE takes from a not-ready start to its reply (s, 0..=60): the servo on,
    /// the INIT_ROS start and the wait for motion-ready (§3.1). 0: at once.
    pub start_traj_mode_s: f64,
    pub plant: PlantConfig,
}

impl FirmwareConfig {
    /// A MotoMINI from `chain` (URDF limits), MotoROS' own numbers, the default plant, and an
    /// instant START_TRAJ_MODE (`start_traj_mode_s` 0).
    pub fn motomini(chain: &Chain) -> FirmwareConfig {
        let limits = chain.limits().clone();
        FirmwareConfig {
            max_speed_rad_s: JointVector::from_fn(|j, _| limits[j].velocity_rad_s),
            start_tolerance_rad: firmware_start_tolerance_rad(&limits),
            limits,
            queue_increments: QUEUE_INCREMENTS,
            // In-process users (the mock node, unit tests) keep their timing; motoros_sim
            // sets CONTROLLER_START_TRAJ_MODE_S.
            start_traj_mode_s: 0.0,
            plant: PlantConfig::default(),
        }
    }

    /// Checks every field; Err names the field.
    pub fn validate(&self) -> Result<(), FirmwareConfigError> {
        self.plant.validate()?;
        for (joint, l) in self.limits.iter().enumerate() {
            if !(l.lower_rad.is_finite() && l.upper_rad.is_finite() && l.lower_rad < l.upper_rad) {
                return Err(FirmwareConfigError::LimitRange { joint, lower_rad: l.lower_rad, upper_rad: l.upper_rad });
            }
            if !(l.velocity_rad_s.is_finite() && l.velocity_rad_s > 0.0) {
                return Err(FirmwareConfigError::LimitVelocity { joint, velocity_rad_s: l.velocity_rad_s });
            }
        }
        if self.max_speed_rad_s.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(FirmwareConfigError::MaxSpeed { max_speed_rad_s: joint_array(&self.max_speed_rad_s) });
        }
        if self.start_tolerance_rad.iter().any(|t| !(t.is_finite() && *t > 0.0 && *t < 0.1)) {
            return Err(FirmwareConfigError::StartTolerance {
                start_tolerance_rad: joint_array(&self.start_tolerance_rad),
            });
        }
        if !(1..=MAX_QUEUE_INCREMENTS).contains(&self.queue_increments) {
            return Err(FirmwareConfigError::QueueIncrements { queue_increments: self.queue_increments });
        }
        check_start_traj_mode_s(self.start_traj_mode_s)?;
        Ok(())
    }

    /// Seconds of motion the increment queue holds.
    pub fn queue_capacity_s(&self) -> f64 {
        self.queue_increments as f64 * self.plant.interpolation_period_s
    }
}

fn check_start_traj_mode_s(s: f64) -> Result<(), StartTrajModeError> {
    if s.is_finite() && (0.0..=MAX_START_TRAJ_MODE_S).contains(&s) {
        Ok(())
    } else {
        Err(StartTrajModeError { start_traj_mode_s: s })
    }
}

/// The largest `queue_increments` accepted.
const MAX_QUEUE_INCREMENTS: usize = 1_000_000;

/// A vector's values in joint order (for error values: Debug prints them as a list).
fn joint_array(v: &JointVector) -> [f64; DOF] {
    std::array::from_fn(|j| v[j])
}

/// A START_TRAJ_MODE time (s) outside [0, [`MAX_START_TRAJ_MODE_S`]].
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("start_traj_mode_s = {start_traj_mode_s} must be seconds in [0, {max}]", max = MAX_START_TRAJ_MODE_S)]
pub struct StartTrajModeError {
    pub start_traj_mode_s: f64,
}

/// A [`FirmwareConfig`] field [`FirmwareConfig::validate`] refuses; the message names the
/// field (`joint`: chain index, as `limits[j]`).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum FirmwareConfigError {
    #[error(transparent)]
    Plant(#[from] PlantConfigError),
    #[error("limits[{joint}]: [{lower_rad}, {upper_rad}] rad is not a range")]
    LimitRange { joint: usize, lower_rad: f64, upper_rad: f64 },
    #[error("limits[{joint}].velocity_rad_s = {velocity_rad_s} must be positive")]
    LimitVelocity { joint: usize, velocity_rad_s: f64 },
    #[error("max_speed_rad_s {max_speed_rad_s:?}: each must be a positive number")]
    MaxSpeed { max_speed_rad_s: [f64; DOF] },
    #[error("start_tolerance_rad {start_tolerance_rad:?}: each must be in (0, 0.1) rad")]
    StartTolerance { start_tolerance_rad: [f64; DOF] },
    #[error("queue_increments = {queue_increments} must be in 1..={max}", max = MAX_QUEUE_INCREMENTS)]
    QueueIncrements { queue_increments: usize },
    #[error(transparent)]
    StartTrajMode(#[from] StartTrajModeError),
}

/// What [`Firmware::new`] refuses: the configuration, or the start time or position
/// (`joint`: chain index, as `q0[j]`).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum FirmwareError {
    #[error(transparent)]
    Config(#[from] FirmwareConfigError),
    #[error("t0_s = {t0_s} must be finite")]
    StartTime { t0_s: f64 },
    #[error("q0[{joint}] = {q_rad} rad is outside [{lower_rad}, {upper_rad}]")]
    StartPosition { joint: usize, q_rad: f64, lower_rad: f64, upper_rad: f64 },
}

/// A feedback offset [`Firmware::set_feedback_offset`] refuses (rad, joint order).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("feedback offset {offset_rad:?}: each must be finite and below 0.1 rad")]
pub struct FeedbackOffsetError {
    pub offset_rad: [f64; DOF],
}

/// What the motion port does with one received message.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MotionOutcome {
    /// Send this frame back.
    Reply(Message),
    /// Send nothing: the message had comm_type 3 (SERVICE_REPLY; §1.4). It was processed.
    NoReply,
    /// Close the motion connection without a reply: DISCONNECT succeeded (§3.1), or a type
    /// MotoROS knows the size of but cannot process (13, 15, 2002, 2017; §1.1). The firmware has
    /// already done what closing the last motion connection does ([`Firmware::motion_connection_closed`]).
    Close,
    /// The command takes time (START_TRAJ_MODE, §3.1): the motion port's one handler is busy
    /// until `ready_at_s` (firmware time); then [`Firmware::motion_deferred`] gives the outcome.
    Deferred { ready_at_s: f64 },
}

/// A START_TRAJ_MODE in progress (§3.1 steps 8-9: INIT_ROS started, motion-ready awaited).
#[derive(Clone, Copy, Debug)]
struct Starting {
    ready_at_s: f64,
    /// The motion connection whose handler is busy with it.
    connection: u64,
    request: MotionCtrl,
    /// The request's comm_type (3: processed, not answered; §1.4).
    comm_type: i32,
    /// Something stopped the job meanwhile (E-stop, alarm, ...): INIT_ROS does not reach its WAIT.
    job_stopped: bool,
    /// False once the connection that asked is gone: the reply is not sent.
    reply_wanted: bool,
}

/// One trajectory point as MotoROS keeps it (`JointMotionData`): time in whole ms (§4.2 5.2).
#[derive(Clone, Copy, Debug, PartialEq)]
struct MotionPoint {
    time_ms: i32,
    q: JointVector,
    qd: JointVector,
}

/// The queue's emptyings so far ([`Firmware::last_stop`]): how many, and the last one's joint
/// positions when it came and where it brings the arm to rest (rad), so that a test bounds the
/// travel after a stop by the motion the model had committed, not by a guess.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopRecord {
    pub count: u64,
    pub at_q: JointVector,
    pub rest_q: JointVector,
}

/// The simulated YRC1000micro + MotoROS 1.9.12, one control group.
#[derive(Clone, Debug)]
pub struct Firmware {
    /// Added to the published feedback positions (rad): an encoder that disagrees with the
    /// commanded position, the way a PC-side start point goes wrong (3011, §3.5). Zero
    /// unless a test or an operator sets it ([`Firmware::set_feedback_offset`]).
    feedback_offset_rad: JointVector,
    config: FirmwareConfig,
    plant: Plant,
    t_s: f64,
    servo_on: bool,
    estop: bool,
    hold: bool,
    remote: bool,
    play: bool,
    /// Active alarm and its code (§5 error_code).
    alarm: Option<i32>,
    /// Active error (input 50014; §3.4 5002).
    error: bool,
    /// INIT_ROS runs and waits at its WAIT with OT#889 on.
    init_ros: bool,
    /// The last point interpolation reached (`jointMotionData`); None before any sequence 0.
    last_point: Option<MotionPoint>,
    /// A point is being decomposed into the queue (`hasDataToProcess`): the next gets BUSY.
    pending: bool,
    /// The motion connection's reply buffer: what an unknown command gets again (§3.1).
    last_reply: Option<Message>,
    stale_until_s: f64,
    /// Values written on the I/O port (address -> value).
    io: HashMap<u32, u32>,
    /// A motion connection exists: the increment tasks run and feed the arm (§1.1).
    motion_connected: bool,
    /// Counts motion connections; the current one's number (0: none yet).
    connection_id: u64,
    /// The INIT_ROS job exists on the controller (START_TRAJ_MODE can start it).
    init_ros_job: bool,
    starting: Option<Starting>,
    /// A deferred command's outcome, done and not yet collected ([`Firmware::motion_deferred`]).
    deferred: Option<MotionOutcome>,
    reply_mode: ReplyMode,
    /// Raw ROBOT_STATUS values sent instead of the real ones, per [`StatusField::ALL`] slot.
    wire_status: [Option<i32>; 7],
    stops: StopRecord,
}

impl Firmware {
    /// A controller at power-up: servos OFF, REMOTE and PLAY on, no alarm, INIT_ROS not started,
    /// the arm at rest at `q0` (rad, finite, within the limits) at time `t0_s`.
    pub fn new(config: FirmwareConfig, q0: JointVector, t0_s: f64) -> Result<Firmware, FirmwareError> {
        config.validate()?;
        if !t0_s.is_finite() {
            return Err(FirmwareError::StartTime { t0_s });
        }
        for (joint, (q, l)) in q0.iter().zip(&config.limits).enumerate() {
            if !(q.is_finite() && l.contains(*q)) {
                return Err(FirmwareError::StartPosition {
                    joint,
                    q_rad: *q,
                    lower_rad: l.lower_rad,
                    upper_rad: l.upper_rad,
                });
            }
        }
        let plant = Plant::new(config.plant.clone(), config.limits.clone(), q0, t0_s);
        Ok(Firmware {
            config,
            feedback_offset_rad: JointVector::zeros(),
            plant,
            t_s: t0_s,
            servo_on: false,
            estop: false,
            hold: false,
            remote: true,
            play: true,
            alarm: None,
            error: false,
            init_ros: false,
            last_point: None,
            pending: false,
            last_reply: None,
            stale_until_s: f64::NEG_INFINITY,
            io: HashMap::new(),
            motion_connected: false,
            connection_id: 0,
            init_ros_job: true,
            starting: None,
            deferred: None,
            reply_mode: ReplyMode::Normal,
            wire_status: [None; 7],
            stops: StopRecord { count: 0, at_q: q0, rest_q: q0 },
        })
        .map(|mut fw| {
            // No motion connection yet: no increment task.
            fw.plant.set_feeding(false);
            fw
        })
    }

    pub fn config(&self) -> &FirmwareConfig {
        &self.config
    }
    /// The simulated arm (noise-free truth), for tests and diagnostics.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }
    /// How often the queue was emptied (STOP_MOTION, a stop condition), where the arm was at the
    /// last time and where that stop brings it to rest: the motion committed when it came.
    pub fn last_stop(&self) -> &StopRecord {
        &self.stops
    }
    /// Firmware time (s): the latest `now_s` seen.
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    // ----------------------------------------------------------------------------------------
    // status

    /// Motion-ready (§3.1): what CHECK_MOTION_READY and `motion_possible` report.
    pub fn motion_ready(&self) -> bool {
        self.not_ready_subcode().is_none()
    }

    /// The NOT_READY subcode, first match in §3.4's order; None when motion-ready.
    /// 5011 (PFL: collaborative robots only), 5012 (no rejected incremental moves are
    /// simulated) and 5010 (STOP_MOTION is instantaneous here) never occur; 5009 only while a
    /// START_TRAJ_MODE waits for INIT_ROS to reach its WAIT.
    pub fn not_ready_subcode(&self) -> Option<i32> {
        use not_ready::*;
        let code = if self.alarm.is_some() {
            ALARM
        } else if self.error {
            ERROR
        } else if self.estop {
            ESTOP
        } else if !self.play {
            NOT_PLAY
        } else if !self.remote {
            NOT_REMOTE
        } else if !self.servo_on {
            SERVO_OFF
        } else if self.hold {
            HOLD
        } else if !self.init_ros {
            match self.starting {
                Some(s) if self.init_ros_job && !s.job_stopped => WAITING_ROS,
                _ => NOT_STARTED,
            }
        } else {
            return None;
        };
        Some(code)
    }

    /// True while the increment queue holds data (§4.2 STOP_TRAJ_MODE, §5 in_motion).
    pub fn queue_has_data(&self) -> bool {
        self.plant.is_busy()
    }

    /// CHECK_QUEUE_CNT's count: queued increments, 0..=`queue_increments` (§3.1).
    pub fn queue_count(&self) -> usize {
        let n = (self.plant.queued_motion_s() / self.config.plant.interpolation_period_s - 1e-6).ceil();
        (n.max(0.0) as usize).min(self.config.queue_increments)
    }

    /// True while a point waits to be decomposed (the next point gets BUSY; §4.4).
    pub fn point_pending(&self) -> bool {
        self.pending
    }

    /// `in_motion` (§5): the queue holds data, or some axis' feedback is more than 30 pulses
    /// ([`FirmwareConfig::start_tolerance_rad`]) from its command.
    pub fn in_motion(&self) -> bool {
        let lag = (self.plant.q() - self.plant.commanded_q()).abs();
        self.queue_has_data() || (0..DOF).any(|j| lag[j] > self.config.start_tolerance_rad[j])
    }

    /// ROBOT_STATUS (§5) as of the last advance.
    pub fn robot_status(&self) -> RobotStatus {
        use crate::motoros::wire::simple_message::{robot_mode, tri_state::from_bool};
        RobotStatus {
            drives_powered: from_bool(self.servo_on),
            e_stopped: from_bool(self.estop),
            error_code: self.alarm.unwrap_or(0),
            in_error: from_bool(self.alarm.is_some()),
            in_motion: from_bool(self.in_motion()),
            mode: if self.play { robot_mode::AUTO } else { robot_mode::MANUAL },
            motion_possible: from_bool(self.motion_ready()),
        }
    }

    pub fn servo_on(&self) -> bool {
        self.servo_on
    }
    pub fn alarm_code(&self) -> Option<i32> {
        self.alarm
    }
    /// INIT_ROS is running (at its WAIT): trajectory mode is on.
    pub fn trajectory_mode(&self) -> bool {
        self.init_ros
    }
    /// A motion connection exists (increments are fed to the arm).
    pub fn motion_connected(&self) -> bool {
        self.motion_connected
    }
    /// A START_TRAJ_MODE is in progress (the motion port is busy with it).
    pub fn start_in_progress(&self) -> bool {
        self.starting.is_some()
    }
    pub fn init_ros_job(&self) -> bool {
        self.init_ros_job
    }
    pub fn reply_mode(&self) -> ReplyMode {
        self.reply_mode
    }
    /// The raw ROBOT_STATUS overrides in force: (field, value).
    pub fn wire_status(&self) -> Vec<(StatusField, i32)> {
        StatusField::ALL.iter().zip(&self.wire_status).filter_map(|(f, v)| v.map(|v| (*f, v))).collect()
    }

    // ----------------------------------------------------------------------------------------
    // time

    fn advance(&mut self, now_s: f64) {
        let target = if now_s.is_finite() && now_s > self.t_s { now_s } else { self.t_s };
        if let Some(s) = self.starting {
            if s.ready_at_s <= target {
                // Complete START_TRAJ_MODE at its own time, then go on.
                self.t_s = self.t_s.max(s.ready_at_s);
                self.plant.advance_to(self.t_s);
                self.update_pending();
                self.finish_start_traj_mode();
            }
        }
        self.t_s = target;
        self.plant.advance_to(self.t_s);
        self.update_pending();
    }

    /// The pending point is done once the queue holds no more than its capacity (§4.4).
    fn update_pending(&mut self) {
        if self.pending && self.plant.queued_motion_s() <= self.config.queue_capacity_s() + 1e-9 {
            self.pending = false;
        }
    }

    /// Empties the queue and drops the pending point (§4.6 step 3); the command holds. Counted,
    /// with where the arm was and where it comes to rest ([`Firmware::last_stop`]).
    fn clear_queue(&mut self) {
        let at_q = self.plant.q();
        self.plant.stop();
        self.pending = false;
        self.stops.count += 1;
        self.stops.at_q = at_q;
        self.stops.rest_q = self.plant.rest_q();
    }

    /// A status change that stops the job: queue emptied (§4.6), INIT_ROS ends (also one
    /// being started).
    fn stop_job(&mut self) {
        self.clear_queue();
        self.init_ros = false;
        if let Some(s) = &mut self.starting {
            s.job_stopped = true;
        }
    }

    // ----------------------------------------------------------------------------------------
    // faults and operator actions

    /// Press (true) or release (false) an E-stop. Pressing stops motion, switches the servos
    /// off and ends INIT_ROS; releasing leaves them off (START_TRAJ_MODE turns them on).
    pub fn set_estop(&mut self, now_s: f64, pressed: bool) {
        self.advance(now_s);
        if pressed {
            self.stop_job();
            self.servo_on = false;
        }
        self.estop = pressed;
    }

    /// Raise alarm `code`: motion stops, servos off, INIT_ROS ends, `in_error` 1 and
    /// `error_code` = code (§5). START_TRAJ_MODE or RESET_ALARM resets it.
    pub fn raise_alarm(&mut self, now_s: f64, code: i32) {
        self.advance(now_s);
        self.stop_job();
        self.servo_on = false;
        self.alarm = Some(code);
    }

    /// Set (true) or cancel an error (input 50014, NOT_READY 5002): the job stops; servos stay
    /// on. START_TRAJ_MODE or RESET_ALARM cancels it.
    pub fn set_error(&mut self, now_s: f64, on: bool) {
        self.advance(now_s);
        if on {
            self.stop_job();
        }
        self.error = on;
    }

    /// The pendant's HOLD: holding stops motion and the job (it must be started again).
    pub fn set_hold(&mut self, now_s: f64, on: bool) {
        self.advance(now_s);
        if on {
            self.stop_job();
        }
        self.hold = on;
    }

    /// The REMOTE key: leaving REMOTE empties the queues (§4.6) and ends INIT_ROS.
    pub fn set_remote(&mut self, now_s: f64, on: bool) {
        self.advance(now_s);
        if !on {
            self.stop_job();
        }
        self.remote = on;
    }

    /// PLAY (true) or TEACH: leaving PLAY empties the queues (§4.6) and stops the job.
    pub fn set_play(&mut self, now_s: f64, on: bool) {
        self.advance(now_s);
        if !on {
            self.stop_job();
        }
        self.play = on;
    }

    /// Servo power from outside (the pendant). On fails while an E-stop is pressed; off stops
    /// motion and the job.
    pub fn set_servo_power(&mut self, now_s: f64, on: bool) {
        self.advance(now_s);
        if on {
            self.servo_on = !self.estop;
        } else {
            self.stop_job();
            self.servo_on = false;
        }
    }

    /// Fault injection: publish feedback positions off the true (commanded, at rest) position
    /// by `offset_rad` (non-finite values refused). A start point computed from such feedback
    /// is what MotoROS answers with INVALID 3011.
    pub fn set_feedback_offset(&mut self, offset_rad: JointVector) -> Result<(), FeedbackOffsetError> {
        if offset_rad.iter().any(|x| !(x.is_finite() && x.abs() < 0.1)) {
            return Err(FeedbackOffsetError { offset_rad: joint_array(&offset_rad) });
        }
        self.feedback_offset_rad = offset_rad;
        Ok(())
    }

    /// Publish no state for `duration_s` from now ([`Firmware::state`] gives None).
    pub fn inject_stale_state(&mut self, now_s: f64, duration_s: f64) {
        self.advance(now_s);
        if duration_s.is_finite() && duration_s > 0.0 {
            self.stale_until_s = self.t_s + duration_s;
        }
    }

    /// Fault injection: from now on each motion-port reply is sent normally, with a bad header,
    /// or not at all ([`ReplyMode`]); the requests are processed as always.
    pub fn set_reply_mode(&mut self, mode: ReplyMode) {
        self.reply_mode = mode;
    }

    /// Fault injection: send `value` (any int32, e.g. 7 or -1) for `field` of every ROBOT_STATUS
    /// on the state port instead of the real value; None: the real value again. The firmware's
    /// own status ([`Firmware::robot_status`]) is unchanged.
    pub fn set_wire_status(&mut self, field: StatusField, value: Option<i32>) {
        if let Some(i) = StatusField::ALL.iter().position(|f| *f == field) {
            self.wire_status[i] = value;
        }
    }

    /// Every raw ROBOT_STATUS override removed.
    pub fn clear_wire_status(&mut self) {
        self.wire_status = [None; 7];
    }

    /// The INIT_ROS job present (true, as installed with MotoROS) or missing: a later
    /// START_TRAJ_MODE still switches the servos on but cannot start the job and answers
    /// NOT_READY 5008 (`mpStartJob` fails; §3.1 step 8). An INIT_ROS already running is not
    /// affected.
    pub fn set_init_ros_job(&mut self, present: bool) {
        self.init_ros_job = present;
    }

    /// How long a later START_TRAJ_MODE takes (s, 0..=60); Err names the range.
    pub fn set_start_traj_mode_s(&mut self, s: f64) -> Result<(), StartTrajModeError> {
        check_start_traj_mode_s(s)?;
        self.config.start_traj_mode_s = s;
        Ok(())
    }

    /// A motion client connected (§1.1, `Ros_MotionServer_StartNewConnection`): the increment
    /// tasks start, so whatever the queue still holds plays from now on. A connection that
    /// still exists is closed first (a client taking over the slot). Returns the connection's
    /// number, for [`Firmware::motion_connection_ended`].
    pub fn motion_connection_opened(&mut self, now_s: f64) -> u64 {
        self.advance(now_s);
        if self.motion_connected {
            self.connection_closed();
        }
        self.connection_id += 1;
        self.motion_connected = true;
        self.plant.set_feeding(true);
        self.connection_id
    }

    /// The motion connection went away (the client closed it, it broke, or the server dropped
    /// it): `Ros_MotionServer_StopConnection` (§1.1). The increment tasks are deleted, so no
    /// increment reaches the arm until the next connection; the undecomposed rest of a pending
    /// point is lost (`hasDataToProcess = FALSE`); the increment queue, trajectory mode,
    /// INIT_ROS and `motion_possible` stay. The reply buffer goes with the connection's task.
    pub fn motion_connection_closed(&mut self, now_s: f64) {
        self.advance(now_s);
        if self.motion_connected {
            self.connection_closed();
        }
    }

    /// [`Firmware::motion_connection_closed`] if connection `id` is still the current one
    /// (a link that was already taken over changes nothing).
    pub fn motion_connection_ended(&mut self, now_s: f64, id: u64) {
        if id == self.connection_id {
            self.motion_connection_closed(now_s);
        }
    }

    fn connection_closed(&mut self) {
        if self.pending {
            // The AddToIncQueue task dies mid-decomposition: the queue keeps what it has.
            let dropped_s = self.plant.truncate_motion(self.config.queue_capacity_s());
            self.pending = false;
            if let Some(p) = &mut self.last_point {
                // jointMotionData is where decomposition stopped.
                let (q, qd) = self.plant.tail();
                p.time_ms -= (dropped_s * 1000.0).round() as i32;
                p.q = q;
                p.qd = qd;
            }
        }
        self.plant.set_feeding(false);
        self.motion_connected = false;
        self.last_reply = None;
        if let Some(s) = &mut self.starting {
            s.reply_wanted = false;
        }
        self.deferred = None;
    }

    // ----------------------------------------------------------------------------------------
    // state port

    /// One state cycle (§4.8): JOINT_FEEDBACK (§2.3: group 0, valid_fields 6, time 0, measured
    /// positions and velocities with the plant's noise, elements 6..9 and accelerations 0)
    /// and ROBOT_STATUS (§5). None while stale state is injected.
    pub fn state(&mut self, now_s: f64) -> Option<(JointFeedback, RobotStatus)> {
        self.advance(now_s);
        if self.t_s < self.stale_until_s {
            return None;
        }
        let (q, qd) = self.plant.measure();
        let q = q + self.feedback_offset_rad;
        let mut status = self.robot_status();
        for (field, value) in StatusField::ALL.iter().zip(self.wire_status) {
            if let Some(v) = value {
                *field.slot(&mut status) = v;
            }
        }
        let feedback = JointFeedback {
            robot_id: 0,
            valid_fields: valid_fields::POSITION | valid_fields::VELOCITY,
            time_s: 0.0,
            positions: to_wire(&q),
            velocities: to_wire(&qd),
            accelerations: [0.0; WIRE_JOINTS],
        };
        Some((feedback, status))
    }

    // ----------------------------------------------------------------------------------------
    // motion port

    /// One received frame's raw bytes on the motion port, handled as MotoROS does (§1.2, §1.4):
    /// - the `length` field is ignored; the size expected comes from `msg_type` (§1.2 table);
    /// - fewer than 16 bytes, or fewer than the type needs: INVALID 3001; an unknown type:
    ///   INVALID 3003; both with groupNo -1, sequence -1, command = the received msg_type
    ///   (§2.5; missing header bytes read as 0);
    /// - more bytes than the type needs: the surplus is ignored (MotoROS would take it as the
    ///   start of the next message);
    /// - 13, 15, 2002, 2017: [`MotionOutcome::Close`];
    /// - the header's comm_type and reply_code are not checked, except that comm_type 3 gets no
    ///   reply ([`MotionOutcome::NoReply`]); the message is still processed;
    /// - PING: PING reply (comm 3, reply 1); 2001, 14, 2018, 2016 (one group): a 2002 reply;
    ///   2003 / 2005: the I/O reply (§2.10).
    ///
    /// Not implemented (answered INVALID 3003): 2007 / 2009 (group I/O) and 2020
    /// (GET_DH_PARAMETERS), whose replies the codec cannot carry.
    /// Deviations: a non-finite position in a point with sequence > 0 is INVALID 3012 (MotoROS
    /// has no position check and would feed garbage increments); a 2016 with 0 groups gets
    /// INVALID 3004 with groupNo -1 (MotoROS builds no reply and resends its stale buffer); an
    /// unknown MOTION_CTRL command with no earlier reply on this connection gets INVALID 3006
    /// (MotoROS would send its uninitialised buffer).
    ///
    /// A frame is only ever received on a connection: with none open, this opens one
    /// ([`Firmware::motion_connection_opened`]). While a START_TRAJ_MODE is in progress the
    /// connection's handler is busy and reads nothing: a caller must wait for
    /// [`Firmware::motion_deferred`]; a frame given meanwhile on the same connection is not
    /// processed and gets [`MotionOutcome::Deferred`] again. (If that connection closes, the
    /// started INIT_ROS still reaches its WAIT at the planned time, no reply is sent, and a new
    /// connection is served at once.) Every reply goes out as the [`ReplyMode`] says.
    pub fn motion_frame(&mut self, now_s: f64, frame: &[u8]) -> MotionOutcome {
        self.advance(now_s);
        if !self.motion_connected {
            self.motion_connection_opened(now_s);
        }
        if let Some(s) = self.starting.filter(|s| s.connection == self.connection_id) {
            return MotionOutcome::Deferred { ready_at_s: s.ready_at_s };
        }
        let comm_type = field_i32(frame, 8);
        let reply = match self.motion_message(frame) {
            Handled::Reply(m) => {
                self.last_reply = Some(m);
                m
            }
            Handled::Stale(request) => *self.last_reply.get_or_insert(Message::reply(
                Body::MotionReply(MotionReply::new(
                    request.robot_id,
                    request.sequence,
                    request.command.0,
                    ResultCode::INVALID,
                    invalid::COMMAND,
                )),
                ReplyCode::Success,
            )),
            Handled::Close => {
                self.connection_closed();
                return MotionOutcome::Close;
            }
            Handled::Deferred(ready_at_s) => {
                if let Some(s) = &mut self.starting {
                    s.comm_type = comm_type;
                }
                return MotionOutcome::Deferred { ready_at_s };
            }
        };
        self.outgoing(reply, comm_type)
    }

    /// The outcome of a deferred command ([`MotionOutcome::Deferred`]) at `now_s`: None while
    /// it is still in progress; then its reply (as the [`ReplyMode`] says), or NoReply when the
    /// connection that asked is gone or nothing was deferred.
    pub fn motion_deferred(&mut self, now_s: f64) -> Option<MotionOutcome> {
        self.advance(now_s);
        if self.starting.is_some() {
            return None;
        }
        Some(self.deferred.take().unwrap_or(MotionOutcome::NoReply))
    }

    /// A reply as it goes out: none for a comm_type 3 request (§1.4), then the reply mode.
    fn outgoing(&self, reply: Message, comm_type: i32) -> MotionOutcome {
        if comm_type == CommType::ServiceReply as i32 {
            return MotionOutcome::NoReply;
        }
        match self.reply_mode {
            ReplyMode::Normal => MotionOutcome::Reply(reply),
            ReplyMode::BadHeader => MotionOutcome::Reply(Message {
                comm_type: CommType::ServiceReply,
                reply_code: ReplyCode::Unused,
                body: reply.body,
            }),
            ReplyMode::Withheld => MotionOutcome::NoReply,
        }
    }

    /// [`Firmware::motion_frame`] for a decoded message (encoded first, so both paths agree).
    pub fn motion_request(&mut self, now_s: f64, request: &Message) -> MotionOutcome {
        let mut buf = [0u8; MAX_FRAME_LEN];
        match request.encode_into(&mut buf) {
            Ok(n) => self.motion_frame(now_s, &buf[..n]),
            Err(_) => self.motion_frame(now_s, &[]),
        }
    }

    fn motion_message(&mut self, frame: &[u8]) -> Handled {
        let ty = field_i32(frame, 4);
        if frame.len() < PREFIX_LEN + HEADER_LEN {
            return Handled::Reply(invalid_reply(ty, invalid::MSGSIZE));
        }
        let Some(expected) = motion_expected_len(ty, frame) else {
            return Handled::Reply(invalid_reply(ty, invalid::MSGTYPE));
        };
        if frame.len() < expected {
            return Handled::Reply(invalid_reply(ty, invalid::MSGSIZE));
        }
        let frame = &frame[..expected];
        match ty {
            msg_type::ROBOT_STATUS
            | msg_type::JOINT_FEEDBACK
            | msg_type::MOTION_REPLY
            | msg_type::JOINT_FEEDBACK_EX => Handled::Close,
            msg_type::SELECT_TOOL => Handled::Reply(motion_reply(self.select_tool(frame))),
            msg_type::JOINT_TRAJ_PT_FULL_EX => Handled::Reply(motion_reply(self.traj_point_ex(frame))),
            msg_type::READ_GROUP_IO | msg_type::WRITE_GROUP_IO | msg_type::GET_DH_PARAMETERS => {
                Handled::Reply(invalid_reply(ty, invalid::MSGTYPE))
            }
            _ => match decode_lenient(frame) {
                Some(Body::Ping) => Handled::Reply(Message::reply(Body::Ping, ReplyCode::Success)),
                Some(Body::MotionCtrl(c)) => self.motion_ctrl(&c),
                Some(Body::JointTrajPtFull(p)) => {
                    let r = self.traj_point(&p);
                    Handled::Reply(motion_reply(MotionReply::new(
                        p.robot_id,
                        p.sequence,
                        msg_type::JOINT_TRAJ_PT_FULL,
                        r.0,
                        r.1,
                    )))
                }
                Some(body @ (Body::ReadSingleIo(_) | Body::WriteSingleIo(_))) => Handled::Reply(self.io_body(&body)),
                _ => Handled::Reply(invalid_reply(ty, invalid::MSGTYPE)),
            },
        }
    }

    /// MOTOMAN_MOTION_CTRL (§3.1); the reply echoes group, sequence and command (1.9.11+, §2.5).
    fn motion_ctrl(&mut self, c: &MotionCtrl) -> Handled {
        use ResultCode as R;
        let ok = |b: bool| if b { (R::SUCCESS, 0) } else { (R::FAILURE, 0) };
        let (result, subcode) = match c.command {
            Command::CHECK_MOTION_READY => match self.not_ready_subcode() {
                None => (R::SUCCESS, 0),
                Some(s) => (R::FAILURE, s),
            },
            Command::CHECK_QUEUE_CNT => {
                if c.robot_id == 0 {
                    (R::SUCCESS, self.queue_count() as i32)
                } else {
                    (R::FAILURE, -1)
                }
            }
            Command::STOP_MOTION => {
                self.clear_queue();
                (R::SUCCESS, 0)
            }
            Command::START_SERVOS => ok(self.start_servos()),
            Command::STOP_SERVOS => {
                self.stop_job();
                self.servo_on = false;
                (R::SUCCESS, 0)
            }
            Command::RESET_ALARM => {
                self.alarm = None;
                self.error = false;
                (R::SUCCESS, 0)
            }
            Command::START_TRAJ_MODE => {
                if let Some(ready_at_s) = self.start_traj_mode(c) {
                    return Handled::Deferred(ready_at_s);
                }
                self.start_traj_mode_result()
            }
            Command::STOP_TRAJ_MODE | Command::DISCONNECT => {
                if self.stop_traj_mode() {
                    if c.command == Command::DISCONNECT {
                        return Handled::Close;
                    }
                    (R::SUCCESS, 0)
                } else {
                    (R::FAILURE, 0)
                }
            }
            _ => return Handled::Stale(*c),
        };
        Handled::Reply(motion_reply(MotionReply::new(c.robot_id, c.sequence, c.command.0, result, subcode)))
    }

    /// START_SERVOS: servo on, unless an E-stop, an alarm or TEACH prevents it.
    fn start_servos(&mut self) -> bool {
        if !self.estop && self.alarm.is_none() && self.play {
            self.servo_on = true;
        }
        self.servo_on
    }

    /// START_TRAJ_MODE, the steps of §3.1 (`Ros_MotionServer_StartTrajMode`). Some(time) when
    /// the reply is due later (steps 8-9 take [`FirmwareConfig::start_traj_mode_s`]); None when
    /// it is due now ([`Firmware::start_traj_mode_result`]).
    fn start_traj_mode(&mut self, request: &MotionCtrl) -> Option<f64> {
        // 1-2: already in the proper mode: SUCCESS at once.
        if self.motion_ready() {
            return None;
        }
        // 3: INIT_ROS is the only job here, so "operating but not ready" cannot happen.
        // 4: conditions that need the operator: NOT_READY at once.
        if self.estop || self.hold || !self.remote {
            return None;
        }
        // 5: cancel the error, reset the alarm.
        self.error = false;
        self.alarm = None;
        // 6: servo on (fails in TEACH: the job cannot be started from remote either).
        if !self.start_servos() {
            return None;
        }
        // 7: empty the queue and latch the commanded position.
        self.clear_queue();
        // 8-9: start INIT_ROS (a missing job fails to start) and wait for motion-ready.
        if self.config.start_traj_mode_s > 0.0 {
            let ready_at_s = self.t_s + self.config.start_traj_mode_s;
            self.starting = Some(Starting {
                ready_at_s,
                connection: self.connection_id,
                request: *request,
                comm_type: CommType::ServiceRequest as i32,
                job_stopped: false,
                reply_wanted: true,
            });
            return Some(ready_at_s);
        }
        self.init_ros = self.init_ros_job;
        None
    }

    /// START_TRAJ_MODE's reply: SUCCESS when motion-ready, else NOT_READY and the subcode.
    fn start_traj_mode_result(&self) -> (ResultCode, i32) {
        match self.not_ready_subcode() {
            None => (ResultCode::SUCCESS, 0),
            Some(sub) => (ResultCode::NOT_READY, sub),
        }
    }

    /// The end of a deferred START_TRAJ_MODE: INIT_ROS at its WAIT unless the job is missing
    /// or something stopped it meanwhile; the reply kept for [`Firmware::motion_deferred`].
    fn finish_start_traj_mode(&mut self) {
        let Some(s) = self.starting.take() else { return };
        if self.init_ros_job && !s.job_stopped {
            self.init_ros = true;
        }
        let (result, subcode) = self.start_traj_mode_result();
        let c = s.request;
        let reply = motion_reply(MotionReply::new(c.robot_id, c.sequence, c.command.0, result, subcode));
        self.last_reply = Some(reply);
        if s.reply_wanted {
            self.deferred = Some(self.outgoing(reply, s.comm_type));
        }
    }

    /// STOP_TRAJ_MODE: FAILURE while the queue holds data, else STOP_MOTION and set OT#890,
    /// which lets INIT_ROS pass its WAIT and end (§3.1).
    fn stop_traj_mode(&mut self) -> bool {
        if self.queue_has_data() {
            return false;
        }
        self.clear_queue();
        self.init_ros = false;
        true
    }

    /// JOINT_TRAJ_PT_FULL, §4.2 in order; (result, subcode).
    fn traj_point(&mut self, p: &JointTrajPtFull) -> (ResultCode, i32) {
        use ResultCode as R;
        if let Some(sub) = self.not_ready_subcode() {
            return (R::NOT_READY, sub);
        }
        if p.robot_id != 0 {
            return (R::INVALID, invalid::GROUPNO);
        }
        let needed = valid_fields::TIME | valid_fields::POSITION | valid_fields::VELOCITY;
        if p.valid_fields & needed != needed {
            return (R::INVALID, invalid::DATA_INSUFFICIENT);
        }
        self.traj_point_checked(p, true)
    }

    /// From §4.2 step 4 on: the time limit (message 14 only, `check_time`), then by sequence.
    fn traj_point_checked(&mut self, p: &JointTrajPtFull, check_time: bool) -> (ResultCode, i32) {
        use ResultCode as R;
        if check_time && !below(f64::from(p.time_s), f64::from(MAX_TRAJECTORY_TIME_S)) {
            return (R::INVALID, invalid::DATA_TIME);
        }
        let point = MotionPoint {
            // (int)(time * 1000) in float arithmetic, truncated (§4.2 5.2).
            time_ms: (p.time_s * 1000.0f32) as i32,
            q: from_wire(&p.positions),
            qd: from_wire(&p.velocities),
        };
        match p.sequence {
            0 => self.init_point(point),
            s if s > 0 => self.add_point(point),
            _ => (R::INVALID, invalid::SEQUENCE),
        }
    }

    /// Sequence 0: checked axis by axis against the commanded position (3011) and the max
    /// speed (3013); becomes the start state; no motion, no BUSY check (§4.2).
    fn init_point(&mut self, point: MotionPoint) -> (ResultCode, i32) {
        let cmd = self.plant.commanded_q();
        for j in 0..DOF {
            if exceeds((point.q[j] - cmd[j]).abs(), self.config.start_tolerance_rad[j]) {
                return (ResultCode::INVALID, invalid::DATA_START_POS);
            }
            if exceeds(point.qd[j].abs(), self.config.max_speed_rad_s[j]) {
                return (ResultCode::INVALID, invalid::DATA_SPEED);
            }
        }
        self.last_point = Some(point);
        (ResultCode::SUCCESS, 0)
    }

    /// Sequence > 0: BUSY while the previous point is pending, 3013, then decomposed: a
    /// segment from the last point reached, lasting the time difference, no earlier than
    /// now + transport latency. A time at or before the last point's gives no motion (and
    /// leaves the last point as it was) but SUCCESS (§4.2, `Ros_MotionServer_JointTrajDataToIncQueue`).
    fn add_point(&mut self, point: MotionPoint) -> (ResultCode, i32) {
        if self.pending {
            return (ResultCode::BUSY, 0);
        }
        for j in 0..DOF {
            if exceeds(point.qd[j].abs(), self.config.max_speed_rad_s[j]) {
                return (ResultCode::INVALID, invalid::DATA_SPEED);
            }
        }
        if point.q.iter().any(|x| !x.is_finite()) {
            return (ResultCode::INVALID, invalid::DATA_POSITION);
        }
        let from = self.last_point.unwrap_or(MotionPoint {
            time_ms: 0,
            q: self.plant.commanded_q(),
            qd: JointVector::zeros(),
        });
        if point.time_ms > from.time_ms {
            let duration_s = f64::from(point.time_ms - from.time_ms) / 1000.0;
            let earliest_s = self.t_s + self.config.plant.transport_latency_s;
            self.plant.push(point.q, point.qd, duration_s, earliest_s);
            self.last_point = Some(point);
            self.pending = true;
            self.update_pending();
        }
        (ResultCode::SUCCESS, 0)
    }

    /// JOINT_TRAJ_PT_FULL_EX (2016) on a single-group controller (§2.6): group block 0 is handled
    /// as a JOINT_TRAJ_PT_FULL (no 3016 check); the reply's groupNo is that of the last block.
    fn traj_point_ex(&mut self, frame: &[u8]) -> MotionReply {
        let body = &frame[PREFIX_LEN + HEADER_LEN..];
        let groups = field_i32(body, 0);
        let sequence = field_i32(body, 4);
        let reply =
            |g: i32, r: ResultCode, s: i32| MotionReply::new(g, sequence, msg_type::JOINT_TRAJ_PT_FULL_EX, r, s);
        let n = usize::try_from(groups).unwrap_or(0).min(4);
        if n == 0 {
            // No reply is built: the stale buffer would go out; answer INVALID 3004 instead.
            return reply(-1, ResultCode::INVALID, invalid::GROUPNO);
        }
        let block = |k: usize| {
            let b = body.get(8 + 132 * k..8 + 132 * (k + 1)).unwrap_or(&[]);
            JointTrajPtFull {
                robot_id: field_i32(b, 0),
                sequence,
                valid_fields: field_i32(b, 4),
                time_s: field_f32(b, 8),
                positions: std::array::from_fn(|i| field_f32(b, 12 + 4 * i)),
                velocities: std::array::from_fn(|i| field_f32(b, 52 + 4 * i)),
                accelerations: std::array::from_fn(|i| field_f32(b, 92 + 4 * i)),
            }
        };
        if let Some(sub) = self.not_ready_subcode() {
            return reply(block(n - 1).robot_id, ResultCode::NOT_READY, sub);
        }
        let needed = valid_fields::TIME | valid_fields::POSITION | valid_fields::VELOCITY;
        for k in 0..n {
            let b = block(k);
            if b.robot_id != 0 {
                return reply(b.robot_id, ResultCode::INVALID, invalid::GROUPNO);
            }
            if self.pending {
                return reply(b.robot_id, ResultCode::BUSY, 0);
            }
            if b.valid_fields & needed != needed {
                return reply(b.robot_id, ResultCode::INVALID, invalid::DATA_INSUFFICIENT);
            }
        }
        // Every block names group 0 (checked above): the single group gets block 0's point.
        let (r, sub) = self.traj_point_checked(&block(0), false);
        reply(0, r, sub)
    }

    /// MOTOMAN_SELECT_TOOL (2018, §2.8): group 0 only (3004), tool 0..=63 (3017).
    fn select_tool(&mut self, frame: &[u8]) -> MotionReply {
        let body = &frame[PREFIX_LEN + HEADER_LEN..];
        let (group, tool, sequence) = (field_i32(body, 0), field_i32(body, 4), field_i32(body, 8));
        let (r, s) = if group != 0 {
            (ResultCode::INVALID, invalid::GROUPNO)
        } else if !(0..=MAX_TOOL_NO).contains(&tool) {
            (ResultCode::INVALID, invalid::DATA_TOOLNO)
        } else {
            (ResultCode::SUCCESS, 0)
        };
        MotionReply::new(group, sequence, msg_type::SELECT_TOOL, r, s)
    }

    // ----------------------------------------------------------------------------------------
    // I/O port

    /// One received frame's raw bytes on the I/O port (§2.10): READ_SINGLE_IO and
    /// WRITE_SINGLE_IO with the YRC1000micro address ranges; an unknown type (or a group I/O /
    /// M-register message, which the codec cannot carry: not implemented) gets the error reply
    /// (type 2002, result 3 at body offset 0, subcode 3003 at offset 4), a too-short one the
    /// same with 3001. The I/O port answers whatever the comm_type.
    pub fn io_frame(&mut self, now_s: f64, frame: &[u8]) -> Message {
        self.advance(now_s);
        let ty = field_i32(frame, 4);
        if frame.len() < PREFIX_LEN + HEADER_LEN {
            return io_error_reply(invalid::MSGSIZE);
        }
        let expected = match ty {
            msg_type::READ_SINGLE_IO | msg_type::READ_GROUP_IO | msg_type::READ_MREGISTER => 20,
            msg_type::WRITE_SINGLE_IO | msg_type::WRITE_GROUP_IO | msg_type::WRITE_MREGISTER => 24,
            _ => return io_error_reply(invalid::MSGTYPE),
        };
        if frame.len() < expected {
            return io_error_reply(invalid::MSGSIZE);
        }
        match decode_lenient(&frame[..expected]) {
            Some(body @ (Body::ReadSingleIo(_) | Body::WriteSingleIo(_))) => self.io_body(&body),
            _ => io_error_reply(invalid::MSGTYPE),
        }
    }

    /// [`Firmware::io_frame`] for a decoded message.
    pub fn io_request(&mut self, now_s: f64, request: &Message) -> Message {
        let mut buf = [0u8; MAX_FRAME_LEN];
        match request.encode_into(&mut buf) {
            Ok(n) => self.io_frame(now_s, &buf[..n]),
            Err(_) => self.io_frame(now_s, &[]),
        }
    }

    fn io_body(&mut self, body: &Body) -> Message {
        match body {
            Body::ReadSingleIo(r) => {
                let (value, result_code) = match self.read_io(r.address) {
                    Some(v) => (v, io_result::OK),
                    None => (0, io_result::READ_ADDRESS),
                };
                io_reply(Body::ReadSingleIoReply(ReadSingleIoReply { value, result_code }), result_code)
            }
            Body::WriteSingleIo(w) => {
                let result_code = self.write_io(w.address, w.value);
                io_reply(Body::WriteSingleIoReply(WriteSingleIoReply { result_code }), result_code)
            }
            _ => io_error_reply(invalid::MSGTYPE),
        }
    }

    /// A single-bit read (§2.10): None when MotoROS refuses the address (1001); else the
    /// firmware's own signal for the status addresses of [`io_address`], the value written
    /// before, or 0.
    pub fn read_io(&self, address: u32) -> Option<u32> {
        if !readable_bit_address(address) {
            return None;
        }
        use io_address::*;
        let b = |x: bool| u32::from(x);
        Some(match address {
            INIT_ROS_WAITING => b(self.init_ros),
            INIT_DONE | SERVER_RUNNING => 1,
            ALARM => b(self.alarm.is_some()),
            ERROR => b(self.error),
            PLAY => b(self.play),
            OPERATING => b(self.init_ros),
            HOLD => b(self.hold),
            SERVO_ON => b(self.servo_on),
            REMOTE => b(self.remote),
            ESTOP_EXTERNAL | ESTOP_PENDANT | ESTOP_CONTROLLER => b(!self.estop),
            _ => self.io.get(&address).copied().unwrap_or(0),
        })
    }

    /// A single-bit write (§2.10): the I/O result code: 1002 for an address MotoROS refuses
    /// (checked first), 1003 for a value other than 0 / 1, else 0 and the value is kept.
    pub fn write_io(&mut self, address: u32, value: u32) -> i32 {
        if !writable_bit_address(address) {
            return io_result::WRITE_ADDRESS;
        }
        if value > 1 {
            return io_result::VALUE;
        }
        self.io.insert(address, value);
        io_result::OK
    }
}

/// What the motion port does, before the comm_type 3 rule.
enum Handled {
    Reply(Message),
    /// An unknown MOTION_CTRL command: the reply buffer goes out again (§3.1).
    Stale(MotionCtrl),
    Close,
    /// START_TRAJ_MODE under way: the reply is due at this time.
    Deferred(f64),
}

/// YRC1000micro addresses MotoROS reads (§2.10, `IoServer.h`).
const READ_RANGES: [(u32, u32); 13] = [
    (10, 5127),
    (10010, 15127),
    (20010, 21287),
    (27010, 29567),
    (30010, 31287),
    (37010, 39567),
    (40010, 42567),
    (50010, 55127),
    (60010, 60647),
    (70010, 79997),
    (80010, 85127),
    (87010, 87207),
    (1_000_000, 1_000_999),
];
/// YRC1000micro addresses MotoROS writes (§2.10).
const WRITE_RANGES: [(u32, u32); 4] = [(10010, 15127), (27010, 29567), (60010, 60647), (1_000_000, 1_000_559)];

/// Bit addresses ending in 8 or 9 are refused (§2.10); then the ranges.
fn readable_bit_address(address: u32) -> bool {
    address % 10 <= 7 && READ_RANGES.iter().any(|(lo, hi)| (*lo..=*hi).contains(&address))
}

fn writable_bit_address(address: u32) -> bool {
    address % 10 <= 7 && WRITE_RANGES.iter().any(|(lo, hi)| (*lo..=*hi).contains(&address))
}

/// Bytes MotoROS expects for a type on the motion port (§1.2 table); None: unknown type.
fn motion_expected_len(ty: i32, frame: &[u8]) -> Option<usize> {
    let base = PREFIX_LEN + HEADER_LEN;
    Some(match ty {
        msg_type::PING | msg_type::GET_DH_PARAMETERS => base,
        msg_type::ROBOT_STATUS => 44,
        msg_type::JOINT_TRAJ_PT_FULL => 152,
        msg_type::JOINT_FEEDBACK => 148,
        msg_type::MOTION_CTRL => 68,
        msg_type::MOTION_REPLY => 76,
        msg_type::JOINT_TRAJ_PT_FULL_EX => {
            let full = base + 8 + 4 * 132;
            if frame.len() >= base + 4 {
                let n = field_i32(frame, base);
                // The full 4-block body is always accepted; otherwise 8 + 132 * N.
                if frame.len() >= full {
                    full
                } else {
                    base + 8 + 132 * usize::try_from(n).unwrap_or(0).min(4)
                }
            } else {
                full
            }
        }
        msg_type::JOINT_FEEDBACK_EX => 548,
        msg_type::READ_SINGLE_IO | msg_type::READ_GROUP_IO => 20,
        msg_type::WRITE_SINGLE_IO | msg_type::WRITE_GROUP_IO => 24,
        msg_type::SELECT_TOOL => 28,
        _ => return None,
    })
}

/// Decodes a frame cut to its type's size, with MotoROS' leniency: the length field and the
/// header's comm_type / reply_code are not checked (they are normalised in a copy first).
fn decode_lenient(frame: &[u8]) -> Option<Body> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let n = frame.len();
    if !(PREFIX_LEN + HEADER_LEN..=MAX_FRAME_LEN).contains(&n) {
        return None;
    }
    buf[..n].copy_from_slice(frame);
    buf[8..12].copy_from_slice(&(CommType::ServiceRequest as i32).to_le_bytes());
    buf[12..16].copy_from_slice(&0i32.to_le_bytes());
    Message::decode_after_prefix(&buf[PREFIX_LEN..n]).ok().map(|m| m.body)
}

/// `x > limit`, and true for a NaN `x` (a NaN is never within a limit).
fn exceeds(x: f64, limit: f64) -> bool {
    use std::cmp::Ordering::{Equal, Less};
    !matches!(x.partial_cmp(&limit), Some(Less | Equal))
}

/// `x < limit`, and false for a NaN `x`.
fn below(x: f64, limit: f64) -> bool {
    x.partial_cmp(&limit) == Some(std::cmp::Ordering::Less)
}

/// The int32 at `offset`, bytes past the end read as 0 (MotoROS zeroes its receive buffer).
fn field_i32(bytes: &[u8], offset: usize) -> i32 {
    let mut b = [0u8; 4];
    for (i, x) in b.iter_mut().enumerate() {
        *x = bytes.get(offset + i).copied().unwrap_or(0);
    }
    i32::from_le_bytes(b)
}

fn field_f32(bytes: &[u8], offset: usize) -> f32 {
    f32::from_bits(field_i32(bytes, offset) as u32)
}

fn motion_reply(r: MotionReply) -> Message {
    Message::reply(Body::MotionReply(r), ReplyCode::Success)
}

/// The 2002 reply to an unknown or short message: groupNo -1, sequence -1, command = type (§2.5).
fn invalid_reply(received_type: i32, subcode: i32) -> Message {
    motion_reply(MotionReply::new(-1, -1, received_type, ResultCode::INVALID, subcode))
}

/// The I/O port's error reply (§2.10): type 2002, comm 3, reply 1; result 3 at body offset 0
/// and the subcode at offset 4 (a 2002 parser sees robot_id 3, sequence = subcode), rest 0.
pub fn io_error_reply(subcode: i32) -> Message {
    motion_reply(MotionReply::new(ResultCode::INVALID.0, subcode, 0, ResultCode(0), 0))
}

fn io_reply(body: Body, result_code: i32) -> Message {
    Message::reply(body, if result_code == io_result::OK { ReplyCode::Success } else { ReplyCode::Failure })
}

fn to_wire(v: &JointVector) -> [f32; WIRE_JOINTS] {
    let mut out = [0.0f32; WIRE_JOINTS];
    for j in 0..DOF {
        out[j] = v[j] as f32;
    }
    out
}

fn from_wire(v: &[f32; WIRE_JOINTS]) -> JointVector {
    JointVector::from_fn(|j, _| f64::from(v[j]))
}

#[cfg(test)]
#[path = "firmware_tests.rs"]
mod tests;
