//! # The PC-side MotoROS driver, ROS-free
//!
//! What motoman_driver's nodes do between ROS and the controller, over any [`MotionLink`]
//! (TCP to a YRC1000micro, the emulator on loopback, or the in-process firmware):
//!
//! - `robot_enable` = START_TRAJ_MODE (its reply awaited up to `enable_timeout_s`, 25 s:
//!   MotoROS may wait three times 5 s), `robot_disable` = STOP_MOTION then STOP_TRAJ_MODE
//!   exactly as motoman_driver (STOP_SERVOS only with `disable_servos_off`), shutdown =
//!   STOP_MOTION then STOP_TRAJ_MODE ([`Driver::shutdown`]), `stop_motion` = STOP_MOTION,
//!   answered within `stop_answer_s` whatever the link does (fact sheet §4.1, §4.6);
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

use std::collections::VecDeque;
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use crate::controller::{robot_status_fault, PATH_START_TOLERANCE_RAD};
use crate::kinematics::{JointLimit, JointVector, DOF};

use super::link::{hex_words, Backoff, LinkError, LogLimiter, MotionLink};
use super::streaming::{PointStreamer, StreamState, DEFAULT_QUEUE_SIZE, DEFAULT_TIMEOUT_S};
use super::trajectory::{joint_order, limit_violation, reorder, validate_path, JointPoint, Trajectory};
use super::NotPositive;
use crate::motoros::wire::simple_message::{
    describe_result, msg_type, valid_fields, Body, CommType, Command, JointTrajPtFull, Message, MotionCtrl,
    MotionReply, ReplyCode, ResultCode, RobotStatus, WIRE_JOINTS,
};
use crate::robot::MOTOMINI_JOINT_NAMES;

/// The mock's delay from a `joint_path_command` to its points being sent (s), fitted to the
/// paper's Fig. 13: 133 points sent one trajectory each and awaited took ~100 s for 14.2 s of
/// motion, (100 - 14.2) / 133 = 0.65 s lost per point; the awaiting node's completion check
/// (servo settling until in_motion clears, 40 Hz polling) takes ~0.15 s of it.
pub const FIG13_PATH_START_OVERHEAD_S: f64 = 0.5;

/// How long `stop_motion` may take at the most, whatever the link does (s): the default of
/// [`DriverConfig::stop_answer_s`].
pub const STOP_ANSWER_S: f64 = 0.9;

/// How often an idle motion link is checked for a connection the controller closed (s).
pub const LIVENESS_PERIOD_S: f64 = 0.1;

/// The `result` a [`DriverEvent::Interrupted`] is published with on `motion_refused`: not a
/// MotoROS result (those are 0..6) but "no valid reply: the link failed".
pub const LINK_FAULT_RESULT: i32 = -1;

/// Makes a new motion link within the given connect timeout (a TCP connection, or the
/// in-process firmware).
pub type Connector = Box<dyn FnMut(Duration) -> Result<Box<dyn MotionLink>, LinkError> + Send>;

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
    /// ([`Backoff`]). A connection that stood is remade at once after its loss.
    pub reconnect_initial_s: f64,
    pub reconnect_max_s: f64,
    /// A connection attempt's bound (s): 1.0.
    pub connect_timeout_s: f64,
    /// A streamed point's reply bound (s): 0.5. MotoROS answers a point at once (BUSY
    /// included, §4.4); a reply later than this is a link fault.
    pub point_reply_timeout_s: f64,
    /// STOP_MOTION, CHECK_MOTION_READY, STOP_TRAJ_MODE reply bound (s): 1.0 (MotoROS waits at
    /// most 20 ms in STOP_MOTION, §4.6).
    pub control_reply_timeout_s: f64,
    /// START_TRAJ_MODE's reply bound (s): 25. MotoROS resets an alarm (<= 5 s), leaves energy
    /// saving and turns the servos on (<= 5 s), starts INIT_ROS and polls for motion-ready
    /// (<= 5 s) before it answers (§3.1).
    pub enable_timeout_s: f64,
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
            control_reply_timeout_s: 1.0,
            enable_timeout_s: 25.0,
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
            ("control_reply_timeout_s", self.control_reply_timeout_s),
            ("enable_timeout_s", self.enable_timeout_s),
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
            ("control_reply_timeout_s", self.control_reply_timeout_s, 10.0),
            ("enable_timeout_s", self.enable_timeout_s, 120.0),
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
        if self.stream_queue_size == 0 {
            return Err(DriverConfigError::QueueSize);
        }
        Ok(())
    }
}

/// START_TRAJ_MODE's reply bound may not be shorter (s): MotoROS may wait three times 5 s.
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
        "enable_timeout_s = {enable_timeout_s} s must be at least {min} s (START_TRAJ_MODE may take three 5 s waits on the controller)",
        min = MIN_ENABLE_TIMEOUT_S
    )]
    EnableTooShort { enable_timeout_s: f64 },
    #[error("stream_queue_size must be at least 1")]
    QueueSize,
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
    /// A link fault (no reply, a bad reply, a lost state or motion link, a status value that
    /// cannot be judged) while a stream or path ran or the arm moved: the motion is over.
    /// Published on `motion_refused` with result [`LINK_FAULT_RESULT`] so that a tracking
    /// node stops at once. `request` and `sequence` name what was running.
    Interrupted { request: String, sequence: i32, text: String },
    /// A `robot_status` value outside its enum (rate-limited; the text names field and value).
    StatusInvalid(String),
}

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

    // ----- the link -----

    fn lock_link(&self) -> MutexGuard<'_, Option<Box<dyn MotionLink>>> {
        self.link.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The link, if it is free before `deadline`.
    fn lock_link_until(&self, deadline: Instant) -> Option<MutexGuard<'_, Option<Box<dyn MotionLink>>>> {
        loop {
            match self.link.try_lock() {
                Ok(g) => return Some(g),
                Err(std::sync::TryLockError::Poisoned(p)) => return Some(p.into_inner()),
                Err(std::sync::TryLockError::WouldBlock) => {}
            }
            if Instant::now() >= deadline {
                return None;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    /// Makes the link if it is down and the back-off allows. Returns true when it is up.
    pub fn ensure_connected(&self, now_s: f64) -> bool {
        {
            let s = self.state();
            if s.link_up {
                return true;
            }
            if !s.backoff.ready(now_s) {
                return false;
            }
        }
        let mut link = self.lock_link();
        if link.is_some() {
            return true;
        }
        let timeout = Duration::from_secs_f64(self.config.connect_timeout_s);
        let reply = Duration::from_secs_f64(self.config.control_reply_timeout_s);
        self.connect(now_s, &mut link, timeout, reply).is_ok()
    }

    /// Connects and sends STOP_MOTION as the first message: the connection is used only once
    /// that is answered SUCCESS (MotoROS plays a queue left by an earlier connection to a new
    /// one, §1.1). Err: why not (also a [`DriverEvent::LinkDown`], rate-limited).
    fn connect(
        &self,
        now_s: f64,
        link: &mut Option<Box<dyn MotionLink>>,
        connect_timeout: Duration,
        reply_timeout: Duration,
    ) -> Result<(), String> {
        let attempt = (self.connector.lock().unwrap_or_else(|p| p.into_inner()))(connect_timeout);
        match attempt {
            Err(e) => {
                let text = e.to_string();
                let mut s = self.state();
                s.backoff.failed(now_s);
                s.link_up = false;
                if let Some(line) = s.link_log.admit(now_s, &text) {
                    s.events.push(DriverEvent::LinkDown(format!(
                        "{line}; retrying with back-off (at most every {} s)",
                        self.config.reconnect_max_s
                    )));
                }
                s.last_link_error = Some(text.clone());
                Err(format!("no connection to the controller at {}: {text}", self.peer))
            }
            Ok(l) => {
                *link = Some(l);
                self.state().backoff.connected(now_s);
                let what = Request::FirstStop;
                match self.request_on(now_s, link, &ctrl(Command::STOP_MOTION), what, reply_timeout) {
                    Ok(r) if r.result == ResultCode::SUCCESS => {
                        let mut s = self.state();
                        s.link_up = true;
                        s.stop_pending = false;
                        s.last_link_error = None;
                        s.link_log.reset();
                        s.events.push(DriverEvent::LinkUp(format!(
                            "connected to {}; STOP_MOTION confirmed (nothing left in the controller's queue can play)",
                            self.peer
                        )));
                        Ok(())
                    }
                    Ok(r) => {
                        *link = None;
                        let text = format!(
                            "connected to {} but STOP_MOTION answered {}: the connection is not used for points",
                            self.peer,
                            r.describe()
                        );
                        let mut s = self.state();
                        s.backoff.lost(now_s);
                        if let Some(line) = s.link_log.admit(now_s, &text) {
                            s.events.push(DriverEvent::LinkDown(format!("{line}; retrying with back-off")));
                        }
                        s.last_link_error = Some(text.clone());
                        Err(text)
                    }
                    Err(e) => Err(e),
                }
            }
        }
    }

    /// Whether the link stands, asked without sending anything ([`MotionLink::is_alive`]).
    fn link_alive(&self) -> bool {
        self.lock_link().as_mut().map(|l| l.is_alive()).unwrap_or(false)
    }

    /// The link is gone (`text` says why): dropped (its socket closed), what ran ended for
    /// good, the next connection (at once if this one stood, [`Backoff::lost`]) begins with
    /// STOP_MOTION. The caller holds `link` (and has set it to None).
    fn link_lost(&self, now_s: f64, text: &str) {
        self.link_lost_on(now_s, text, None)
    }

    /// [`Driver::link_lost`] by the failed request of `failed_point` (route, sequence), if a point.
    fn link_lost_on(&self, now_s: f64, text: &str, failed_point: Option<(&'static str, i32)>) {
        let mut s = self.state();
        s.link_up = false;
        s.backoff.lost(now_s);
        s.link_busy = None;
        if let Some(line) = s.link_log.admit(now_s, text) {
            s.events.push(DriverEvent::LinkDown(line));
        }
        s.last_link_error = Some(text.to_string());
        let _ = self.interrupt_point(&mut s, &format!("motion link lost: {text}"), failed_point);
        s.in_motion = false;
    }

    /// Drops the link after an error: the stream that was running is ended for good.
    fn link_failed(&self, now_s: f64, e: &LinkError) {
        *self.lock_link() = None;
        self.link_lost(now_s, &e.to_string());
    }

    /// One request on `link` (held by the caller) and its reply within `timeout`, checked: a
    /// MOTOMAN_MOTION_REPLY (2002) with comm_type 3 SERVICE_REPLY and reply_code 1 SUCCESS
    /// (what MotoROS always sends on the motion port, §1.4). Anything else, no reply in time,
    /// or a closed link is a link fault: the link is dropped ([`Driver::link_lost`]) and Err
    /// names address, port, what was sent, what came (bytes in hex) and what was expected.
    /// A STOP_MOTION still pending goes out first.
    fn request_on(
        &self,
        now_s: f64,
        link: &mut Option<Box<dyn MotionLink>>,
        request: &Message,
        what: Request,
        timeout: Duration,
    ) -> Result<MotionReply, String> {
        let is_stop = matches!(request.body, Body::MotionCtrl(c) if c.command == Command::STOP_MOTION);
        if !is_stop && self.state().stop_pending {
            let pending = Request::Control("STOP_MOTION (asked for while the link was busy)");
            let control = Duration::from_secs_f64(self.config.control_reply_timeout_s);
            match self.request_on(now_s, link, &ctrl(Command::STOP_MOTION), pending, control) {
                Ok(r) if r.result == ResultCode::SUCCESS => self.state().stop_pending = false,
                Ok(r) => return Err(format!("{pending} answered {}; {what} not sent", r.describe())),
                Err(e) => return Err(e),
            }
        }
        let Some(l) = link.as_mut() else {
            let why = self.state().last_link_error.clone().unwrap_or_else(|| "not connected".into());
            return Err(format!("no connection to the controller at {}: {why}", self.peer));
        };
        self.state().link_busy = Some(what);
        let result = l.exchange_within(request, timeout);
        self.state().link_busy = None;
        let expected = format!(
            "expected a MOTOMAN_MOTION_REPLY (2002, comm_type 3 SERVICE_REPLY, reply_code 1 SUCCESS) within {} s",
            ms_rounded(timeout.as_secs_f64())
        );
        let fault = match result {
            Ok(Message {
                comm_type: CommType::ServiceReply,
                reply_code: ReplyCode::Success,
                body: Body::MotionReply(r),
            }) => {
                if what != Request::FirstStop {
                    // The connection carries requests: its loss is not an accept-and-close.
                    self.state().backoff.proven();
                }
                return Ok(r);
            }
            Ok(m) => format!(
                "{what}: the reply from {} is type {} {} with comm_type {} and reply_code {} (bytes: {}); {expected}",
                self.peer,
                m.msg_type(),
                msg_type::name(m.msg_type()).unwrap_or("?"),
                m.comm_type as i32,
                m.reply_code as i32,
                hex_words(&m.encode())
            ),
            Err(LinkError::Timeout { after_s, .. }) => {
                format!("{what}: no reply from {} within {} s; {expected}", self.peer, ms_rounded(after_s))
            }
            Err(e) => format!("{what}: {e}; {expected}"),
        };
        let text = format!("link fault: {fault}; connection closed, STOP_MOTION goes out first on a new one");
        *link = None;
        let failed_point = match what {
            Request::Point { route, sequence } => Some((route, sequence)),
            _ => None,
        };
        self.link_lost_on(now_s, &text, failed_point);
        Err(text)
    }

    /// A MOTION_CTRL command with its reply bound; Ok(reply) whatever its result. Connects
    /// first (whatever the back-off says: a service call may find the controller back).
    fn control(&self, now_s: f64, command: Command, name: &'static str, timeout_s: f64) -> Result<MotionReply, String> {
        let mut link = self.lock_link();
        if link.is_none() {
            let connect = Duration::from_secs_f64(self.config.connect_timeout_s);
            let reply = Duration::from_secs_f64(self.config.control_reply_timeout_s);
            self.connect(now_s, &mut link, connect, reply)?;
        }
        self.request_on(now_s, &mut link, &ctrl(command), Request::Control(name), Duration::from_secs_f64(timeout_s))
    }

    // ----- services -----

    /// `robot_enable`: START_TRAJ_MODE, its reply awaited up to `enable_timeout_s`.
    /// (success, message naming any NOT_READY subcode).
    pub fn enable(&self, now_s: f64) -> (bool, String) {
        match self.control(now_s, Command::START_TRAJ_MODE, "START_TRAJ_MODE", self.config.enable_timeout_s) {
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

    /// `robot_disable`: STOP_MOTION, then STOP_TRAJ_MODE, exactly what motoman_driver sends
    /// (INIT_ROS ends; the servos stay on), then STOP_SERVOS only with `disable_servos_off`.
    pub fn disable(&self, now_s: f64) -> (bool, String) {
        self.stop_routes(None);
        match self.stop_then_end_trajectory_mode(now_s) {
            Ok(()) => {}
            Err(e) => return (false, format!("Motoman robot could not be disabled: {e}")),
        }
        if self.config.disable_servos_off {
            match self.control(now_s, Command::STOP_SERVOS, "STOP_SERVOS", self.config.servo_reply_timeout_s) {
                Ok(r) if r.result == ResultCode::SUCCESS => {}
                Ok(r) => {
                    return (
                        false,
                        format!("Motoman robot could not be disabled: STOP_SERVOS answered {}", r.describe()),
                    )
                }
                Err(e) => return (false, format!("Motoman robot could not be disabled: {e}")),
            }
        }
        (true, "Motoman robot was successfully disabled.".into())
    }

    /// STOP_MOTION then STOP_TRAJ_MODE, each answered SUCCESS.
    fn stop_then_end_trajectory_mode(&self, now_s: f64) -> Result<(), String> {
        for (command, name) in [(Command::STOP_MOTION, "STOP_MOTION"), (Command::STOP_TRAJ_MODE, "STOP_TRAJ_MODE")] {
            match self.control(now_s, command, name, self.config.control_reply_timeout_s) {
                Ok(r) if r.result == ResultCode::SUCCESS => {}
                Ok(r) => return Err(format!("{name} answered {}", r.describe())),
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }

    /// The node shuts down (SIGINT, SIGTERM, its launch gone): STOP_MOTION then
    /// STOP_TRAJ_MODE, as motoman_driver's destructor leaves the controller (INIT_ROS ends,
    /// nothing stays queued). Waits at most `stop_answer_s` for a busy link; each reply has its
    /// control bound. (success, what was done).
    pub fn shutdown(&self, now_s: f64) -> (bool, String) {
        self.stop_routes(None);
        let deadline = Instant::now() + Duration::from_secs_f64(self.config.stop_answer_s);
        let Some(guard) = self.lock_link_until(deadline) else {
            let busy = self.state().link_busy.map(|r| r.to_string()).unwrap_or_else(|| "another request".into());
            return (false, format!("STOP_MOTION, STOP_TRAJ_MODE not sent: the motion link is busy with {busy}"));
        };
        drop(guard);
        match self.stop_then_end_trajectory_mode(now_s) {
            Ok(()) => (true, format!("STOP_MOTION, STOP_TRAJ_MODE sent to {}: trajectory mode ended", self.peer)),
            Err(e) => (false, format!("shutdown: {e}")),
        }
    }

    /// `stop_motion` (also the empty trajectory while moving): STOP_MOTION, always sent, and
    /// answered within `stop_answer_s` whatever the link does. A busy link (a START_TRAJ_MODE
    /// in progress) leaves the STOP_MOTION pending: it goes out before any other request.
    /// A fault on the way closes the connection and STOP_MOTION goes out on a fresh one (its
    /// first message) if time is left.
    pub fn stop_motion(&self, now_s: f64) -> Outcome {
        let budget = Duration::from_secs_f64(self.config.stop_answer_s);
        let deadline = Instant::now() + budget;
        self.stop_routes(None);
        self.state().stop_pending = true;
        let Some(mut link) = self.lock_link_until(deadline) else {
            let busy = self.state().link_busy.map(|r| r.to_string()).unwrap_or_else(|| "another request".into());
            return Outcome::Rejected(format!(
                "STOP_MOTION not sent within {} s: the motion link to {} is busy with {busy}; it goes out as soon as that ends",
                budget.as_secs_f64(),
                self.peer
            ));
        };
        let left = |cap_s: f64| deadline.saturating_duration_since(Instant::now()).min(Duration::from_secs_f64(cap_s));
        let mut last_error = String::new();
        for _ in 0..2 {
            if left(1.0).as_secs_f64() < 0.05 {
                break;
            }
            if link.is_none() {
                let (connect, reply) = (left(self.config.connect_timeout_s), left(self.config.control_reply_timeout_s));
                return match self.connect(now_s, &mut link, connect, reply) {
                    Ok(()) => Outcome::Accepted(format!(
                        "motion stopped (STOP_MOTION, the first message on a new connection to {})",
                        self.peer
                    )),
                    Err(e) => Outcome::Rejected(format!("STOP_MOTION not confirmed: {e}")),
                };
            }
            let timeout = left(self.config.control_reply_timeout_s);
            match self.request_on(
                now_s,
                &mut link,
                &ctrl(Command::STOP_MOTION),
                Request::Control("STOP_MOTION"),
                timeout,
            ) {
                Ok(r) if r.result == ResultCode::SUCCESS => {
                    self.state().stop_pending = false;
                    return Outcome::Accepted("motion stopped (STOP_MOTION)".into());
                }
                Ok(r) => return Outcome::Rejected(format!("STOP_MOTION answered {}", r.describe())),
                Err(e) => last_error = e,
            }
        }
        Outcome::Rejected(format!("STOP_MOTION not confirmed within {} s: {last_error}", budget.as_secs_f64()))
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
            Err(e) => return Outcome::Rejected(e.to_string()),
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
            return Outcome::Rejected(e.to_string());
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
                let _ = self.stop_motion(now_s);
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
            Err(e) => return Outcome::Rejected(e.to_string()),
        };
        match self.control(
            now_s,
            Command::CHECK_MOTION_READY,
            "CHECK_MOTION_READY",
            self.config.control_reply_timeout_s,
        ) {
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
        let what = if route == Route::Path { "joint_path_command point" } else { "joint_command point" };
        let reply = {
            let mut link = self.lock_link();
            let timeout = Duration::from_secs_f64(self.config.point_reply_timeout_s);
            self.request_on(now_s, &mut link, &request, Request::Point { route: what, sequence }, timeout)
        };
        let mut s = self.state();
        let Ok(reply) = reply else {
            // A link fault: named and the stream ended by request_on.
            return Pump::Disconnected;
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
#[path = "motoman_tests.rs"]
mod tests;
