//! The PC-side rules' numbers ([`DriverConfig`]: motoman_driver's, or the mock's) and what
//! [`DriverConfig::validate`] refuses.

use crate::controller::PATH_START_TOLERANCE_RAD;
use crate::kinematics::{JointLimit, DOF};
use crate::motoros::driver::streaming::{DEFAULT_QUEUE_SIZE, DEFAULT_TIMEOUT_S};
use crate::motoros::driver::NotPositive;
use crate::robot::MOTOMINI_JOINT_NAMES;

/// The mock's delay from a `joint_path_command` to its points being sent (s), fitted to the
/// paper's Fig. 13: 133 points sent one trajectory each and awaited took ~100 s for 14.2 s of
/// motion, (100 - 14.2) / 133 = 0.65 s lost per point; the awaiting node's completion check
/// (servo settling until in_motion clears, 40 Hz polling) takes ~0.15 s of it.
/// [`DriverConfig::first_point_reply_timeout_s`]'s default (s): MotoROS' wake-up from energy
/// saving inside the sequence-0 handler, three 5 s waits and two 0.1 s sleeps, with margin.
pub const FIRST_POINT_REPLY_TIMEOUT_S: f64 = 16.0;
/// A first point answered later than this (s) is logged with its time: the controller woke
/// from energy saving.
pub const FIRST_POINT_SLOW_S: f64 = 0.2;
pub const FIG13_PATH_START_OVERHEAD_S: f64 = 0.5;

/// How long `stop_motion` may take at the most, whatever the link does (s): the default of
/// [`DriverConfig::stop_answer_s`].
pub const STOP_ANSWER_S: f64 = 0.9;

/// How often the first point after a `robot_enable` checks motion-ready (s): MotoROS' own
/// `MOTION_START_CHECK_PERIOD`, 50 ms (MotionServer.h).
pub const ENABLE_SETTLE_POLL_S: f64 = 0.05;

/// The PC-side rules' numbers; [`DriverConfig::motomini`] gives motoman_driver's.
#[derive(Clone, Debug, PartialEq)]
pub struct DriverConfig {
    /// `controller_joint_names`, in controller (= chain) order.
    pub joint_names: [String; DOF],
    /// URDF limits: velocity for motoman_driver's check, positions so that no point outside
    /// the limits is ever sent (not a MotoROS rule: ours).
    pub limits: [JointLimit; DOF],
    /// A streaming start point's velocities must be at most this (rad/s): PR #215's 1e-5.
    pub stream_start_velocity_tolerance_rad_s: f64,
    /// `joint_path_command`'s first point vs the current position (rad): the driver's 1e-4.
    pub path_start_tolerance_rad: f64,
    /// `joint_path_command` needs feedback at most this old (s): 1.0.
    pub max_state_age_s: f64,
    /// The streaming queue (points): 20.
    pub stream_queue_size: usize,
    /// Streaming returns to IDLE after this long without a point, queue empty (s): 3.0.
    pub stream_timeout_s: f64,
    /// Wait before resending a point MotoROS answered BUSY (s): the driver's 5 ms loop (§4.5).
    pub busy_retry_s: f64,
    /// Delay before a `joint_path_command`'s points are sent (s): 0 on a real driver; the
    /// mock sets 0.5 s to replay the paper's Fig. 13 (see `config/mock_driver.yaml`).
    pub path_start_delay_s: f64,
    /// Delay after the first failed connection attempt (s); doubles up to `reconnect_max_s`
    /// ([`Backoff`](crate::motoros::driver::link::Backoff)). A connection that stood is remade at once after its loss.
    pub reconnect_initial_s: f64,
    pub reconnect_max_s: f64,
    /// A connection attempt's bound (s): 1.0.
    pub connect_timeout_s: f64,
    /// A streamed point's reply bound (s): 0.5. MotoROS answers a point at once (BUSY
    /// included, §4.4); a reply later than this is a link fault.
    pub point_reply_timeout_s: f64,
    /// A trajectory's first point (sequence 0) reply bound (s): 16. In energy saving
    /// (`drives_powered` 0, `motion_possible` 1) MotoROS runs STOP_TRAJ_MODE, 0.1 s,
    /// START_TRAJ_MODE (servos off, servos on, motion-ready: up to three 5 s waits) and 0.1 s
    /// inside the point handler before it answers (MotionServer.c ~1146, ~2226-2243).
    pub first_point_reply_timeout_s: f64,
    /// STOP_MOTION, CHECK_MOTION_READY, STOP_TRAJ_MODE reply bound (s): 1.0 (MotoROS waits at
    /// most 20 ms in STOP_MOTION, §4.6).
    pub control_reply_timeout_s: f64,
    /// START_TRAJ_MODE's reply bound (s): 25. MotoROS resets an alarm (<= 5 s, MotionServer.c
    /// ~951), leaves energy saving (<= 5 s, ~2133), turns the servos on (<= 5 s, ~989), starts
    /// INIT_ROS and polls for motion-ready (<= 5 s, ~1042) before it answers (§3.1).
    pub enable_timeout_s: f64,
    /// After a `robot_enable`, motion-ready must hold on CHECK_MOTION_READY answers this long
    /// (s, polled every [`ENABLE_SETTLE_POLL_S`]) before the first point goes out: 0.25. A
    /// re-enable answers SUCCESS before INIT_ROS pulses OT#889, which then empties the queue and
    /// refuses points (5009) for 50 ms (Controller.c ~756-766, INIT_ROS.JBI `TIMER T=0.05`).
    pub enable_settle_s: f64,
    /// The longest the first point after a `robot_enable` waits for that (s): 5; then the
    /// trajectory is refused, naming this bound.
    pub enable_settle_timeout_s: f64,
    /// STOP_SERVOS's reply bound (s): 6 (MotoROS waits up to 5 s for servo off, §3.1).
    pub servo_reply_timeout_s: f64,
    /// `stop_motion` answers within this, whatever the link does (s): 0.9.
    pub stop_answer_s: f64,
    /// `robot_disable` also turns the servos off (STOP_SERVOS after STOP_TRAJ_MODE): false, as
    /// motoman_driver, whose `robot_disable` never sends STOP_SERVOS.
    pub disable_servos_off: bool,
}

impl DriverConfig {
    pub fn motomini(limits: [JointLimit; DOF]) -> DriverConfig {
        DriverConfig {
            joint_names: MOTOMINI_JOINT_NAMES.map(String::from),
            limits,
            stream_start_velocity_tolerance_rad_s: 1e-5,
            path_start_tolerance_rad: PATH_START_TOLERANCE_RAD,
            max_state_age_s: 1.0,
            stream_queue_size: DEFAULT_QUEUE_SIZE,
            stream_timeout_s: DEFAULT_TIMEOUT_S,
            busy_retry_s: 0.005,
            path_start_delay_s: 0.0,
            reconnect_initial_s: 0.25,
            reconnect_max_s: 4.0,
            connect_timeout_s: 1.0,
            point_reply_timeout_s: 0.5,
            first_point_reply_timeout_s: FIRST_POINT_REPLY_TIMEOUT_S,
            control_reply_timeout_s: 1.0,
            enable_timeout_s: 25.0,
            enable_settle_s: 0.25,
            enable_settle_timeout_s: 5.0,
            servo_reply_timeout_s: 6.0,
            stop_answer_s: STOP_ANSWER_S,
            disable_servos_off: false,
        }
    }

    /// The mock's: [`DriverConfig::motomini`] with the path start delay of the paper's Fig. 13
    /// ([`FIG13_PATH_START_OVERHEAD_S`]).
    pub fn mock(limits: [JointLimit; DOF]) -> DriverConfig {
        DriverConfig { path_start_delay_s: FIG13_PATH_START_OVERHEAD_S, ..DriverConfig::motomini(limits) }
    }

    /// Checks every field; Err names it.
    pub fn validate(&self) -> Result<(), DriverConfigError> {
        let mut seen = std::collections::HashSet::new();
        for n in &self.joint_names {
            if n.is_empty() || !seen.insert(n) {
                return Err(DriverConfigError::JointName { name: n.clone() });
            }
        }
        let positive = [
            ("stream_start_velocity_tolerance_rad_s", self.stream_start_velocity_tolerance_rad_s),
            ("path_start_tolerance_rad", self.path_start_tolerance_rad),
            ("max_state_age_s", self.max_state_age_s),
            ("stream_timeout_s", self.stream_timeout_s),
            ("busy_retry_s", self.busy_retry_s),
            ("reconnect_initial_s", self.reconnect_initial_s),
            ("reconnect_max_s", self.reconnect_max_s),
            ("connect_timeout_s", self.connect_timeout_s),
            ("point_reply_timeout_s", self.point_reply_timeout_s),
            ("first_point_reply_timeout_s", self.first_point_reply_timeout_s),
            ("control_reply_timeout_s", self.control_reply_timeout_s),
            ("enable_timeout_s", self.enable_timeout_s),
            ("enable_settle_s", self.enable_settle_s),
            ("enable_settle_timeout_s", self.enable_settle_timeout_s),
            ("servo_reply_timeout_s", self.servo_reply_timeout_s),
            ("stop_answer_s", self.stop_answer_s),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(NotPositive { field: name, value: v }.into());
            }
        }
        if !(self.path_start_delay_s.is_finite() && (0.0..=10.0).contains(&self.path_start_delay_s)) {
            return Err(DriverConfigError::PathStartDelay { path_start_delay_s: self.path_start_delay_s });
        }
        for (name, v, max) in [
            ("connect_timeout_s", self.connect_timeout_s, 10.0),
            ("point_reply_timeout_s", self.point_reply_timeout_s, 5.0),
            ("first_point_reply_timeout_s", self.first_point_reply_timeout_s, 60.0),
            ("control_reply_timeout_s", self.control_reply_timeout_s, 10.0),
            ("enable_timeout_s", self.enable_timeout_s, 120.0),
            ("enable_settle_s", self.enable_settle_s, 5.0),
            ("enable_settle_timeout_s", self.enable_settle_timeout_s, 60.0),
            ("servo_reply_timeout_s", self.servo_reply_timeout_s, 60.0),
            ("stop_answer_s", self.stop_answer_s, 1.0),
        ] {
            if v > max {
                return Err(DriverConfigError::TooLong { field: name, value_s: v, max_s: max });
            }
        }
        if self.enable_timeout_s < MIN_ENABLE_TIMEOUT_S {
            return Err(DriverConfigError::EnableTooShort { enable_timeout_s: self.enable_timeout_s });
        }
        if self.enable_settle_timeout_s <= self.enable_settle_s {
            return Err(DriverConfigError::SettleTimeout {
                enable_settle_s: self.enable_settle_s,
                enable_settle_timeout_s: self.enable_settle_timeout_s,
            });
        }
        if self.stream_queue_size == 0 {
            return Err(DriverConfigError::QueueSize);
        }
        Ok(())
    }
}

/// START_TRAJ_MODE's reply bound may not be shorter (s): MotoROS may wait four times 5 s
/// (alarm reset, energy saving off, servo on, motion-ready; the first three only in turn).
pub const MIN_ENABLE_TIMEOUT_S: f64 = 20.0;

/// A [`DriverConfig`] field [`DriverConfig::validate`] refuses; the message names the field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DriverConfigError {
    /// A `controller_joint_names` entry is empty or repeated.
    #[error("controller_joint_names: empty or repeated name `{name}`")]
    JointName { name: String },
    #[error(transparent)]
    NotPositive(#[from] NotPositive),
    #[error("path_start_delay_s = {path_start_delay_s} must be in [0, 10] s")]
    PathStartDelay { path_start_delay_s: f64 },
    /// A timeout or bound (s) above its maximum `max_s`.
    #[error("{field} = {value_s} s must be at most {max_s} s")]
    TooLong { field: &'static str, value_s: f64, max_s: f64 },
    #[error(
        "enable_timeout_s = {enable_timeout_s} s must be at least {min} s (START_TRAJ_MODE may take four 5 s waits on the controller)",
        min = MIN_ENABLE_TIMEOUT_S
    )]
    EnableTooShort { enable_timeout_s: f64 },
    #[error("enable_settle_timeout_s = {enable_settle_timeout_s} s must be longer than enable_settle_s = {enable_settle_s} s")]
    SettleTimeout { enable_settle_s: f64, enable_settle_timeout_s: f64 },
    #[error("stream_queue_size must be at least 1")]
    QueueSize,
}
