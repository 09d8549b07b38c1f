//! The ROS side of the MotoROS driver, shared by `motoros_driver` (TCP to a YRC1000micro or the
//! emulator) and `mock_motoman_driver` (the in-process emulated firmware): one implementation
//! of motoman_driver's ROS interface (`/work/shared/motoros-interface.md`) over
//! `motomini_dik::motoros::driver::motoman::Driver`, which holds every rule.
//!
//! Threads: a sender (one point or BUSY resend per [`Driver::pump`], events published), a
//! state reader (JOINT_FEEDBACK -> `joint_states` + `feedback_states`, ROBOT_STATUS ->
//! `robot_status`, as motoman_driver's robot_state node), ROS callbacks for the rest.

mod io;
mod state;
// The FollowJointTrajectory action server on this driver (`joint_trajectory_action/*`).
pub mod trajectory_action;

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use motomini_dik::motoros::driver::groups::GroupMap;
use motomini_dik::motoros::driver::link::{LinkError, MotionLink, StateSource};
use motomini_dik::motoros::driver::motoman::{Driver, DriverEvent, Outcome, Pump, LINK_FAULT_RESULT};
use motomini_dik::motoros::driver::streaming::StreamState;
use motomini_dik::motoros::driver::trajectory::{Trajectory, TrajectoryPoint};
use motomini_dik::motoros::wire::simple_message::{subcode_name, tri_state};
use rosrust_msg::industrial_msgs::{
    CmdJointTrajectory, CmdJointTrajectoryRes, ServiceReturnCode, StopMotion, StopMotionRes, TriState,
};
use rosrust_msg::motoman_msgs::{SelectTool, SelectToolRes};
use rosrust_msg::motomini_dik::MotionRefused;
use rosrust_msg::std_msgs::{Header, String as StringMsg};
use rosrust_msg::std_srvs::{Trigger, TriggerRes};
use rosrust_msg::trajectory_msgs::JointTrajectory;

use crate::node::cannot_create;

pub use state::{feedback_vectors, status_msg};

/// Makes a state connection (TCP 50241, or the in-process firmware).
pub type StateConnector = Box<dyn FnMut() -> Result<Box<dyn StateSource>, LinkError> + Send>;
/// Makes an I/O connection (TCP 50242, or the in-process firmware).
pub type IoConnector = Box<dyn FnMut() -> Result<Box<dyn MotionLink>, LinkError> + Send>;
/// The process's monotonic clock (s), shared by the driver and, in the mock, the firmware.
pub type Clock = Arc<dyn Fn() -> f64 + Send + Sync>;
/// Mock fault injection: called for each command message, true when it is to be lost.
pub type DropCommand = Arc<dyn Fn() -> bool + Send + Sync>;

/// What a driver node is made of.
pub struct DriverNode {
    pub driver: Arc<Driver>,
    pub state: StateConnector,
    pub io: IoConnector,
    /// `host:port` of the state and I/O ports, for messages.
    pub state_peer: String,
    pub io_peer: String,
    /// Mock fault injection: true when a command message is to be lost before the driver.
    pub drop_command: Option<DropCommand>,
    pub clock: Clock,
    /// The control groups on the state port besides the arm's (`topic_list`).
    pub groups: GroupMap,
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
            // One a streamed point: rosout only, never the terminal (`node::rosout`).
            Outcome::Accepted(_) => crate::node::rosout::debug(text.clone(), file!(), line!()),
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

pub(crate) fn tri(v: i32) -> TriState {
    TriState { val: if v == tri_state::TRUE || v == tri_state::FALSE { v as i8 } else { TriState::UNKNOWN } }
}

pub(crate) fn header(stamp: rosrust::Time) -> Header {
    Header { seq: 0, stamp, frame_id: String::new() }
}

fn return_code(ok: bool) -> ServiceReturnCode {
    ServiceReturnCode { val: if ok { ServiceReturnCode::SUCCESS } else { ServiceReturnCode::FAILURE } }
}

/// True when the mock's fault injection drops this command message.
fn dropped(drop: &Option<DropCommand>) -> bool {
    drop.as_ref().map(|f| f()).unwrap_or(false)
}

/// Starts the node's threads, topics and services.
pub fn start(node: DriverNode) -> Result<Running, String> {
    let DriverNode { driver, state, io, state_peer, io_peer, drop_command, clock, groups } = node;
    let mut results =
        rosrust::publish::<StringMsg>("~command_result", 5000).map_err(|x| cannot_create("~command_result", x))?;
    results.set_latching(true);
    let reporter = Reporter { publisher: Arc::new(Mutex::new(results)) };
    let (action, mut subscribers) = trajectory_action::start(driver.clone(), clock.clone(), reporter.clone())?;
    let refused =
        rosrust::publish::<MotionRefused>("motion_refused", 100).map_err(|x| cannot_create("motion_refused", x))?;
    let state_out = state::StateOut::advertise(driver.config().joint_names.to_vec(), groups)?;
    spawn_diagnostics(&driver, &clock, &state_peer, &state_out.last_status)?;

    spawn_sender(driver.clone(), clock.clone(), reporter.clone(), refused)?;
    state::spawn_reader(state::StateReader {
        driver: driver.clone(),
        clock: clock.clone(),
        peer: state_peer,
        connect: state,
        action,
        out: state_out,
    })?;

    subscribers.extend(command_subscribers(&driver, &clock, &reporter, &drop_command)?);
    let mut services =
        vec![path_service(&driver, &clock, &reporter, &drop_command)?, stop_service(&driver, &clock, &reporter)?];
    services.extend(enable_services(&driver, &clock, &reporter)?);
    services.push(select_tool_service(&driver, &clock, &reporter)?);
    services.extend(io::services(io, io_peer)?);
    Ok(Running { _subscribers: subscribers, _services: services, results: reporter })
}

/// `/diagnostics` at 1 Hz: the links (the motion link, the age of the last JOINT_FEEDBACK)
/// and the controller (the last `robot_status`).
fn spawn_diagnostics(
    driver: &Arc<Driver>,
    clock: &Clock,
    state_peer: &str,
    last: &state::LastStatus,
) -> Result<(), String> {
    let (driver, clock, last) = (driver.clone(), clock.clone(), last.clone());
    let node = rosrust::name();
    let peers = format!("motion {}, state {state_peer}", driver.peer());
    crate::diagnostics::spawn(move || {
        let motion = match (driver.is_streaming(), driver.stream_state()) {
            (false, _) => "idle",
            (true, StreamState::Streaming) => "streaming points",
            (true, StreamState::Idle) => "sending a path",
        };
        let age_s = driver.latest_feedback().map(|(_, t)| (clock() - t).max(0.0));
        let status = last.lock().unwrap_or_else(|p| p.into_inner()).clone();
        vec![
            crate::diagnostics::link_status(&node, &peers, driver.is_connected(), motion, age_s),
            crate::diagnostics::controller_status(&node, driver.peer(), status.as_ref()),
        ]
    })
}

/// The sender thread: one point per pump; events to the log and to `motion_refused`.
fn spawn_sender(
    driver: Arc<Driver>,
    clock: Clock,
    reporter: Reporter,
    refused: rosrust::Publisher<MotionRefused>,
) -> Result<(), String> {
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
        .map(|_| ())
        .map_err(|x| format!("cannot start the sender thread: {x}"))
}

/// The `joint_path_command` and `joint_command` topics.
fn command_subscribers(
    driver: &Arc<Driver>,
    clock: &Clock,
    reporter: &Reporter,
    drop_command: &Option<DropCommand>,
) -> Result<Vec<rosrust::Subscriber>, String> {
    let mut subscribers = Vec::new();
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
            .map_err(|x| cannot_create(&format!("{topic} subscriber"), x))?,
        );
    }
    Ok(subscribers)
}

/// The `joint_path_command` service.
fn path_service(
    driver: &Arc<Driver>,
    clock: &Clock,
    reporter: &Reporter,
    drop_command: &Option<DropCommand>,
) -> Result<rosrust::Service, String> {
    let driver = driver.clone();
    let clock = clock.clone();
    let reporter = reporter.clone();
    let drop = drop_command.clone();
    rosrust::service::<CmdJointTrajectory, _>("joint_path_command", move |req| {
        if dropped(&drop) {
            reporter.line("joint_path_command service: DROPPED: dropped (fault injection)".into());
            return Ok(CmdJointTrajectoryRes { code: return_code(false) });
        }
        let r = driver.joint_path_command(clock(), &to_trajectory(&req.trajectory));
        reporter.report("joint_path_command service", &r);
        Ok(CmdJointTrajectoryRes { code: return_code(r.is_accepted()) })
    })
    .map_err(|x| cannot_create("joint_path_command service", x))
}

/// The `stop_motion` service.
fn stop_service(driver: &Arc<Driver>, clock: &Clock, reporter: &Reporter) -> Result<rosrust::Service, String> {
    let driver = driver.clone();
    let clock = clock.clone();
    let reporter = reporter.clone();
    rosrust::service::<StopMotion, _>("stop_motion", move |_| {
        let r = driver.stop_motion(clock());
        reporter.report("stop_motion", &r);
        Ok(StopMotionRes { code: return_code(r.is_accepted()) })
    })
    .map_err(|x| cannot_create("stop_motion service", x))
}

/// The `robot_enable` and `robot_disable` services.
fn enable_services(driver: &Arc<Driver>, clock: &Clock, reporter: &Reporter) -> Result<Vec<rosrust::Service>, String> {
    let mut services = Vec::new();
    for (name, enable) in [("robot_enable", true), ("robot_disable", false)] {
        let driver = driver.clone();
        let clock = clock.clone();
        let reporter = reporter.clone();
        services.push(
            rosrust::service::<Trigger, _>(name, move |_| {
                let (success, message) = if enable {
                    with_progress(
                        "robot_enable: waiting for START_TRAJ_MODE's reply",
                        driver.config().enable_timeout_s,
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
            .map_err(|x| cannot_create(&format!("{name} service"), x))?,
        );
    }
    Ok(services)
}

/// The `select_tool` service (motoman_driver's, on the motion link): MOTOMAN_SELECT_TOOL for the
/// group and tool; the controller checks both (INVALID 3004 for a group it lacks, 3017 for a tool
/// outside 0..63), and a refusal is `success: false` naming group, tool, result and subcode.
fn select_tool_service(driver: &Arc<Driver>, clock: &Clock, reporter: &Reporter) -> Result<rosrust::Service, String> {
    let driver = driver.clone();
    let clock = clock.clone();
    let reporter = reporter.clone();
    rosrust::service::<SelectTool, _>("select_tool", move |req| {
        let (success, message) = driver.select_tool(clock(), req.group_number, req.tool_number);
        if success {
            rosrust::ros_info!("{}", message);
        } else {
            rosrust::ros_err!("{}", message);
        }
        reporter.line(format!("select_tool: {}: {message}", if success { "ACCEPTED" } else { "REJECTED" }));
        // Link events (a fault, a reconnect) go out with the sender thread's.
        Ok(SelectToolRes { message: if success { String::new() } else { message }, success })
    })
    .map_err(|x| cannot_create("select_tool service", x))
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
        DriverEvent::Note(t) => {
            rosrust::ros_info!("{}", t);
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
        DriverEvent::Note(t) => reporter.line(format!("driver: {t}")),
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
