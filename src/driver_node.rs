//! The ROS side of the MotoROS driver, shared by `motoros_driver` (TCP to a YRC1000micro or the
//! emulator) and `mock_motoman_driver` (the in-process emulated firmware): one implementation
//! of motoman_driver's ROS interface (`/work/shared/motoros-interface.md`) over
//! `motomini_dik::motoros::driver::motoman::Driver`, which holds every rule.
//!
//! Threads: a sender (one point or BUSY resend per [`Driver::pump`], events published), a
//! state reader (JOINT_FEEDBACK -> `joint_states` + `feedback_states`, ROBOT_STATUS ->
//! `robot_status`, as motoman_driver's robot_state node), ROS callbacks for the rest.

// The FollowJointTrajectory action server on this driver (`joint_trajectory_action/*`).
pub mod trajectory_action;

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use motomini_dik::kinematics::JointVector;
use motomini_dik::motoros::driver::link::{Backoff, LinkError, LogLimiter, MotionLink, StateSource};
use motomini_dik::motoros::driver::motoman::{Driver, DriverEvent, Outcome, Pump, LINK_FAULT_RESULT};
use motomini_dik::motoros::driver::trajectory::{Trajectory, TrajectoryPoint};
use motomini_dik::motoros::wire::simple_message::{
    io_result, subcode_name, tri_state, valid_fields, Body, JointFeedback, Message, ReadSingleIo,
    RobotStatus as WireStatus, WriteSingleIo,
};
use rosrust_msg::control_msgs::FollowJointTrajectoryFeedback;
use rosrust_msg::industrial_msgs::{
    CmdJointTrajectory, CmdJointTrajectoryRes, RobotMode, RobotStatus, ServiceReturnCode, StopMotion, StopMotionRes,
    TriState,
};
use rosrust_msg::motoman_msgs::{ReadSingleIO, ReadSingleIORes, WriteSingleIO, WriteSingleIORes};
use rosrust_msg::motomini_dik::MotionRefused;
use rosrust_msg::sensor_msgs::JointState;
use rosrust_msg::std_msgs::{Header, String as StringMsg};
use rosrust_msg::std_srvs::{Trigger, TriggerRes};
use rosrust_msg::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};

/// Makes a state connection (TCP 50241, or the in-process firmware).
pub type StateConnector = Box<dyn FnMut() -> Result<Box<dyn StateSource>, LinkError> + Send>;
/// Makes an I/O connection (TCP 50242, or the in-process firmware).
pub type IoConnector = Box<dyn FnMut() -> Result<Box<dyn MotionLink>, LinkError> + Send>;
/// The I/O relay's connector and its connection while open.
type IoSlot = Mutex<(IoConnector, Option<Box<dyn MotionLink>>)>;
/// The process's monotonic clock (s), shared by the driver and, in the mock, the firmware.
pub type Clock = Arc<dyn Fn() -> f64 + Send + Sync>;

/// What a driver node is made of.
pub struct DriverNode {
    pub driver: Arc<Driver>,
    pub state: StateConnector,
    pub io: IoConnector,
    /// `host:port` of the state and I/O ports, for messages.
    pub state_peer: String,
    pub io_peer: String,
    /// Mock fault injection: true when a command message is to be lost before the driver.
    pub drop_command: Option<Arc<dyn Fn() -> bool + Send + Sync>>,
    pub clock: Clock,
}

/// Keeps the node's subscribers and services alive.
pub struct Running {
    _subscribers: Vec<rosrust::Subscriber>,
    _services: Vec<rosrust::Service>,
    pub results: Reporter,
}

/// A wall clock from now (s).
pub fn wall_clock() -> Clock {
    let start = Instant::now();
    Arc::new(move || start.elapsed().as_secs_f64())
}

/// `~command_result` (latched std_msgs/String) and the log: one line per command.
#[derive(Clone)]
pub struct Reporter {
    publisher: Arc<Mutex<rosrust::Publisher<StringMsg>>>,
}

impl Reporter {
    pub fn report(&self, source: &str, outcome: &Outcome) {
        let text = format!("{source}: {outcome}");
        match outcome {
            Outcome::Accepted(_) => {
                rosrust::ros_debug!("{}", text);
            }
            Outcome::Stopped(_) => {
                rosrust::ros_warn!("{}", text);
            }
            Outcome::Rejected(_) => {
                rosrust::ros_err!("{}", text);
            }
        }
        self.line(text);
    }
    /// Publishes `text` as it is.
    pub fn line(&self, text: String) {
        if let Err(e) = self.publisher.lock().unwrap_or_else(|p| p.into_inner()).send(StringMsg { data: text }) {
            rosrust::ros_warn!("cannot publish ~command_result: {}", e);
        }
    }
}

/// The ROS trajectory as the driver's.
pub fn to_trajectory(msg: &JointTrajectory) -> Trajectory {
    Trajectory {
        joint_names: msg.joint_names.clone(),
        points: msg
            .points
            .iter()
            .map(|p| TrajectoryPoint {
                positions: p.positions.clone(),
                velocities: p.velocities.clone(),
                time_from_start_s: p.time_from_start.seconds(),
            })
            .collect(),
    }
}

fn tri(v: i32) -> TriState {
    TriState { val: if v == tri_state::TRUE || v == tri_state::FALSE { v as i8 } else { TriState::UNKNOWN } }
}

fn header(stamp: rosrust::Time) -> Header {
    Header { seq: 0, stamp, frame_id: String::new() }
}

/// ROBOT_STATUS as industrial_msgs/RobotStatus (values outside their sets are UNKNOWN, §5).
pub fn status_msg(s: &WireStatus, stamp: rosrust::Time) -> RobotStatus {
    let mode = match s.mode {
        1 => RobotMode::MANUAL,
        2 => RobotMode::AUTO,
        _ => RobotMode::UNKNOWN,
    };
    RobotStatus {
        header: header(stamp),
        mode: RobotMode { val: mode },
        e_stopped: tri(s.e_stopped),
        drives_powered: tri(s.drives_powered),
        motion_possible: tri(s.motion_possible),
        in_motion: tri(s.in_motion),
        in_error: tri(s.in_error),
        error_code: s.error_code,
    }
}

fn return_code(ok: bool) -> ServiceReturnCode {
    ServiceReturnCode { val: if ok { ServiceReturnCode::SUCCESS } else { ServiceReturnCode::FAILURE } }
}

/// The feedback's positions (and velocities when bit 4 is set) of the first `DOF` joints, as
/// motoman_driver's joint_feedback_relay_handler fills them (§2.3).
pub fn feedback_vectors(fb: &JointFeedback) -> (JointVector, Option<JointVector>) {
    let q = JointVector::from_fn(|j, _| f64::from(fb.positions[j]));
    let qd = (fb.valid_fields & valid_fields::VELOCITY != 0)
        .then(|| JointVector::from_fn(|j, _| f64::from(fb.velocities[j])));
    (q, qd)
}

/// Starts the node's threads, topics and services.
pub fn start(node: DriverNode) -> Result<Running, String> {
    let DriverNode { driver, state: mut connect_state, io, state_peer, io_peer, drop_command, clock } = node;
    let e = |what: &str, err: rosrust::error::Error| format!("cannot create {what}: {err}");
    let names: Vec<String> = driver.config().joint_names.to_vec();
    let mut results = rosrust::publish::<StringMsg>("~command_result", 5000).map_err(|x| e("~command_result", x))?;
    results.set_latching(true);
    let reporter = Reporter { publisher: Arc::new(Mutex::new(results)) };
    let (action, action_subscribers) = trajectory_action::start(driver.clone(), clock.clone(), reporter.clone())?;
    let refused = rosrust::publish::<MotionRefused>("motion_refused", 100).map_err(|x| e("motion_refused", x))?;
    let joint_states = rosrust::publish::<JointState>("joint_states", 10).map_err(|x| e("joint_states", x))?;
    let feedback_states = rosrust::publish::<FollowJointTrajectoryFeedback>("feedback_states", 10)
        .map_err(|x| e("feedback_states", x))?;
    let robot_status = rosrust::publish::<RobotStatus>("robot_status", 10).map_err(|x| e("robot_status", x))?;

    // Sender: one point per pump; events to the log and to motion_refused.
    {
        let driver = driver.clone();
        let clock = clock.clone();
        let reporter = reporter.clone();
        let retry = Duration::from_secs_f64(driver.config().busy_retry_s);
        std::thread::Builder::new()
            .name("motoros-sender".into())
            .spawn(move || {
                while rosrust::is_ok() {
                    let pumped = driver.pump(clock());
                    for event in driver.take_events() {
                        publish_event(&event, &refused, &reporter);
                    }
                    match pumped {
                        Pump::Sent | Pump::Refused => {}
                        Pump::Idle | Pump::Busy => std::thread::sleep(retry),
                        Pump::Disconnected => std::thread::sleep(Duration::from_millis(20)),
                    }
                }
            })
            .map_err(|x| format!("cannot start the sender thread: {x}"))?;
    }

    // State reader with reconnect.
    {
        let driver = driver.clone();
        let clock = clock.clone();
        let peer = state_peer.clone();
        let names = names.clone();
        let action = action.clone();
        std::thread::Builder::new()
            .name("motoros-state".into())
            .spawn(move || {
                // The same back-off as the motion link: a connection that closes at once counts
                // as a failure; repeated lines are rate-limited.
                let mut backoff = Backoff::new(driver.config().reconnect_initial_s, driver.config().reconnect_max_s);
                let mut log = LogLimiter::new();
                let mut up_log = LogLimiter::new();
                while rosrust::is_ok() {
                    let now = clock();
                    if !backoff.ready(now) {
                        std::thread::sleep(Duration::from_secs_f64(
                            (backoff.next_attempt_s() - now).clamp(0.001, 0.05),
                        ));
                        continue;
                    }
                    let mut source = match connect_state() {
                        Ok(s) => {
                            backoff.connected(clock());
                            if up_log.admit(clock(), "state connection up").is_some() {
                                rosrust::ros_info!("state connection to {} up", peer);
                            }
                            s
                        }
                        Err(err) => {
                            let text = err.to_string();
                            backoff.failed(clock());
                            if let Some(line) = log.admit(clock(), &text) {
                                rosrust::ros_err!(
                                    "state: {}; retrying with back-off (at most every {} s)",
                                    line,
                                    driver.config().reconnect_max_s
                                );
                            }
                            continue;
                        }
                    };
                    while rosrust::is_ok() {
                        match source.recv() {
                            Ok(Body::JointFeedback(fb)) => {
                                let (q, qd) = feedback_vectors(&fb);
                                driver.on_feedback(clock(), q);
                                let stamp = rosrust::now();
                                let velocity = qd.map(|v| v.as_slice().to_vec()).unwrap_or_default();
                                let js = JointState {
                                    header: header(stamp),
                                    name: names.clone(),
                                    position: q.as_slice().to_vec(),
                                    velocity: velocity.clone(),
                                    effort: Vec::new(),
                                };
                                let actual = JointTrajectoryPoint {
                                    positions: q.as_slice().to_vec(),
                                    velocities: velocity,
                                    accelerations: Vec::new(),
                                    effort: Vec::new(),
                                    time_from_start: rosrust::Duration::default(),
                                };
                                let fbm = FollowJointTrajectoryFeedback {
                                    header: header(stamp),
                                    joint_names: names.clone(),
                                    desired: JointTrajectoryPoint::default(),
                                    actual,
                                    error: JointTrajectoryPoint::default(),
                                };
                                for r in
                                    [joint_states.send(js).err(), feedback_states.send(fbm).err()].into_iter().flatten()
                                {
                                    rosrust::ros_warn!("publishing state failed: {}", r);
                                }
                            }
                            Ok(Body::RobotStatus(st)) => {
                                // Values outside the enum: named, rate-limited, streaming ended
                                // (the sender thread publishes the events).
                                driver.on_status(clock(), &peer, &st);
                                action.on_robot_status(st.in_motion);
                                if let Err(r) = robot_status.send(status_msg(&st, rosrust::now())) {
                                    rosrust::ros_warn!("publishing robot_status failed: {}", r);
                                }
                            }
                            Ok(_) => {}
                            Err(err) => {
                                let text = err.to_string();
                                backoff.lost(clock());
                                if let Some(line) = log.admit(clock(), &text) {
                                    rosrust::ros_err!("state: {}", line);
                                }
                                driver.on_state_lost(clock(), &text);
                                break;
                            }
                        }
                    }
                }
            })
            .map_err(|x| format!("cannot start the state thread: {x}"))?;
    }

    let mut subscribers = action_subscribers;
    let mut services = Vec::new();
    let dropped = |d: &Option<Arc<dyn Fn() -> bool + Send + Sync>>| d.as_ref().map(|f| f()).unwrap_or(false);

    for (topic, is_path) in [("joint_path_command", true), ("joint_command", false)] {
        let driver = driver.clone();
        let clock = clock.clone();
        let reporter = reporter.clone();
        let drop = drop_command.clone();
        subscribers.push(
            rosrust::subscribe(topic, if is_path { 100 } else { 1000 }, move |msg: JointTrajectory| {
                if dropped(&drop) {
                    reporter.line(format!("{topic}: DROPPED: dropped (fault injection)"));
                    return;
                }
                let t = to_trajectory(&msg);
                let r =
                    if is_path { driver.joint_path_command(clock(), &t) } else { driver.joint_command(clock(), &t) };
                reporter.report(topic, &r);
            })
            .map_err(|x| e(&format!("{topic} subscriber"), x))?,
        );
    }
    {
        let driver = driver.clone();
        let clock = clock.clone();
        let reporter = reporter.clone();
        let drop = drop_command.clone();
        services.push(
            rosrust::service::<CmdJointTrajectory, _>("joint_path_command", move |req| {
                if dropped(&drop) {
                    reporter.line("joint_path_command service: DROPPED: dropped (fault injection)".into());
                    return Ok(CmdJointTrajectoryRes { code: return_code(false) });
                }
                let r = driver.joint_path_command(clock(), &to_trajectory(&req.trajectory));
                reporter.report("joint_path_command service", &r);
                Ok(CmdJointTrajectoryRes { code: return_code(r.is_accepted()) })
            })
            .map_err(|x| e("joint_path_command service", x))?,
        );
    }
    {
        let driver = driver.clone();
        let clock = clock.clone();
        let reporter = reporter.clone();
        services.push(
            rosrust::service::<StopMotion, _>("stop_motion", move |_| {
                let r = driver.stop_motion(clock());
                reporter.report("stop_motion", &r);
                Ok(StopMotionRes { code: return_code(r.is_accepted()) })
            })
            .map_err(|x| e("stop_motion service", x))?,
        );
    }
    for (name, enable) in [("robot_enable", true), ("robot_disable", false)] {
        let driver = driver.clone();
        let clock = clock.clone();
        let reporter = reporter.clone();
        services.push(
            rosrust::service::<Trigger, _>(name, move |_| {
                let (success, message) = if enable {
                    with_progress(
                        "robot_enable: waiting for START_TRAJ_MODE's reply",
                        driver.config().enable_reply_timeout_s,
                        || driver.enable(clock()),
                    )
                } else {
                    driver.disable(clock())
                };
                if success {
                    rosrust::ros_info!("{}: {}", name, message);
                } else {
                    rosrust::ros_err!("{}: {}", name, message);
                }
                reporter.line(format!("{name}: {}: {message}", if success { "ACCEPTED" } else { "REJECTED" }));
                for event in driver.take_events() {
                    if let DriverEvent::Refused(_) = event {
                        continue; // already in the message above
                    }
                    log_event(&event);
                }
                Ok(TriggerRes { success, message })
            })
            .map_err(|x| e(&format!("{name} service"), x))?,
        );
    }

    // I/O relay over its own connection (io_relay's port 50242).
    let io: Arc<IoSlot> = Arc::new(Mutex::new((io, None)));
    {
        let io = io.clone();
        let peer = io_peer.clone();
        services.push(
            rosrust::service::<ReadSingleIO, _>("read_single_io", move |req| {
                let reply = io_call(&io, &peer, Body::ReadSingleIo(ReadSingleIo { address: req.address }));
                Ok(match reply {
                    Ok(Body::ReadSingleIoReply(r)) if r.result_code == io_result::OK => {
                        ReadSingleIORes { message: String::new(), success: true, value: r.value as i32 }
                    }
                    Ok(Body::ReadSingleIoReply(r)) => ReadSingleIORes {
                        message: format!(
                            "read_single_io {}: {} ({})",
                            req.address,
                            io_result::describe(r.result_code),
                            r.result_code
                        ),
                        success: false,
                        value: 0,
                    },
                    Ok(other) => ReadSingleIORes { message: io_unexpected(&other), success: false, value: 0 },
                    Err(m) => ReadSingleIORes { message: m, success: false, value: 0 },
                })
            })
            .map_err(|x| e("read_single_io service", x))?,
        );
    }
    {
        let io = io.clone();
        let peer = io_peer.clone();
        services.push(
            rosrust::service::<WriteSingleIO, _>("write_single_io", move |req| {
                let value = u32::try_from(req.value).unwrap_or(u32::MAX);
                let reply = io_call(&io, &peer, Body::WriteSingleIo(WriteSingleIo { address: req.address, value }));
                Ok(match reply {
                    Ok(Body::WriteSingleIoReply(r)) if r.result_code == io_result::OK => {
                        WriteSingleIORes { message: String::new(), success: true }
                    }
                    Ok(Body::WriteSingleIoReply(r)) => WriteSingleIORes {
                        message: format!(
                            "write_single_io {} = {}: {} ({})",
                            req.address,
                            req.value,
                            io_result::describe(r.result_code),
                            r.result_code
                        ),
                        success: false,
                    },
                    Ok(other) => WriteSingleIORes { message: io_unexpected(&other), success: false },
                    Err(m) => WriteSingleIORes { message: m, success: false },
                })
            })
            .map_err(|x| e("write_single_io service", x))?,
        );
    }
    Ok(Running { _subscribers: subscribers, _services: services, results: reporter })
}

/// Runs `f`, logging `what` with the seconds waited once a second until it returns (START_TRAJ_MODE
/// may take up to `bound_s` on the controller).
fn with_progress<T>(what: &str, bound_s: f64, f: impl FnOnce() -> T) -> T {
    let (done, wait) = std::sync::mpsc::channel::<()>();
    std::thread::scope(|scope| {
        scope.spawn(move || {
            let t0 = Instant::now();
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = wait.recv_timeout(Duration::from_secs(1)) {
                rosrust::ros_info!("{} ({:.0} s of at most {} s)", what, t0.elapsed().as_secs_f64(), bound_s);
            }
        });
        let out = f();
        let _ = done.send(());
        out
    })
}

fn io_unexpected(body: &Body) -> String {
    match body {
        Body::MotionReply(r) => format!("the controller refused the I/O request: {}", r.describe()),
        other => format!("the controller answered the I/O request with message type {}", other.msg_type()),
    }
}

/// One I/O request/reply, connecting first if needed; a failed link is dropped (the next call
/// connects again).
fn io_call(io: &IoSlot, peer: &str, body: Body) -> Result<Body, String> {
    let mut guard = io.lock().unwrap_or_else(|p| p.into_inner());
    let (connect, link) = &mut *guard;
    if link.is_none() {
        *link = Some(connect().map_err(|e| format!("I/O: {e}"))?);
    }
    let l = link.as_mut().expect("just set");
    match l.exchange(&Message::request(body)) {
        Ok(m) => Ok(m.body),
        Err(err) => {
            *link = None;
            Err(format!("I/O request to {peer} failed: {err}"))
        }
    }
}

fn log_event(event: &DriverEvent) {
    match event {
        DriverEvent::Refused(r) => {
            rosrust::ros_err!("{}", r);
        }
        DriverEvent::LinkDown(t) => {
            rosrust::ros_err!("motion: {}", t);
        }
        DriverEvent::LinkUp(t) => {
            rosrust::ros_info!("motion: {}", t);
        }
        DriverEvent::StreamEnded(t) => {
            rosrust::ros_warn!("{}", t);
        }
        DriverEvent::Interrupted { request, sequence, text } => {
            rosrust::ros_err!("motion interrupted ({} {}): {}", request, sequence, text);
        }
        DriverEvent::StatusInvalid(t) => {
            rosrust::ros_err!("{}", t);
        }
    }
}

fn publish_event(event: &DriverEvent, refused: &rosrust::Publisher<MotionRefused>, reporter: &Reporter) {
    log_event(event);
    match event {
        DriverEvent::Refused(r) => {
            reporter.line(format!("{}: REFUSED: {}", r.request, r));
            let msg = MotionRefused {
                header: header(rosrust::now()),
                request: r.request.clone(),
                sequence: r.sequence,
                result: r.result.0,
                result_name: r.result.name().unwrap_or("").to_string(),
                subcode: r.subcode,
                subcode_name: subcode_name(r.result, r.subcode).unwrap_or("").to_string(),
                text: r.text.clone(),
            };
            if let Err(err) = refused.send(msg) {
                rosrust::ros_warn!("cannot publish motion_refused: {}", err);
            }
        }
        DriverEvent::StreamEnded(t) => reporter.line(format!("driver: STOPPED: {t}")),
        DriverEvent::LinkDown(t) => reporter.line(format!("driver: LINK DOWN: {t}")),
        DriverEvent::LinkUp(_) => {}
        DriverEvent::StatusInvalid(t) => reporter.line(format!("driver: BAD STATUS: {t}")),
        DriverEvent::Interrupted { request, sequence, text } => {
            // On motion_refused too (result LINK_FAULT_RESULT): a tracking node stops at once.
            reporter.line(format!("driver: LINK FAULT: {text}"));
            let msg = MotionRefused {
                header: header(rosrust::now()),
                request: request.clone(),
                sequence: *sequence,
                result: LINK_FAULT_RESULT,
                result_name: "LINK_FAULT".into(),
                subcode: 0,
                subcode_name: String::new(),
                text: text.clone(),
            };
            if let Err(err) = refused.send(msg) {
                rosrust::ros_warn!("cannot publish motion_refused: {}", err);
            }
        }
    }
}
