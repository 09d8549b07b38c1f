//! The firmware's parameters ([`FirmwareConfig`]) and MotoROS' own numbers, the fault-injection
//! modes of the motion and state ports ([`ReplyMode`], [`StatusField`]), and what
//! [`Firmware::new`](super::Firmware::new) and the validation refuse.

use crate::kinematics::{Chain, JointLimit, JointVector, DOF};
use crate::motoros::emulator::plant::{PlantConfig, PlantConfigError};
use crate::motoros::wire::simple_message::{RobotStatus, FEEDBACK_EX_GROUPS};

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
/// The longest START_TRAJ_MODE time accepted (s). MotoROS' own worst case is four 5 s waits
/// (alarm reset ~951, eco mode off ~2133, servo on ~989, motion-ready ~1042;
/// `MOTION_START_TIMEOUT` in MotionServer.h); 60 s leaves room to test a client's timeout well
/// past it.
pub const MAX_START_TRAJ_MODE_S: f64 = 60.0;
/// What sequence 0 takes when it finds energy saving on (s): MotoROS runs STOP_TRAJ_MODE, 100 ms,
/// START_TRAJ_MODE (servos off and on again, INIT_ROS restarted) and 100 ms more inside the point
/// handler (MotionServer.c `Ros_MotionServer_EnsureEcoModeIsDisabled`, ~2226-2243), about a
/// START_TRAJ_MODE from servo off. `motoros_sim --energy-saving-wake-s`.
pub const CONTROLLER_ENERGY_SAVING_WAKE_S: f64 = 1.5;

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

/// A ROBOT_STATUS field (§5), in wire order, for [`Firmware::set_wire_status`](super::Firmware::set_wire_status).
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

    pub(super) fn slot(self, s: &mut RobotStatus) -> &mut i32 {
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
    /// Idle time after which energy saving cuts the servos' power (s, finite, > 0): the arm
    /// still, the servos on, nothing starting. None: only the control port's `energy-saving on`.
    pub energy_saving_s: Option<f64>,
    /// What a sequence 0 takes when energy saving is on (s, 0..=60;
    /// [`CONTROLLER_ENERGY_SAVING_WAKE_S`]).
    pub energy_saving_wake_s: f64,
    /// From INIT_ROS' start to its `DOUT OT#(889) OFF` (s, 0..=60), after which OT#889 stays off
    /// for the job's `TIMER T=0.05` ([`INIT_ROS_TIMER_S`](super::INIT_ROS_TIMER_S)); None: the
    /// pulse is not modelled (OT#889 on as the job starts). `motoros_sim
    /// --init-ros-pulse-delay-s` ([`CONTROLLER_INIT_ROS_PULSE_DELAY_S`](super::CONTROLLER_INIT_ROS_PULSE_DELAY_S)).
    pub init_ros_pulse_delay_s: Option<f64>,
    /// Control groups the controller has (`controller->numGroup`, which `Ros_Controller_Init`
    /// also counts in `numRobot`; 1..=[`MAX_CONTROL_GROUPS`]): MOTOMAN_SELECT_TOOL accepts
    /// groups 0..this (§2.8), the state port sends one JOINT_FEEDBACK per group and, with 2 or
    /// more, a JOINT_FEEDBACK_EX (§4.8). Group 0 is the arm; every further group is an
    /// external axis ([`Self::external_axis_m`]). The MotoMINI's YRC1000micro: 1.
    pub control_groups: usize,
    /// Where each external axis (control groups 1.., one linear axis each, a track's carriage)
    /// stands (m, finite): it never moves, so its feedback is this position at speed 0.
    pub external_axis_m: f64,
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
            energy_saving_s: None,
            energy_saving_wake_s: CONTROLLER_ENERGY_SAVING_WAKE_S,
            init_ros_pulse_delay_s: None,
            control_groups: 1,
            external_axis_m: 0.0,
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
        if let Some(s) = self.energy_saving_s.filter(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(FirmwareConfigError::EnergySaving { energy_saving_s: s });
        }
        let wake = self.energy_saving_wake_s;
        if !(wake.is_finite() && (0.0..=MAX_START_TRAJ_MODE_S).contains(&wake)) {
            return Err(FirmwareConfigError::EnergySavingWake { energy_saving_wake_s: wake });
        }
        if let Some(d) =
            self.init_ros_pulse_delay_s.filter(|d| !(d.is_finite() && (0.0..=MAX_START_TRAJ_MODE_S).contains(d)))
        {
            return Err(FirmwareConfigError::InitRosPulseDelay { init_ros_pulse_delay_s: d });
        }
        if !(1..=MAX_CONTROL_GROUPS).contains(&self.control_groups) {
            return Err(FirmwareConfigError::ControlGroups { control_groups: self.control_groups });
        }
        if !self.external_axis_m.is_finite() {
            return Err(FirmwareConfigError::ExternalAxis { external_axis_m: self.external_axis_m });
        }
        Ok(())
    }

    /// Seconds of motion the increment queue holds when every entry is a whole period (segments
    /// of whole periods); 25 ms points hold 0.714 s (partial entries, `emulator::increments`).
    pub fn queue_capacity_s(&self) -> f64 {
        self.queue_increments as f64 * self.plant.interpolation_period_s
    }
}

pub(super) fn check_start_traj_mode_s(s: f64) -> Result<(), StartTrajModeError> {
    if s.is_finite() && (0.0..=MAX_START_TRAJ_MODE_S).contains(&s) {
        Ok(())
    } else {
        Err(StartTrajModeError { start_traj_mode_s: s })
    }
}

/// The most control groups simple_message carries (`MOT_MAX_GR` in SimpleMessage.h: the 4
/// blocks of JOINT_FEEDBACK_EX, §2.7).
pub const MAX_CONTROL_GROUPS: usize = FEEDBACK_EX_GROUPS;

/// The largest `queue_increments` accepted.
const MAX_QUEUE_INCREMENTS: usize = 1_000_000;

/// A vector's values in joint order (for error values: Debug prints them as a list).
pub(super) fn joint_array(v: &JointVector) -> [f64; DOF] {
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
    #[error("energy_saving_s = {energy_saving_s} must be seconds > 0")]
    EnergySaving { energy_saving_s: f64 },
    #[error("energy_saving_wake_s = {energy_saving_wake_s} must be seconds in [0, {max}]", max = MAX_START_TRAJ_MODE_S)]
    EnergySavingWake { energy_saving_wake_s: f64 },
    #[error("init_ros_pulse_delay_s = {init_ros_pulse_delay_s} must be seconds in [0, {max}]", max = MAX_START_TRAJ_MODE_S)]
    InitRosPulseDelay { init_ros_pulse_delay_s: f64 },
    #[error("control_groups = {control_groups} must be in 1..={max}", max = MAX_CONTROL_GROUPS)]
    ControlGroups { control_groups: usize },
    #[error("external_axis_m = {external_axis_m} must be a finite position (m)")]
    ExternalAxis { external_axis_m: f64 },
}

/// What [`Firmware::new`](super::Firmware::new) refuses: the configuration, or the start time or position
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
