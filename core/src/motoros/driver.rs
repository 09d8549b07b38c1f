//! # The PC-side MotoROS driver, ROS-free
//!
//! What motoman_driver's nodes do between ROS and the controller, over any [`MotionLink`]
//! (TCP to a YRC1000micro, the emulator on loopback, or the in-process firmware):
//!
//! - `robot_enable` = START_TRAJ_MODE, `robot_disable` = STOP_MOTION, STOP_TRAJ_MODE, STOP_SERVOS,
//!   `stop_motion` = STOP_MOTION (fact sheet §4.1, §4.6);
//! - `joint_path_command`: motoman_driver's validation (positions and velocities for every
//!   point, |velocity| within the URDF limit, increasing time, start within 1e-4 rad of the
//!   current position), CHECK_MOTION_READY, then every point as JOINT_TRAJ_PT_FULL;
//! - `joint_command` point streaming with the ROS-side rules of the point-streaming patch
//!   (motoman PR #215): IDLE until a zero-velocity start point, strictly increasing time, a
//!   queue of at most 20 points, 3.0 s without a point (queue empty) back to IDLE, an empty
//!   message stops;
//! - each point is sent and its 2002 reply awaited; BUSY resends the same point after
//!   `busy_retry_s` (§4.4, §4.5); any other result than SUCCESS or BUSY stops the stream and
//!   becomes a [`Refusal`] with the result's and subcode's names (a 3011 from a real
//!   controller included, which `robot_status` never shows, §3.5);
//! - the link: lost or refused connections come back as errors naming address and port; the
//!   driver reconnects with back-off through its [`Connector`], and never sends a point of a
//!   stream that was running when the link went down.
//!
//! Threads: ROS callbacks call the command methods; one sender thread calls [`Driver::pump`]
//! in a loop; the state thread calls [`Driver::on_feedback`]. Every method takes `now_s`, so
//! tests drive the driver in simulated time without threads.

use std::collections::VecDeque;
use std::sync::{Mutex, MutexGuard};

use crate::kinematics::{JointLimit, JointVector, DOF};

use super::link::{LinkError, MotionLink};
use super::simple_message::{
    describe_result, valid_fields, Body, Command, JointTrajPtFull, Message, MotionCtrl, MotionReply, ResultCode,
    WIRE_JOINTS,
};
use super::streaming::{PointStreamer, StreamState, DEFAULT_QUEUE_SIZE, DEFAULT_TIMEOUT_S};
use super::trajectory::{joint_order, limit_violation, reorder, validate_path, JointPoint, Trajectory};
use crate::robot::MOTOMINI_JOINT_NAMES;

/// The mock's delay from a `joint_path_command` to its points being sent (s), fitted to the
/// paper's Fig. 13: 133 points sent one trajectory each and awaited took ~100 s for 14.2 s of
/// motion, (100 - 14.2) / 133 = 0.65 s lost per point; the awaiting node's completion check
/// (servo settling until in_motion clears, 40 Hz polling) takes ~0.15 s of it.
pub const FIG13_PATH_START_OVERHEAD_S: f64 = 0.5;

/// motoman_driver's check of a trajectory's first point against `joint_states` (rad).
pub const PATH_START_TOLERANCE_RAD: f64 = 1e-4;

/// How often an idle motion link is checked for a connection the controller closed (s).
pub const LIVENESS_PERIOD_S: f64 = 0.1;

/// Makes a new motion link (a TCP connection, or the in-process firmware).
pub type Connector = Box<dyn FnMut() -> Result<Box<dyn MotionLink>, LinkError> + Send>;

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
    /// First reconnect attempt after a lost link (s); doubles up to `reconnect_max_s`.
    pub reconnect_initial_s: f64,
    pub reconnect_max_s: f64,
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
        }
    }

    /// The mock's: [`DriverConfig::motomini`] with the path start delay of the paper's Fig. 13
    /// ([`FIG13_PATH_START_OVERHEAD_S`]).
    pub fn mock(limits: [JointLimit; DOF]) -> DriverConfig {
        DriverConfig { path_start_delay_s: FIG13_PATH_START_OVERHEAD_S, ..DriverConfig::motomini(limits) }
    }

    /// Checks every field; Err names it.
    pub fn validate(&self) -> Result<(), String> {
        let mut seen = std::collections::HashSet::new();
        for n in &self.joint_names {
            if n.is_empty() || !seen.insert(n) {
                return Err(format!("controller_joint_names: empty or repeated name `{n}`"));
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
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v} must be a positive number"));
            }
        }
        if !(self.path_start_delay_s.is_finite() && (0.0..=10.0).contains(&self.path_start_delay_s)) {
            return Err(format!("path_start_delay_s = {} must be in [0, 10] s", self.path_start_delay_s));
        }
        if self.stream_queue_size == 0 {
            return Err("stream_queue_size must be at least 1".into());
        }
        Ok(())
    }
}

/// What became of a command from ROS.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Taken (queued, started, stopped as asked).
    Accepted(String),
    /// Taken as a stop: the running motion was stopped because of this message.
    Stopped(String),
    /// Refused by the PC-side rules or by the controller; nothing of it was sent / moved.
    Rejected(String),
}

impl Outcome {
    pub fn is_accepted(&self) -> bool {
        matches!(self, Outcome::Accepted(_))
    }
    pub fn message(&self) -> &str {
        match self {
            Outcome::Accepted(m) | Outcome::Stopped(m) | Outcome::Rejected(m) => m,
        }
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Outcome::Accepted(m) => write!(f, "ACCEPTED: {m}"),
            Outcome::Stopped(m) => write!(f, "STOPPED: {m}"),
            Outcome::Rejected(m) => write!(f, "REJECTED: {m}"),
        }
    }
}

/// A request MotoROS answered with a result other than SUCCESS or BUSY.
#[derive(Clone, Debug, PartialEq)]
pub struct Refusal {
    /// What was refused: `joint_command point`, `joint_path_command point`, `START_TRAJ_MODE`, ...
    pub request: String,
    /// The point's sequence number (-1 for a control command).
    pub sequence: i32,
    pub result: ResultCode,
    pub subcode: i32,
    /// [`describe_result`]: `INVALID (3) / 3011 DATA_START_POS: Trajectory start position ...`.
    pub text: String,
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.sequence >= 0 {
            write!(f, "MotoROS refused {} {}: {}", self.request, self.sequence, self.text)
        } else {
            write!(f, "MotoROS refused {}: {}", self.request, self.text)
        }
    }
}

/// Something the node must publish or log.
#[derive(Clone, Debug, PartialEq)]
pub enum DriverEvent {
    /// A point or command refused by the controller (published on `motion_refused`).
    Refused(Refusal),
    /// The motion link was lost (or could not be made); the text names address and port.
    LinkDown(String),
    /// The motion link is up (again).
    LinkUp(String),
    /// A stream or path ended other than by its last point (timeout, stop, lost link).
    StreamEnded(String),
}

/// What one [`Driver::pump`] did.
#[derive(Clone, Debug, PartialEq)]
pub enum Pump {
    /// Nothing to send; call again after about `busy_retry_s`.
    Idle,
    /// A point was accepted (SUCCESS).
    Sent,
    /// MotoROS answered BUSY: resend after `busy_retry_s`.
    Busy,
    /// A point was refused: streaming stopped.
    Refused,
    /// No link: the next reconnect attempt is due at this time (s).
    Disconnected,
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
    link_up: bool,
    /// Last time an idle link was checked for EOF (s).
    alive_checked_s: f64,
    next_connect_s: f64,
    backoff_s: f64,
    last_link_error: Option<String>,
    events: Vec<DriverEvent>,
    /// Number of `joint_path_command`s accepted so far: the serial of the latest path.
    path_serial: u64,
    /// The latest refusal of a `joint_path_command` point, with its path's serial.
    path_refusal: Option<(u64, Refusal)>,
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
    pub fn new(config: DriverConfig, peer: impl Into<String>, connector: Connector) -> Result<Driver, String> {
        config.validate()?;
        let streamer = PointStreamer::new(config.stream_queue_size, config.stream_timeout_s);
        let backoff_s = config.reconnect_initial_s;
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
                next_connect_s: f64::NEG_INFINITY,
                backoff_s,
                last_link_error: None,
                events: Vec::new(),
                path_serial: 0,
                path_refusal: None,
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

    /// The state link is gone: what is streaming is stopped (STOP_MOTION while the motion
    /// link is alive), since nothing may move that nobody watches.
    pub fn on_state_lost(&self, now_s: f64, why: &str) {
        let was = self.stop_routes(Some(&format!("state connection lost ({why})")));
        if was {
            let _ = self.control(now_s, Command::STOP_MOTION, "STOP_MOTION");
        }
    }

    // ----- the link -----

    /// Makes the link if it is down and the back-off allows. Returns true when it is up.
    pub fn ensure_connected(&self, now_s: f64) -> bool {
        {
            let s = self.state();
            if s.link_up {
                return true;
            }
            if now_s < s.next_connect_s {
                return false;
            }
        }
        let attempt = (self.connector.lock().unwrap_or_else(|p| p.into_inner()))();
        let mut s = self.state();
        match attempt {
            Ok(link) => {
                *self.link.lock().unwrap_or_else(|p| p.into_inner()) = Some(link);
                s.link_up = true;
                s.backoff_s = self.config.reconnect_initial_s;
                s.last_link_error = None;
                s.events.push(DriverEvent::LinkUp(format!("connected to {}", self.peer)));
                true
            }
            Err(e) => {
                let text = e.to_string();
                s.next_connect_s = now_s + s.backoff_s;
                s.backoff_s = (s.backoff_s * 2.0).min(self.config.reconnect_max_s);
                if s.last_link_error.as_deref() != Some(text.as_str()) {
                    s.events.push(DriverEvent::LinkDown(format!(
                        "{text}; retrying every {} s at most",
                        self.config.reconnect_max_s
                    )));
                }
                s.last_link_error = Some(text);
                false
            }
        }
    }

    /// Whether the link stands, asked without sending anything ([`MotionLink::is_alive`]).
    fn link_alive(&self) -> bool {
        self.link.lock().unwrap_or_else(|p| p.into_inner()).as_mut().map(|l| l.is_alive()).unwrap_or(false)
    }

    /// Drops the link after an error: the stream that was running is ended for good.
    fn link_failed(&self, now_s: f64, e: &LinkError) {
        *self.link.lock().unwrap_or_else(|p| p.into_inner()) = None;
        let mut s = self.state();
        s.link_up = false;
        s.next_connect_s = now_s + s.backoff_s;
        let text = e.to_string();
        s.events.push(DriverEvent::LinkDown(text.clone()));
        s.last_link_error = Some(text.clone());
        if s.route != Route::Idle {
            Self::clear_routes(&mut s);
            s.events.push(DriverEvent::StreamEnded(format!("motion link lost while streaming: {text}")));
        }
    }

    /// One request/reply on the motion link. Err: the text for the caller (link down).
    fn exchange(&self, now_s: f64, request: &Message) -> Result<Message, String> {
        if !self.state().link_up {
            // A request (a service call, a point) tries at once, whatever the back-off of the
            // background attempts says: the controller may have come up meanwhile.
            self.state().next_connect_s = f64::NEG_INFINITY;
        }
        if !self.ensure_connected(now_s) {
            let why = self.state().last_link_error.clone().unwrap_or_else(|| "not connected".into());
            return Err(format!("no connection to the controller at {}: {why}", self.peer));
        }
        let result = {
            let mut link = self.link.lock().unwrap_or_else(|p| p.into_inner());
            match link.as_mut() {
                Some(l) => l.exchange(request),
                None => Err(LinkError::Closed { peer: self.peer.clone() }),
            }
        };
        match result {
            Ok(m) => Ok(m),
            Err(e) => {
                if e.is_disconnect() {
                    self.link_failed(now_s, &e);
                }
                Err(e.to_string())
            }
        }
    }

    /// A MOTION_CTRL command; Ok(reply) whatever its result.
    fn control(&self, now_s: f64, command: Command, name: &str) -> Result<MotionReply, String> {
        let reply = self.exchange(now_s, &Message::request(Body::MotionCtrl(MotionCtrl::new(command))))?;
        match reply.body {
            Body::MotionReply(r) => Ok(r),
            other => Err(format!(
                "{name}: the controller answered with message type {} instead of a motion reply",
                other.msg_type()
            )),
        }
    }

    // ----- services -----

    /// `robot_enable`: START_TRAJ_MODE. (success, message naming any NOT_READY subcode).
    pub fn enable(&self, now_s: f64) -> (bool, String) {
        match self.control(now_s, Command::START_TRAJ_MODE, "START_TRAJ_MODE") {
            Ok(r) if r.result == ResultCode::SUCCESS => (true, "Motoman robot was successfully enabled.".into()),
            Ok(r) => {
                let text = format!("Motoman robot could not be enabled: START_TRAJ_MODE answered {}", r.describe());
                self.state().events.push(DriverEvent::Refused(Refusal {
                    request: "START_TRAJ_MODE".into(),
                    sequence: -1,
                    result: r.result,
                    subcode: r.subcode,
                    text: r.describe(),
                }));
                (false, text)
            }
            Err(e) => (false, format!("Motoman robot could not be enabled: {e}")),
        }
    }

    /// `robot_disable`: STOP_MOTION, then STOP_TRAJ_MODE (motoman_driver), then STOP_SERVOS:
    /// a disabled arm has its servos off (`/work/shared/motoros-interface.md`).
    pub fn disable(&self, now_s: f64) -> (bool, String) {
        self.stop_routes(None);
        if let Err(e) = self.control(now_s, Command::STOP_MOTION, "STOP_MOTION") {
            return (false, format!("Motoman robot could not be disabled: {e}"));
        }
        for (command, name) in [(Command::STOP_TRAJ_MODE, "STOP_TRAJ_MODE"), (Command::STOP_SERVOS, "STOP_SERVOS")] {
            match self.control(now_s, command, name) {
                Ok(r) if r.result == ResultCode::SUCCESS => {}
                Ok(r) => {
                    return (false, format!("Motoman robot could not be disabled: {name} answered {}", r.describe()))
                }
                Err(e) => return (false, format!("Motoman robot could not be disabled: {e}")),
            }
        }
        (true, "Motoman robot was successfully disabled.".into())
    }

    /// `stop_motion` (also the empty trajectory while moving): STOP_MOTION, always sent.
    pub fn stop_motion(&self, now_s: f64) -> Outcome {
        self.stop_routes(None);
        match self.control(now_s, Command::STOP_MOTION, "STOP_MOTION") {
            Ok(r) if r.result == ResultCode::SUCCESS => Outcome::Accepted("motion stopped (STOP_MOTION)".into()),
            Ok(r) => Outcome::Rejected(format!("STOP_MOTION answered {}", r.describe())),
            Err(e) => Outcome::Rejected(format!("STOP_MOTION not sent: {e}")),
        }
    }

    /// Ends any stream or path (queue cleared, nothing more sent). True if one was running.
    /// `why` is reported as a [`DriverEvent::StreamEnded`] when it is not the caller's own
    /// request (None: a stop asked for, reported as that command's outcome).
    fn stop_routes(&self, why: Option<&str>) -> bool {
        let mut s = self.state();
        let was = s.route != Route::Idle;
        Self::clear_routes(&mut s);
        if let (true, Some(why)) = (was, why) {
            s.events.push(DriverEvent::StreamEnded(format!("streaming stopped: {why}")));
        }
        was
    }

    fn clear_routes(s: &mut State) {
        s.route = Route::Idle;
        s.streamer.stop();
        s.stream_start = None;
        s.path.clear();
        s.busy = None;
        s.epoch += 1;
    }

    // ----- motion -----

    /// One `joint_command` message (point streaming: exactly one point, or none to stop).
    pub fn joint_command(&self, now_s: f64, traj: &Trajectory) -> Outcome {
        if traj.points.is_empty() {
            let streaming = self.state().route == Route::Stream;
            return if streaming {
                self.stop_motion(now_s);
                Outcome::Accepted("empty joint_command: point streaming stopped".into())
            } else {
                Outcome::Accepted("empty joint_command while not streaming: nothing to stop".into())
            };
        }
        if traj.points.len() != 1 {
            return Outcome::Rejected(format!(
                "joint_command must carry exactly one point (got {}); use joint_path_command for trajectories",
                traj.points.len()
            ));
        }
        let order = match joint_order(&traj.joint_names, &self.config.joint_names) {
            Ok(o) => o,
            Err(e) => return Outcome::Rejected(e),
        };
        if self.state().route == Route::Path {
            self.stop_motion(now_s);
            return Outcome::Stopped("Trajectory splicing not yet implemented, stopping current motion.".into());
        }
        let raw = &traj.points[0];
        // Positions and velocities: all six, or none. None is sent as such (its valid_fields
        // bit clear, as motoman_driver does) and MotoROS refuses it with 3015 (§4.2); inside
        // the driver a missing array is NaN ([`point_message`] clears the bit).
        let given = |values: &[f64]| -> Option<JointVector> {
            if values.is_empty() {
                Some(JointVector::repeat(f64::NAN))
            } else {
                reorder(values, &order)
            }
        };
        let (Some(q), Some(qd)) = (given(&raw.positions), given(&raw.velocities)) else {
            return Outcome::Rejected(format!(
                "joint_command point needs {DOF} positions and {DOF} velocities (got {} and {})",
                raw.positions.len(),
                raw.velocities.len()
            ));
        };
        let finite_or_missing = |v: &JointVector, raw: &[f64]| raw.is_empty() || v.iter().all(|x| x.is_finite());
        if !(finite_or_missing(&q, &raw.positions)
            && finite_or_missing(&qd, &raw.velocities)
            && raw.time_from_start_s.is_finite())
        {
            return Outcome::Rejected(
                "joint_command point: a position, velocity or time is not a finite number".into(),
            );
        }
        let point = JointPoint { q, qd, time_from_start_s: raw.time_from_start_s };
        self.ensure_connected(now_s);
        if let Some(e) = limit_violation(&q, &self.config.limits).filter(|_| !raw.positions.is_empty()) {
            let streaming = self.state().route == Route::Stream;
            if streaming {
                self.stop_motion(now_s);
                return Outcome::Stopped(format!("{e}; streaming stopped"));
            }
            return Outcome::Rejected(e);
        }
        let mut s = self.state();
        s.streamer.check_timeout(now_s);
        let idle = s.route != Route::Stream || s.streamer.state() == StreamState::Idle;
        if idle {
            if !s.link_up {
                let why = s.last_link_error.clone().unwrap_or_else(|| "not connected yet".into());
                return Outcome::Rejected(format!("no connection to the controller at {}: {why}", self.peer));
            }
            if qd.iter().any(|v| v.abs() > self.config.stream_start_velocity_tolerance_rad_s) {
                return Outcome::Rejected("Starting joint point must contain zero velocity".into());
            }
            Self::clear_routes(&mut s);
            s.route = Route::Stream;
            s.streamer.start(now_s, &point);
            s.stream_start = Some(point);
            s.sequence = 0;
            return Outcome::Accepted(format!(
                "point streaming started at time_from_start {} s",
                point.time_from_start_s
            ));
        }
        match s.streamer.push(now_s, point) {
            Ok(()) => Outcome::Accepted(format!("point at time_from_start {} s queued", point.time_from_start_s)),
            Err(stop) => {
                Self::clear_routes(&mut s);
                drop(s);
                let _ = self.control(now_s, Command::STOP_MOTION, "STOP_MOTION");
                Outcome::Stopped(stop.to_string())
            }
        }
    }

    /// A whole trajectory (`joint_path_command` topic or service; the service answers
    /// SUCCESS exactly when this is accepted).
    pub fn joint_path_command(&self, now_s: f64, traj: &Trajectory) -> Outcome {
        if traj.points.is_empty() {
            let moving = self.state().route != Route::Idle;
            if moving {
                self.stop_motion(now_s);
                return Outcome::Accepted("Empty trajectory received, canceling current trajectory".into());
            }
            return Outcome::Accepted("Empty trajectory received while idle: nothing to cancel".into());
        }
        if self.state().route != Route::Idle {
            self.stop_motion(now_s);
            return Outcome::Stopped("Trajectory splicing not yet implemented, stopping current motion.".into());
        }
        let (current, age_s) = match self.state().feedback {
            Some((q, t)) => (q, now_s - t),
            None => return Outcome::Rejected("Validation failed: no joint feedback received yet".into()),
        };
        if age_s > self.config.max_state_age_s {
            return Outcome::Rejected(format!(
                "Validation failed: current robot position is {age_s:.2} s old (more than {} s)",
                self.config.max_state_age_s
            ));
        }
        let points = match validate_path(
            traj,
            &self.config.joint_names,
            &self.config.limits,
            &current,
            self.config.path_start_tolerance_rad,
        ) {
            Ok(p) => p,
            Err(e) => return Outcome::Rejected(e),
        };
        match self.control(now_s, Command::CHECK_MOTION_READY, "CHECK_MOTION_READY") {
            Ok(r) if r.result == ResultCode::SUCCESS => {}
            Ok(r) => {
                return Outcome::Rejected(format!(
                    "Robot is not ready for motion (CHECK_MOTION_READY answered {}): call robot_enable",
                    r.describe()
                ))
            }
            Err(e) => return Outcome::Rejected(e),
        }
        let mut s = self.state();
        Self::clear_routes(&mut s);
        s.route = Route::Path;
        s.path_serial += 1;
        s.path = points.into();
        s.path_not_before_s = now_s + self.config.path_start_delay_s;
        s.sequence = 0;
        Outcome::Accepted(format!("trajectory of {} points started", s.path.len()))
    }

    /// Sends at most one point (or one BUSY resend) and handles its reply. Call in a loop
    /// from one thread; between calls wait about `busy_retry_s` when it answers
    /// [`Pump::Idle`] or [`Pump::Busy`].
    pub fn pump(&self, now_s: f64) -> Pump {
        if !self.ensure_connected(now_s) {
            return Pump::Disconnected;
        }
        let (sequence, point, epoch, route) = {
            let mut s = self.state();
            if s.route == Route::Stream && s.streamer.check_timeout(now_s) {
                Self::clear_routes(&mut s);
                s.events.push(DriverEvent::StreamEnded(format!(
                    "no joint_command point for {} s: point streaming back to IDLE (the next point must again be a zero-velocity start point)",
                    self.config.stream_timeout_s
                )));
                return Pump::Idle;
            }
            let next = if let Some((seq, p, not_before_s)) = s.busy {
                if now_s < not_before_s {
                    return Pump::Busy;
                }
                Some((seq, p))
            } else {
                match s.route {
                    Route::Idle => None,
                    Route::Stream => match s.stream_start.take() {
                        Some(p) => Some((0, p)),
                        None => s.streamer.drain(1).pop().map(|(p, _)| (s.sequence, p)),
                    },
                    Route::Path if now_s >= s.path_not_before_s => s.path.pop_front().map(|p| (s.sequence, p)),
                    Route::Path => None,
                }
            };
            match next {
                Some((seq, p)) => (seq, p, s.epoch, s.route),
                None => {
                    if s.route == Route::Path && s.path.is_empty() {
                        s.route = Route::Idle;
                    }
                    let check = now_s - s.alive_checked_s >= LIVENESS_PERIOD_S;
                    if check {
                        s.alive_checked_s = now_s;
                    }
                    drop(s);
                    if check && !self.link_alive() {
                        self.link_failed(now_s, &LinkError::Closed { peer: self.peer.clone() });
                        return Pump::Disconnected;
                    }
                    return Pump::Idle;
                }
            }
        };
        let request = Message::request(Body::JointTrajPtFull(point_message(sequence, &point)));
        let reply = self.exchange(now_s, &request);
        let mut s = self.state();
        let what = if route == Route::Path { "joint_path_command point" } else { "joint_command point" };
        let reply = match reply {
            Ok(Message { body: Body::MotionReply(r), .. }) => r,
            Ok(other) => {
                s.events.push(DriverEvent::StreamEnded(format!(
                    "{what} {sequence}: the controller answered with message type {}; streaming stopped",
                    other.msg_type()
                )));
                Self::clear_routes(&mut s);
                return Pump::Refused;
            }
            Err(_) => return Pump::Disconnected,
        };
        if s.epoch != epoch {
            // Stopped while this point was on the wire: its reply changes nothing.
            return Pump::Idle;
        }
        match reply.result {
            ResultCode::SUCCESS => {
                s.busy = None;
                s.sequence = sequence + 1;
                if route == Route::Path && s.path.is_empty() {
                    s.route = Route::Idle;
                }
                Pump::Sent
            }
            ResultCode::BUSY => {
                s.busy = Some((sequence, point, now_s + self.config.busy_retry_s));
                Pump::Busy
            }
            result => {
                let refusal = Refusal {
                    request: what.into(),
                    sequence,
                    result,
                    subcode: reply.subcode,
                    text: describe_result(result, reply.subcode),
                };
                Self::clear_routes(&mut s);
                if route == Route::Path {
                    s.path_refusal = Some((s.path_serial, refusal.clone()));
                }
                s.events.push(DriverEvent::Refused(refusal));
                Pump::Refused
            }
        }
    }
}

/// A checked point as JOINT_TRAJ_PT_FULL: group 0, time, positions and velocities (vf 7, as
/// motoman_driver sends a point without accelerations), unused joints 0 (§2.2).
/// A NaN array stands for one the ROS message did not carry: sent as zeros with its bit clear.
pub fn point_message(sequence: i32, p: &JointPoint) -> JointTrajPtFull {
    let mut positions = [0f32; WIRE_JOINTS];
    let mut velocities = [0f32; WIRE_JOINTS];
    let has_q = p.q.iter().all(|x| !x.is_nan());
    let has_qd = p.qd.iter().all(|x| !x.is_nan());
    for j in 0..DOF {
        if has_q {
            positions[j] = p.q[j] as f32;
        }
        if has_qd {
            velocities[j] = p.qd[j] as f32;
        }
    }
    let mut fields = valid_fields::TIME;
    if has_q {
        fields |= valid_fields::POSITION;
    }
    if has_qd {
        fields |= valid_fields::VELOCITY;
    }
    JointTrajPtFull {
        robot_id: 0,
        sequence,
        valid_fields: fields,
        time_s: p.time_from_start_s as f32,
        positions,
        velocities,
        accelerations: [0.0; WIRE_JOINTS],
    }
}

#[cfg(test)]
#[path = "driver_tests.rs"]
mod tests;
