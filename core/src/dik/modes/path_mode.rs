//! What the trajectory node's two `joint_path_command` modes share, as library code behind
//! [`PathIo`] (the driver as these modes see it: the service, `stop_motion`, the callbacks'
//! feedback, the live obstacles, the shutdown flag, the published diagnostics), so the tests
//! run the very modes against a simulated driver, as [`super::session`] does for streaming:
//! - [`super::trajectory_mode`]: the closed-loop DIK computed ahead, sent as ONE trajectory;
//! - [`super::position_mode`]: the paper's traditional route, one awaited move a data-file point.
//!
//! Shared here: the await head ([`await_head`]: the shutdown flag, then the stop rules, each
//! calling `stop_motion` once a motion was sent), the live-obstacle check of the motion still
//! to run ([`LiveCheck`]), the DONE hold ([`hold_done`]), and the typed ends of a run
//! ([`PathStop`], [`PathDone`]). Every stop is published on `~status` (its code and
//! [`PathStop`]'s text) and logged before it is returned.
//!
//! A shutdown is SIGINT/SIGTERM or the launch's death ([`crate::os::launch_watch`]: the parent
//! killed, the master gone): [`PathIo::shutdown_requested`] covers both, so both take the same
//! path: `stop_motion`, then STOPPED_SHUTDOWN.

use std::fmt;

use nalgebra::{Matrix3, Vector3};

use crate::kinematics::{IkError, JointVector};

use super::ahead::AheadError;
use super::session::{LogLevel, StatusMessage, StatusReport, SHUTDOWN_MESSAGE};
use super::status::StatusCode;
use super::supervisor::{DriverFeedback, JointSample, StatusSample};
use crate::dik::guard::{Guard, LiveUpdate, MotionBlocked};
use crate::dik::law::tracker::Measured;

/// The await loops' poll interval (s) while no new joint state has come.
pub const POLL_S: f64 = 0.005;

/// One point of a `joint_path_command` trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointPoint {
    /// `time_from_start` (s).
    pub time_s: f64,
    pub q_rad: JointVector,
    pub qdot_rad_s: JointVector,
}

/// A `joint_path_command` that was not accepted.
#[derive(Clone, Debug, PartialEq)]
pub enum SendError {
    /// The driver answered with this industrial_msgs/ServiceReturnCode (not SUCCESS, 1).
    Refused { code: i8 },
    /// The call itself failed (the service gone, the connection lost): the text of the error.
    Failed(String),
}

/// What the two path modes need from the driver (the node: the `joint_path_command` and
/// `stop_motion` services, the callbacks' feedback and live obstacles, ROS time, the shutdown
/// flag, the diagnostic topics; the tests: a simulated driver).
pub trait PathIo {
    /// Sends one trajectory (`joint_path_command`) and waits for the driver's answer.
    fn send_path(&mut self, points: &[JointPoint]) -> Result<(), SendError>;
    /// The driver's `stop_motion`: the motion in execution stops.
    fn stop_motion(&mut self);
    /// Runs `f` on the driver's feedback as the callbacks last filled it.
    fn feedback<R>(&mut self, f: impl FnOnce(&DriverFeedback) -> R) -> R;
    /// The clock of the feedback's stamps and receive times (s; ROS time in the node).
    fn now_s(&mut self) -> f64;
    /// Waits `s` seconds (the await loops' poll; the simulation advances its clock).
    fn sleep_s(&mut self, s: f64);
    /// True once SIGINT/SIGTERM came or the launch died (parent, master): stop the arm.
    fn shutdown_requested(&mut self) -> bool;
    /// At a shutdown, what brought it when the I/O knows (the driver found dead, a second
    /// launch on the master): its stop code and words. None (the default): the user's shutdown.
    fn shutdown_cause(&mut self) -> Option<(StatusCode, String)> {
        None
    }
    /// The live obstacle set, when it changed since the last call (None: unchanged).
    fn take_live(&mut self) -> Option<LiveUpdate>;
    /// A log line.
    fn log(&mut self, level: LogLevel, message: fmt::Arguments<'_>);
    /// Publishes one `~status`.
    fn status(&mut self, report: &StatusReport<'_>);
    /// Publishes `~tracking_error`, `~desired_pose` and `~actual_pose` of one measurement
    /// (`actual_rotation`: the arm's).
    fn measured(&mut self, m: &Measured, actual_rotation: &Matrix3<f64>);
    /// Publishes `~desired_pose` and `~actual_pose` alone (position mode: no reference time).
    fn poses(&mut self, stamp_s: f64, desired: (&Vector3<f64>, &Matrix3<f64>), actual: (&Vector3<f64>, &Matrix3<f64>));
}

/// Which `joint_path_command` a refusal or a failure concerns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sent {
    /// Trajectory mode's one trajectory, of this many points.
    Trajectory { points: usize },
    /// Position mode's move to this path point.
    Point(usize),
}

/// Why a path run stopped (its `~status` code is [`PathStop::code`]; the text its Display).
#[derive(Clone, Debug, PartialEq)]
pub enum PathStop {
    /// SIGINT/SIGTERM or the launch's death: `stop_motion` called (once anything was sent).
    Shutdown,
    /// A stop rule of the feedback ([`DriverFeedback::stop_reason`]: stale state, alarm,
    /// e-stop, drives off, a refusal): its code and reason.
    Feedback { code: StatusCode, why: String },
    /// No joint state to start from.
    NoJointStates,
    /// Trajectory mode: the goal not reached in the planned time plus `~goal_timeout_s`.
    GoalTimeout { after_s: f64, planned_s: f64, goal_timeout_s: f64 },
    /// Position mode: a point not reached within `~position_mode_timeout_s` plus its move.
    PointTimeout { point: usize, limit_s: f64 },
    /// The driver refused a `joint_path_command`.
    Refused { sent: Sent, code: i8 },
    /// A `joint_path_command` call failed.
    SendFailed { sent: Sent, error: String },
    /// The motion (or the rest of it) would take the arm within the margin of a sphere, or the
    /// obstacles input cannot be used safely: the guard's verdict, in the mode's words.
    Collision(String),
    /// Position mode: a path point without an IK solution.
    IkFailed { point: usize, position_m: Vector3<f64>, error: IkError },
    /// Trajectory mode: the trajectory computed ahead failed.
    Computed(AheadError),
}

impl PathStop {
    /// The `~status` code of the stop.
    pub fn code(&self) -> StatusCode {
        match self {
            PathStop::Shutdown => StatusCode::StoppedShutdown,
            PathStop::Feedback { code, .. } => *code,
            PathStop::Refused { sent: Sent::Trajectory { .. }, .. } => StatusCode::StoppedRefused,
            PathStop::Collision(_) => StatusCode::StoppedCollision,
            PathStop::NoJointStates
            | PathStop::GoalTimeout { .. }
            | PathStop::PointTimeout { .. }
            | PathStop::Refused { .. }
            | PathStop::SendFailed { .. }
            | PathStop::IkFailed { .. }
            | PathStop::Computed(_) => StatusCode::StoppedFault,
        }
    }
}

impl fmt::Display for PathStop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PathStop::Shutdown => f.write_str(SHUTDOWN_MESSAGE),
            PathStop::Feedback { why, .. } => f.write_str(why),
            PathStop::NoJointStates => f.write_str("no joint_states"),
            PathStop::GoalTimeout { after_s, planned_s, goal_timeout_s } => write!(
                f,
                "goal not reached {after_s:.1} s after the joint_path_command ({planned_s:.3} s planned + ~goal_timeout_s {goal_timeout_s} s)"
            ),
            PathStop::PointTimeout { point, limit_s } => {
                write!(f, "path point {point} not reached within {limit_s:.1} s")
            }
            PathStop::Refused { sent: Sent::Trajectory { points }, code } => {
                write!(f, "joint_path_command refused the trajectory of {points} points (code {code})")
            }
            PathStop::Refused { sent: Sent::Point(i), code } => {
                write!(f, "joint_path_command refused point {i} (code {code})")
            }
            PathStop::SendFailed { sent: Sent::Trajectory { .. }, error } => write!(f, "joint_path_command: {error}"),
            PathStop::SendFailed { sent: Sent::Point(i), error } => {
                write!(f, "joint_path_command point {i}: {error}")
            }
            PathStop::Collision(why) => f.write_str(why),
            PathStop::IkFailed { point, position_m: p, error } => {
                write!(f, "path point {point} ({:.4}, {:.4}, {:.4}): IK failed: {error}", p.x, p.y, p.z)
            }
            PathStop::Computed(e) => write!(f, "the trajectory computed ahead failed: {e}"),
        }
    }
}

/// How a path run reached its goal (the figures it logged).
#[derive(Clone, Debug, PartialEq)]
pub enum PathDone {
    /// Trajectory mode: the motion's onset after the command was accepted (s; None: no onset
    /// seen, the arm was at the goal), the goal seen that long after it (s), the planned
    /// trajectory's duration (s) and the final distance to the goal (m).
    Trajectory { onset_after_s: Option<f64>, done_after_s: f64, planned_s: f64, final_error_m: f64 },
    /// Position mode: the points of the path, the time they took and the planned time (s).
    Position { points: usize, total_s: f64, planned_s: f64 },
}

impl PathDone {
    /// The DONE message of the mode.
    pub fn message(&self) -> &'static str {
        match self {
            PathDone::Trajectory { .. } => "goal reached (trajectory mode)",
            PathDone::Position { .. } => "goal reached (position mode)",
        }
    }
}

/// Publishes the stopped `~status` of `code` with `message` (velocity scale 0).
pub fn publish_stopped(io: &mut impl PathIo, code: StatusCode, message: &str) {
    io.status(&StatusReport::stopped(code, StatusMessage::Text(message), 0.0, None));
}

/// Ends a run on `stop`: `stop_motion` first when a motion was sent (`moving`), the reason
/// logged, its `~status` published. Returns `stop` for the caller to return.
pub fn halt(io: &mut impl PathIo, stop: PathStop, moving: bool) -> PathStop {
    let why = stop.to_string();
    if moving {
        io.stop_motion();
        io.log(LogLevel::Error, format_args!("stopping the arm: {why}: stop_motion called"));
    } else {
        io.log(LogLevel::Error, format_args!("{why}"));
    }
    publish_stopped(io, stop.code(), &why);
    stop
}

/// The stop of a shutdown: [`PathStop::Shutdown`], or the feedback stop of its cause when the
/// I/O knows one ([`PathIo::shutdown_cause`]).
pub fn shutdown_stop(io: &mut impl PathIo) -> PathStop {
    match io.shutdown_cause() {
        Some((code, why)) => PathStop::Feedback { code, why },
        None => PathStop::Shutdown,
    }
}

/// The await head of both modes, every poll: a shutdown (signal or the launch's death), then
/// the stop rules of the feedback ([`DriverFeedback::stop_reason`] with `stale_state_s`),
/// each ending the run through [`halt`] (`stop_motion` when `moving`). Else the latest joint
/// sample and `robot_status`.
pub fn await_head(
    io: &mut impl PathIo,
    stale_state_s: f64,
    moving: bool,
) -> Result<(JointSample, Option<StatusSample>), PathStop> {
    if io.shutdown_requested() {
        let stop = shutdown_stop(io);
        return Err(halt(io, stop, moving));
    }
    let now_s = io.now_s();
    let (check, joint, status) = io.feedback(|f| (f.stop_reason(now_s, stale_state_s), f.joint, f.status));
    if let Some((code, why)) = check {
        return Err(halt(io, PathStop::Feedback { code, why }, moving));
    }
    match joint {
        Some(j) => Ok((j, status)),
        None => Err(halt(io, PathStop::NoJointStates, moving)),
    }
}

/// The live obstacles against the motion a path mode has sent or is about to send: each one
/// judged where it can be over the window a motion judged now runs before a stop takes effect
/// ([`Guard::place_live_over`] from now for `window_s`, with its estimated velocity; one of
/// unknown motion grown at the largest believable speed), not where its last message put it,
/// so an obstacle moving onto the motion stops it that much earlier.
pub struct LiveCheck {
    guard: Guard,
    window_s: f64,
}

impl LiveCheck {
    /// `guard`: the scene's obstacles and the live ones known when the run starts; `window_s`:
    /// how long (s) a motion judged now runs before a stop takes effect
    /// ([`GuardConfig::command_window_s`](crate::dik::guard::GuardConfig::command_window_s) of
    /// the delay and the period in use).
    pub fn new(guard: Guard, window_s: f64) -> LiveCheck {
        LiveCheck { guard, window_s }
    }

    pub fn guard(&self) -> &Guard {
        &self.guard
    }

    /// Takes a new live set, if any; true when it changed.
    pub fn update(&mut self, io: &mut impl PathIo) -> bool {
        let Some(live) = io.take_live() else { return false };
        if let Err(e) = self.guard.apply_update(live) {
            io.log(LogLevel::Error, format_args!("obstacles: {e}: holding the arm until a usable message"));
        }
        true
    }

    /// The live obstacles placed over the window from now.
    fn place(&mut self, io: &mut impl PathIo) {
        let now_s = io.now_s();
        self.guard.place_live_over(now_s, now_s + self.window_s);
    }

    /// `path` (joint configurations, continuous between them) against every obstacle known now,
    /// the live ones placed over the window from now.
    pub fn check(&mut self, io: &mut impl PathIo, path: &[JointVector]) -> Result<f64, MotionBlocked> {
        self.update(io);
        self.place(io);
        self.guard.check_motion(path)
    }

    /// The joint path still to run (`rest()`, from where the arm is) against the live obstacles
    /// placed over the window from now, after a new live set and, while a live obstacle moves,
    /// every call (where it can be changes with time); `Some(why)` when it would take a link
    /// within the margin or the input holds the arm. Allocates only when it checks.
    pub fn blocks(&mut self, io: &mut impl PathIo, rest: impl FnOnce() -> Vec<JointVector>) -> Option<String> {
        if !self.update(io) && !self.guard.has_moving_live() {
            return None;
        }
        self.place(io);
        match self.guard.check_motion(&rest()) {
            Ok(_) => None,
            Err(MotionBlocked::Hold(why)) => {
                Some(format!("the obstacles input cannot be used safely ({why}): the motion cannot go on"))
            }
            Err(MotionBlocked::Collision(c)) => {
                let i = c.collision.obstacle;
                let motion = self.guard.obstacle_motion(i);
                Some(match self.guard.unknown_motion_of(i) {
                    Some(note) => format!("a live sphere blocks the motion still to run: {c}; {note}"),
                    None if motion.is_moving() => format!(
                        "a live sphere blocks the motion still to run: {c} (moving at {:.3} m/s: judged where it can be over the next {:.3} s)",
                        motion.speed_m_s(),
                        self.window_s
                    ),
                    None => format!("a live sphere blocks the motion still to run: {c}"),
                })
            }
        }
    }
}

/// After the goal without `~exit_when_done`: DONE with `message` every `period_s` until a
/// shutdown (signal or the launch's death), which publishes STOPPED_SHUTDOWN and returns.
pub fn hold_done(io: &mut impl PathIo, period_s: f64, message: &str) -> PathStop {
    loop {
        if io.shutdown_requested() {
            publish_stopped(io, StatusCode::StoppedShutdown, SHUTDOWN_MESSAGE);
            return PathStop::Shutdown;
        }
        publish_stopped(io, StatusCode::Done, message);
        io.sleep_s(period_s);
    }
}
