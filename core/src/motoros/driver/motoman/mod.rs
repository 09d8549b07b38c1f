//! # The PC-side MotoROS driver, ROS-free
//!
//! What motoman_driver's nodes do between ROS and the controller, over any [`MotionLink`]
//! (TCP to a YRC1000micro, the emulator on loopback, or the in-process firmware):
//!
//! - `robot_enable` = START_TRAJ_MODE (its reply awaited up to `enable_timeout_s`, 25 s:
//!   MotoROS may wait four times 5 s; the first point after it waits for a stable motion-ready,
//!   [`settle`]), `robot_disable` = STOP_MOTION then STOP_TRAJ_MODE
//!   exactly as motoman_driver (STOP_SERVOS only with `disable_servos_off`), shutdown =
//!   STOP_MOTION then STOP_TRAJ_MODE ([`Driver::shutdown`]), `stop_motion` = STOP_MOTION,
//!   answered within `stop_answer_s` whatever the link does (fact sheet §4.1, §4.6);
//! - `joint_path_command`: motoman_driver's validation (positions and velocities for every
//!   point, |velocity| within the URDF limit, increasing time, start within 1e-4 rad of the
//!   current position), the motion between points as the controller would play it
//!   ([`check_segment`](super::trajectory::check_segment)), CHECK_MOTION_READY, then every point
//!   as JOINT_TRAJ_PT_FULL;
//! - `joint_command` point streaming with the ROS-side rules of the point-streaming patch
//!   (motoman PR #215): IDLE until a zero-velocity start point, strictly increasing time, a
//!   queue of at most 20 points, 3.0 s without a point (queue empty) back to IDLE, an empty
//!   message stops; a point whose velocity, or the motion to it from the point before, the
//!   controller would refuse ([`check_segment`](super::trajectory::check_segment)) stops the
//!   stream before it is sent;
//! - each point is sent and its 2002 reply awaited; BUSY resends the same point after
//!   `busy_retry_s` (§4.4, §4.5); any other result than SUCCESS or BUSY stops the stream and
//!   becomes a [`Refusal`] with the result's and subcode's names (a 3011 from a real
//!   controller included, which `robot_status` never shows, §3.5);
//! - the link (docs/motoros-driver.md): STOP_MOTION is the first message on every motion
//!   connection, the first one included, and must be answered SUCCESS before the connection
//!   is used (MotoROS keeps its queue over a closed connection and a new one plays it, §1.1);
//!   every reply must be a MOTOMAN_MOTION_REPLY (2002, comm 3, reply 1) within its bound
//!   (`point_reply_timeout_s` 0.5 s for a point): anything else is a link fault, named with
//!   address, port, bytes and what was expected, which ends the stream, closes the connection
//!   and sends STOP_MOTION on a fresh one; reconnects back off ([`Backoff`]: a connection lost
//!   at once counts as a failure) and their log lines are rate-limited; a stream that was
//!   running when the link went down is never resumed.
//!
//! Threads: ROS callbacks call the command methods; one sender thread calls [`Driver::pump`]
//! in a loop; the state thread calls [`Driver::on_feedback`]. Every method takes `now_s`, so
//! tests drive the driver in simulated time without threads.
//!
//! | module | one idea |
//! |---|---|
//! | [`config`] | the PC-side rules' numbers ([`DriverConfig`]) and what their validation refuses |
//! | [`outcome`] | what the driver reports: a command's [`Outcome`], a [`Refusal`], the [`DriverEvent`]s, what a [`Pump`] did |
//! | [`connection`] | the link's life: connecting (STOP_MOTION first), checked requests and their faults, losing it |
//! | [`control`] | the control commands: enable, disable, shutdown, `stop_motion` |
//! | [`stream`] | `joint_command`: one point checked and streamed (PR #215) |
//! | [`path`] | `joint_path_command`: a whole trajectory validated and queued |
//! | [`pump`] | the sender: the next point, its JOINT_TRAJ_PT_FULL, its reply (SUCCESS, BUSY, refused) |
//! | [`settle`] | after `robot_enable`, the first point waits for a stable motion-ready (INIT_ROS' OT#889 pulse) |

use std::collections::VecDeque;
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;

use crate::controller::robot_status_fault;
use crate::kinematics::JointVector;

use super::link::{Backoff, LinkError, LogLimiter, MotionLink};
use super::streaming::{PointStreamer, StreamState};
use super::trajectory::JointPoint;
use crate::motoros::wire::simple_message::{Body, Command, Message, MotionCtrl, RobotStatus};

mod config;
mod connection;
mod control;
mod outcome;
mod path;
mod pump;
mod settle;
mod stream;

pub use config::{
    DriverConfig, DriverConfigError, ENABLE_SETTLE_POLL_S, FIG13_PATH_START_OVERHEAD_S, FIRST_POINT_REPLY_TIMEOUT_S,
    MIN_ENABLE_TIMEOUT_S, STOP_ANSWER_S,
};
pub use control::SHUTDOWN_RETRY_S;
pub use outcome::{DriverEvent, Outcome, Pump, Refusal, LINK_FAULT_RESULT};
pub use pump::point_message;

/// How often an idle motion link is checked for a connection the controller closed (s).
pub const LIVENESS_PERIOD_S: f64 = 0.1;

/// Makes a new motion link within the given connect timeout (a TCP connection, or the
/// in-process firmware).
pub type Connector = Box<dyn FnMut(Duration) -> Result<Box<dyn MotionLink>, LinkError> + Send>;

/// What a request on the motion link is, for messages (no allocation per point).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Request {
    /// A MOTION_CTRL command (its name, with context).
    Control(&'static str),
    /// The STOP_MOTION that begins every connection.
    FirstStop,
    /// A JOINT_TRAJ_PT_FULL of a stream or path.
    Point { route: &'static str, sequence: i32 },
}

impl std::fmt::Display for Request {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Request::Control(name) => f.write_str(name),
            Request::FirstStop => f.write_str("STOP_MOTION (the first message on a new motion connection)"),
            Request::Point { route, sequence } => write!(f, "JOINT_TRAJ_PT_FULL sequence {sequence} ({route})"),
        }
    }
}

/// Seconds rounded to the millisecond, for messages (0.9, not 0.899998758).
fn ms_rounded(s: f64) -> f64 {
    (s * 1000.0).round() / 1000.0
}

/// A MOTION_CTRL request as motoman_driver sends it.
fn ctrl(command: Command) -> Message {
    Message::request(Body::MotionCtrl(MotionCtrl::new(command)))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Route {
    Idle,
    /// `joint_command` streaming (the PR #215 state machine is in `streamer`).
    Stream,
    /// A `joint_path_command` being sent point by point.
    Path,
}

struct State {
    route: Route,
    streamer: PointStreamer,
    /// The start point of a stream, sent as sequence 0 before the queued points.
    stream_start: Option<JointPoint>,
    path: VecDeque<JointPoint>,
    /// `joint_path_command` points are held until this time (s).
    path_not_before_s: f64,
    /// Sequence number of the next point.
    sequence: i32,
    /// A point answered BUSY, to resend: (sequence, point, not before time s).
    busy: Option<(i32, JointPoint, f64)>,
    /// Bumped by every stop, so a reply to a point sent before a stop is not acted on.
    epoch: u64,
    /// Latest feedback position (rad) and its receive time (s).
    feedback: Option<(JointVector, f64)>,
    /// True once a connection is made and its STOP_MOTION confirmed.
    link_up: bool,
    /// Last time an idle link was checked for EOF (s).
    alive_checked_s: f64,
    backoff: Backoff,
    /// Rate limit of the LinkDown lines.
    link_log: LogLimiter,
    last_link_error: Option<String>,
    /// A STOP_MOTION asked for that could not be sent yet: it goes out before any other request.
    stop_pending: bool,
    /// What the motion link carries now (`START_TRAJ_MODE`), for `stop_motion`'s answer.
    link_busy: Option<Request>,
    /// The latest ROBOT_STATUS said the arm moves (in_motion 1).
    in_motion: bool,
    /// Rate limit of the StatusInvalid lines.
    status_log: LogLimiter,
    events: Vec<DriverEvent>,
    /// Number of `joint_path_command`s accepted so far: the serial of the latest path.
    path_serial: u64,
    /// The latest refusal of a `joint_path_command` point, with its path's serial.
    path_refusal: Option<(u64, Refusal)>,
    /// After a `robot_enable`: the first point waits for a stable motion-ready ([`settle`]).
    settle: Option<settle::Settle>,
}

/// The driver: rules, queue and link. Shared between threads by reference (`Arc<Driver>`).
pub struct Driver {
    config: DriverConfig,
    state: Mutex<State>,
    link: Mutex<Option<Box<dyn MotionLink>>>,
    connector: Mutex<Connector>,
    /// Where the connector connects, for messages.
    peer: String,
}

impl Driver {
    /// A driver that connects through `connector` (the first attempt at the first
    /// [`Driver::pump`] or command). `peer` names the controller's motion port for messages.
    pub fn new(
        config: DriverConfig,
        peer: impl Into<String>,
        connector: Connector,
    ) -> Result<Driver, DriverConfigError> {
        config.validate()?;
        let streamer = PointStreamer::new(config.stream_queue_size, config.stream_timeout_s);
        let backoff = Backoff::new(config.reconnect_initial_s, config.reconnect_max_s);
        Ok(Driver {
            state: Mutex::new(State {
                route: Route::Idle,
                streamer,
                stream_start: None,
                path: VecDeque::new(),
                path_not_before_s: 0.0,
                sequence: 0,
                busy: None,
                epoch: 0,
                feedback: None,
                link_up: false,
                alive_checked_s: f64::NEG_INFINITY,
                backoff,
                link_log: LogLimiter::new(),
                last_link_error: None,
                stop_pending: false,
                link_busy: None,
                in_motion: false,
                status_log: LogLimiter::new(),
                events: Vec::new(),
                path_serial: 0,
                path_refusal: None,
                settle: None,
            }),
            config,
            link: Mutex::new(None),
            connector: Mutex::new(connector),
            peer: peer.into(),
        })
    }

    pub fn config(&self) -> &DriverConfig {
        &self.config
    }
    pub fn peer(&self) -> &str {
        &self.peer
    }

    fn state(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Events since the last call, oldest first.
    pub fn take_events(&self) -> Vec<DriverEvent> {
        std::mem::take(&mut self.state().events)
    }

    /// True while the motion link is up.
    pub fn is_connected(&self) -> bool {
        self.state().link_up
    }

    /// True while the next trajectory's first point waits for a stable motion-ready after a
    /// `robot_enable` ([`settle`]).
    pub fn is_settling(&self) -> bool {
        self.state().settle.is_some()
    }

    /// True while a stream or a path is being sent.
    pub fn is_streaming(&self) -> bool {
        self.state().route != Route::Idle
    }

    /// The streaming state of `joint_command` (IDLE or streaming).
    pub fn stream_state(&self) -> StreamState {
        let s = self.state();
        if s.route == Route::Stream {
            s.streamer.state()
        } else {
            StreamState::Idle
        }
    }

    /// The latest JOINT_FEEDBACK position (controller order, rad) and its receive time (s).
    pub fn latest_feedback(&self) -> Option<(JointVector, f64)> {
        self.state().feedback
    }

    /// The serial of the latest accepted `joint_path_command` (0: none yet), for
    /// [`Driver::path_refusal`].
    pub fn path_serial(&self) -> u64 {
        self.state().path_serial
    }

    /// The controller's refusal of a point of path `serial` (the [`DriverEvent::Refused`] that
    /// ended it), if there was one.
    pub fn path_refusal(&self, serial: u64) -> Option<Refusal> {
        match &self.state().path_refusal {
            Some((n, r)) if *n == serial => Some(r.clone()),
            _ => None,
        }
    }

    /// A JOINT_FEEDBACK position arrived (controller order, rad) at `now_s`.
    pub fn on_feedback(&self, now_s: f64, q: JointVector) {
        self.state().feedback = Some((q, now_s));
    }

    /// A ROBOT_STATUS from the state port `peer` at `now_s`: a value outside its enum (or
    /// UNKNOWN where one is needed, [`robot_status_fault`]) is logged naming port, field and
    /// value ([`DriverEvent::StatusInvalid`], rate-limited) and ends what is streaming, with
    /// STOP_MOTION: nothing moves whose state cannot be judged.
    pub fn on_status(&self, now_s: f64, peer: &str, st: &RobotStatus) {
        let fault = robot_status_fault(st.e_stopped, st.in_error, st.drives_powered, st.motion_possible, st.in_motion);
        let stop = {
            let mut s = self.state();
            s.in_motion = st.in_motion == 1;
            match fault {
                None => {
                    s.status_log.reset();
                    false
                }
                Some(f) => {
                    let text = format!("ROBOT_STATUS from {peer}: {f}");
                    if let Some(line) = s.status_log.admit(now_s, &text) {
                        s.events.push(DriverEvent::StatusInvalid(line));
                    }
                    self.interrupt(&mut s, &text)
                }
            }
        };
        if stop {
            let _ = self.stop_motion(now_s);
        }
    }

    /// The state link is gone: what is streaming is stopped (STOP_MOTION while the motion
    /// link is alive), since nothing may move that nobody watches.
    pub fn on_state_lost(&self, now_s: f64, why: &str) {
        let stop = {
            let mut s = self.state();
            let text = format!("state connection lost ({why})");
            let stop = self.interrupt(&mut s, &text);
            s.in_motion = false;
            stop
        };
        if stop {
            let _ = self.stop_motion(now_s);
        }
    }

    /// Ends what runs (a stream, a path, or motion the controller still executes) because of
    /// `why`: [`DriverEvent::Interrupted`] and [`DriverEvent::StreamEnded`]. True if something
    /// was running or moving.
    fn interrupt(&self, s: &mut State, why: &str) -> bool {
        self.interrupt_point(s, why, None)
    }

    /// [`Driver::interrupt`], where `failed_point` (route, sequence) is a point whose request
    /// failed on the link: that point belonged to a motion, so it is reported as interrupted
    /// even when its stream ended while it was on the wire (e.g. by a full queue while the
    /// link waited for the reply).
    fn interrupt_point(&self, s: &mut State, why: &str, failed_point: Option<(&'static str, i32)>) -> bool {
        let (request, running) = match s.route {
            Route::Stream => ("joint_command point", true),
            Route::Path => ("joint_path_command point", true),
            Route::Idle => ("motion", false),
        };
        if !(running || s.in_motion || failed_point.is_some()) {
            return false;
        }
        let (request, sequence) = match failed_point {
            Some((route, sequence)) if !running => (route, sequence),
            _ => (request, s.sequence.max(0)),
        };
        s.events.push(DriverEvent::Interrupted { request: request.into(), sequence, text: why.to_string() });
        if running {
            Self::clear_routes(s);
            s.events.push(DriverEvent::StreamEnded(format!("streaming stopped: {why}")));
        }
        true
    }
}

#[cfg(test)]
#[path = "motoman_tests.rs"]
mod tests;
