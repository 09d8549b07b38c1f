//! Smooth Trajectory Generation (paper Fig. 1, section IV.D): closed-loop DIK tracking of the
//! latched `reference`, streamed to MotoROS (or the mock) one point a message on
//! `joint_command` every `~period`; or, in `~mode: position`, the paper's traditional route
//! (Fig. 13): one `joint_path_command` per data-file point, each awaited; or, in
//! `~mode: trajectory`, the same closed-loop DIK computed ahead on an ideal plant
//! (`motomini_dik::dik::modes::ahead`) and sent as one `joint_path_command` (points every `~period`),
//! which any motoman_driver executes in about the planned time.
//!
//! The control law, limits, latency estimate and streaming rules are library code
//! (`motomini_dik::dik`), and so are the three modes with their stop, done and timeout rules:
//! the streaming session (`dik::modes::session`, behind `StreamIo`), trajectory and position mode
//! (`dik::modes::trajectory_mode`, `dik::modes::position_mode`, behind `PathIo`). This node reads parameters
//! (`config.rs`), moves messages (`ros_io.rs`, `callbacks.rs`), runs the checks before any
//! motion (`checks.rs`) and calls the mode (`modes.rs`). The safety rules:
//! stale `joint_states`/`robot_status`, `in_error`, `e_stopped` or drives off stop streaming at
//! once (the empty `joint_command`), the reason is logged and published on `~status`, and the
//! node exits with status 1 (`~on_fault: exit`) or waits for recovery (`~on_fault: wait`; the
//! node never re-enables the servos itself). In trajectory mode the same rules call the
//! driver's `stop_motion` instead, and the node exits (no resume).
//! SIGINT/SIGTERM (Ctrl-C) stops the arm first, then the node exits; so does the launch's death
//! (the parent roslaunch killed, even with SIGKILL, or the master gone: `os::launch_watch`).
//!
//! Before anything moves (every parameter is checked at start-up, before the node waits for
//! the reference; then, before robot_enable, `motomini_dik::arm::feasibility::preflight`): the
//! whole reference is checked for IK with the tool orientation (each sample's own when the data
//! file has roll/pitch/yaw columns, `per_point_orientation`; else the held one) inside the joint
//! limits on a continuous joint path clear of singularities, and refused with the data-file line, the
//! sample's time and the joint (exit 2, nothing sent); a degenerate path (one point, or
//! shorter than `~degenerate_path_m`) the arm is at ends at once as "already at the goal".
//! Every phase has a timeout parameter (`~startup_timeout_s`, `~enable_timeout_s`,
//! `~service_timeout_s`, `~goal_timeout_s`, `~position_mode_timeout_s`).
//!
//! Every parameter is documented in config/smooth_trajectory_generation.yaml and by
//! `smooth_trajectory_generation --help` (from the code that reads it, `config.rs`).
//!
//! The exit status says how the run ended ([`Exit::code`], docs/tracking.md's table): 0 the goal
//! reached (or already at it), 1 stopped by a fault, 2 refused before any motion (a parameter,
//! the data file, the preflight, robot_enable, a missing input, no master), 3 shut down by the
//! user (SIGINT/SIGTERM, the launch's death) before the goal. Under `scripts/ros roslaunch`
//! it is also the launch's exit status (`outcome.rs`).

use motomini_dik_ros::node::{graph, help, obstacles, params, robot_model, shutdown, start};

mod callbacks;
mod causes;
mod checks;
mod cloud_input;
mod config;
mod hot_msgs;
mod modes;
mod outcome;
mod reference_msg;
mod ros_io;
mod shared;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::dik::guard::Guard;
use motomini_dik::dik::{Gains, Tracker};
use motomini_dik::kinematics::Chain;
use motomini_dik::os::{launch_watch, realtime};
use nalgebra::Matrix3;

use config::{Mode, Params};
use ros_io::Outputs;
use shared::Shared;

/// Set by SIGINT/SIGTERM and by the launch's death (`watch_launch`): every mode stops the arm.
static SIGNALLED: AtomicBool = AtomicBool::new(false);

/// True once the node must stop the arm and exit (a signal, the launch's death, rosrust shut down).
fn shutdown_requested() -> bool {
    SIGNALLED.load(Ordering::SeqCst) || !rosrust::is_ok()
}

/// The nodes this one hears from (`reference`, `joint_states`, `robot_status`) as the master had
/// them once the inputs came ([`graph::Peers`]).
static PEERS: std::sync::OnceLock<graph::Peers> = std::sync::OnceLock::new();

/// A second launch on this master, when it is why the run ends: the master's `shutdown` call
/// (another node registered under this node's name), or a peer of this node replaced by a node
/// of the same name (roslaunch then ends this launch, its required node shut down by the
/// master, or the state stops). None: nothing of the kind.
fn second_launch() -> Option<String> {
    if let Some(reason) = rosrust::shutdown_reason().filter(|_| !SIGNALLED.load(Ordering::SeqCst)) {
        return Some(format!(
            "the master shut this node down: {reason} (a second launch on this master started a node of this name)"
        ));
    }
    let replaced = PEERS.get()?.replaced().ok()?;
    let names: Vec<String> = replaced.iter().map(|(node, then, now)| format!("`{node}` ({then} -> {now})")).collect();
    (!names.is_empty()).then(|| {
        format!(
            "a second launch on this master (or a restart) replaced {} with a node of the same name",
            names.join(", ")
        )
    })
}

/// How a run that started ended ([`Exit::code`]); a refusal before any motion is `run`'s `Err`.
enum Exit {
    /// The goal reached (also: already at it; or reached, then shut down while holding DONE).
    Done,
    /// Stopped by a fault.
    Fault(String),
    /// Shut down by the user (SIGINT/SIGTERM, the launch's death) before the goal.
    Signal,
}

/// The exit status of a run refused before any motion.
const REFUSED: i32 = 2;

impl Exit {
    /// The exit status: 0 done, 1 fault, 3 shut down (2: [`REFUSED`]).
    fn code(&self) -> i32 {
        match self {
            Exit::Done => 0,
            Exit::Fault(_) => 1,
            Exit::Signal => 3,
        }
    }
}

struct Node {
    params: Params,
    shared: Arc<Mutex<Shared>>,
    out: Outputs,
    chain: Chain,
    /// Orientation to hold R_d (base frame) when the reference has no orientation track (with
    /// one: the track's first orientation, unused by the loop, which follows R_d(t)).
    rd: Matrix3<f64>,
    /// The joint limits of the loop (from the parameters, checked at start-up).
    limiter: JointLimiter,
    /// The clearance guard with the scene's spheres (the live ones are added where it is used).
    guard: Guard,
}

fn now_s() -> f64 {
    rosrust::now().seconds()
}

/// Waits until `ready` holds on the shared state (true), `timeout_s` passes or a shutdown
/// comes (false).
fn wait_until<F: FnMut(&Shared) -> bool>(shared: &Arc<Mutex<Shared>>, timeout_s: f64, mut ready: F) -> bool {
    let start = Instant::now();
    while !shutdown_requested() {
        if ready(&shared.lock().unwrap()) {
            return true;
        }
        if start.elapsed().as_secs_f64() > timeout_s {
            return false;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    false
}

/// How often (s) the wait for the inputs says what is still missing, and from where.
const INPUTS_REPORT_S: f64 = 5.0;

/// Waits for the reference, joint_states and robot_status; every [`INPUTS_REPORT_S`] a warning
/// names what is still missing (and the controller the driver should have the state from), and
/// the error at `~startup_timeout_s` the same.
fn wait_for_inputs(node: &Node) -> Result<Option<Exit>, String> {
    let p = &node.params;
    rosrust::ros_info!("waiting for reference, joint_states and robot_status (up to {} s)", p.startup_timeout_s);
    let start = Instant::now();
    loop {
        let left_s = p.startup_timeout_s - start.elapsed().as_secs_f64();
        if wait_until(&node.shared, left_s.clamp(0.0, INPUTS_REPORT_S), |s| {
            s.reference.is_some() && s.feedback.joint.is_some() && s.feedback.status.is_some()
        }) {
            return Ok(None);
        }
        if SIGNALLED.load(Ordering::SeqCst) {
            return Ok(Some(Exit::Signal));
        }
        let waited_s = start.elapsed().as_secs_f64();
        if waited_s >= p.startup_timeout_s || !rosrust::is_ok() {
            break;
        }
        rosrust::ros_warn!(
            "{} after {waited_s:.1} s; still waiting (up to ~startup_timeout_s {} s)",
            missing_inputs(node),
            p.startup_timeout_s
        );
    }
    Err(format!("{} within ~startup_timeout_s {} s", missing_inputs(node), p.startup_timeout_s))
}

/// `nothing received on joint_states, robot_status` and, when the state is what is missing,
/// the controller the driver connects to (`/robot_ip_address`, the driver's ports).
fn missing_inputs(node: &Node) -> String {
    let s = node.shared.lock().unwrap();
    let missing: Vec<&str> = [
        ("reference", s.reference.is_none()),
        ("joint_states", s.feedback.joint.is_none()),
        ("robot_status", s.feedback.status.is_none()),
    ]
    .iter()
    .filter(|(_, m)| *m)
    .map(|(n, _)| *n)
    .collect();
    let no_state = s.feedback.joint.is_none() || s.feedback.status.is_none();
    drop(s);
    let mut text = format!("nothing received on {}", missing.join(", "));
    if no_state {
        text.push_str(&format!(": the driver has no state from the controller {}", controller_address()));
    }
    text
}

/// `at 192.168.255.1 (state port 50241, motion port 50240)`: `/robot_ip_address` (motoman's
/// launch files and this project's set it) and the native driver's ports (MotoROS' defaults
/// when it has none); or how to tell.
fn controller_address() -> String {
    let get_str = |name: &str| rosrust::param(name).and_then(|p| p.get::<String>().ok());
    let get_port = |name: &str, default: i32| rosrust::param(name).and_then(|p| p.get::<i32>().ok()).unwrap_or(default);
    match get_str("/robot_ip_address") {
        Some(ip) => format!(
            "at {ip} (state port {}, motion port {}): is it on, reachable from this PC and running MotoROS? (the driver's log says why it cannot connect)",
            get_port("/motoros_driver/state_port", 50241),
            get_port("/motoros_driver/motion_port", 50240)
        ),
        None => "(no /robot_ip_address parameter: is the driver running?)".into(),
    }
}

fn run() -> Result<Exit, String> {
    let (mut node, _subs) = callbacks::setup()?;
    if let Some(exit) = wait_for_inputs(&node)? {
        return Ok(exit);
    }
    match graph::Peers::take(&["reference", "joint_states", "robot_status"]) {
        Ok(peers) => drop(PEERS.set(peers)),
        Err(e) => {
            rosrust::ros_warn!("the nodes of the inputs could not be asked from the master: {e}");
        }
    }

    let msg = node.shared.lock().unwrap().reference.clone().expect("waited");
    let Some((reference, path)) = node.prepare(&msg)? else {
        return Ok(node.finish_at_goal());
    };
    node.enable()?;
    let p = &node.params;
    match p.mode {
        Mode::Position => Ok(node.run_position(&msg, &path.0)),
        Mode::Trajectory => {
            rosrust::ros_info!(
                "trajectory mode: {} ({} samples, planned {:.3} s) computed ahead, sent as one joint_path_command: {}",
                msg.path_file,
                msg.points.len(),
                msg.duration_s,
                gains_text(&p.tracker.gains)
            );
            Ok(node.run_trajectory(&reference))
        }
        Mode::Streaming => {
            let mut tracker =
                Tracker::new(node.chain.clone(), reference, node.rd, node.limiter.clone(), p.tracker.clone())
                    .map_err(|e| e.to_string())?;
            tracker.set_guard(node.current_guard()).map_err(|e| format!("parameter ~avoidance: {e}"))?;
            rosrust::ros_info!(
                "tracking {} ({} samples, planned {:.3} s): {} latency {:?}",
                msg.path_file,
                msg.points.len(),
                msg.duration_s,
                gains_text(&p.tracker.gains),
                p.tracker.latency
            );
            Ok(node.run_streaming(tracker))
        }
    }
}

/// The law's gains as the run's start is logged in every mode: `K <gain> k <damping> feedforward
/// <on>`.
fn gains_text(gains: &Gains) -> String {
    format!("K {} k {} feedforward {}", gains.gain, gains.damping, gains.feedforward)
}

/// The launch's death (the parent killed, even with SIGKILL; the master gone) takes the Ctrl-C
/// path (`os::launch_watch`): SIGTERM from the kernel, and a thread polling the parent (every
/// 0.2 s) and the master (every 1 s).
fn watch_launch() {
    if let Err(e) = launch_watch::request_parent_death_signal() {
        rosrust::ros_warn!("{e}: the launch's death is seen by polling the parent only");
    }
    let mut watch = launch_watch::LaunchWatch::new(launch_watch::parent_pid());
    std::thread::spawn(move || {
        let mut k = 0u64;
        while !SIGNALLED.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(200));
            k += 1;
            let master = (k % 5 == 0).then(|| rosrust::param("/rosdistro").is_some_and(|p| p.exists().is_ok()));
            if let Some(lost) = watch.observe(launch_watch::parent_pid(), master) {
                rosrust::ros_err!("{lost}: stopping the arm (as on SIGINT/SIGTERM)");
                eprintln!("smooth_trajectory_generation: {lost}: stopping the arm");
                SIGNALLED.store(true, Ordering::SeqCst);
                break;
            }
        }
    });
}

/// `~realtime_priority`, checked.
fn realtime_priority() -> Result<i32, String> {
    let p = params::param_f64(
        "~realtime_priority",
        50.0,
        "SCHED_FIFO priority of the node's threads, in [0, 99] (0: normal scheduling; not permitted: a warning and a raised nice value)",
    )?;
    if !((0.0..=99.0).contains(&p) && p.fract() == 0.0) {
        return Err(format!(
            "parameter ~realtime_priority: {p} must be a whole number in [0, 99] (0: normal scheduling)"
        ));
    }
    Ok(p as i32)
}

/// Real-time scheduling, before the subscriptions' threads are started (they inherit it).
fn request_realtime() -> Result<(), String> {
    let rt = realtime::request(realtime_priority()?);
    if rt.is_full() {
        rosrust::ros_info!("{rt}");
    } else {
        rosrust::ros_warn!("{rt}: under load the loop may miss cycles (SCHED_FIFO needs CAP_SYS_NICE or `ulimit -r`, the memory lock `ulimit -l unlimited`)");
    }
    Ok(())
}

const ABOUT: &str = "Smooth Trajectory Generation (paper Fig. 1): closed-loop differential-IK tracking of the latched `reference` (from path_planning_input), streamed to a MotoROS driver on joint_command (or sent as joint_path_command in trajectory/position mode). Exit status: 0 goal reached, 1 stopped by a fault, 2 refused before any motion, 3 shut down by the user (docs/tracking.md).";

fn main() {
    help::print_and_exit_if_requested("smooth_trajectory_generation", ABOUT, || {
        let p = config::read_params()?;
        realtime_priority()?;
        params::robot_chain(&p.robot_description, &p.base_frame, &p.tip_frame).map(drop)
    });
    // Our own SIGINT/SIGTERM handler: the loop must stop the arm before the node goes away.
    start::init_or_exit("smooth_trajectory_generation", false, REFUSED);
    // The kernel's parent-death signal is a SIGTERM too (`watch_launch`): a signal that comes
    // with the parent gone is the launch's death, and is said so (the watch's poll may not come
    // before the exit).
    let parent = launch_watch::parent_pid();
    if let Err(e) = ctrlc::set_handler(move || {
        if let Some(lost) = launch_watch::LaunchWatch::new(parent).observe(launch_watch::parent_pid(), None) {
            rosrust::ros_err!("{lost}: stopping the arm (as on SIGINT/SIGTERM)");
            eprintln!("smooth_trajectory_generation: {lost}: stopping the arm");
        }
        SIGNALLED.store(true, Ordering::SeqCst)
    }) {
        eprintln!("smooth_trajectory_generation: cannot install the signal handler: {e}");
        std::process::exit(REFUSED);
    }
    if let Err(e) = request_realtime() {
        eprintln!("smooth_trajectory_generation: {e}");
        rosrust::ros_err!("{e}");
        std::process::exit(REFUSED);
    }
    watch_launch();
    let (code, by_itself) = match run() {
        Ok(exit) => {
            if let Exit::Fault(why) = &exit {
                rosrust::ros_err!("smooth_trajectory_generation: exiting after a fault: {why}");
            }
            (exit.code(), !SIGNALLED.load(Ordering::SeqCst))
        }
        Err(e) => {
            rosrust::ros_err!("smooth_trajectory_generation: {e}");
            // Also on stdout: with output="log" roslaunch keeps it in the node's log file.
            println!("ERROR smooth_trajectory_generation: {e}");
            eprintln!("smooth_trajectory_generation: {e}");
            (REFUSED, !SIGNALLED.load(Ordering::SeqCst))
        }
    };
    rosrust::ros_info!("smooth_trajectory_generation: exiting with status {code}");
    // Let the last messages (empty command, status, rosout) leave before the process ends.
    std::thread::sleep(Duration::from_millis(300));
    shutdown::leave_graph();
    // Under `scripts/ros roslaunch`: the outcome for the wrapper, and the launch ended by us.
    outcome::report(code, by_itself, || SIGNALLED.load(Ordering::SeqCst));
    std::process::exit(code);
}
