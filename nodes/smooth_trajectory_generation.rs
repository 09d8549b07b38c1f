//! Smooth Trajectory Generation (paper Fig. 1, section IV.D): closed-loop DIK tracking of the
//! latched `reference`, streamed to MotoROS (or the mock) one point a message on
//! `joint_command` every `~period`; or, in `~mode: position`, the paper's traditional route
//! (Fig. 13): one `joint_path_command` per data-file point, each awaited; or, in
//! `~mode: trajectory`, the same closed-loop DIK computed ahead on an ideal plant
//! (`motomini_dik::dik::ahead`) and sent as one `joint_path_command` (points every `~period`),
//! which any motoman_driver executes in about the planned time.
//!
//! The control law, limits, latency estimate and streaming rules are library code
//! (`motomini_dik::dik`), and so is the streaming session with its stop and restart rules
//! (`motomini_dik::dik::session`, the node's driver behind `StreamIo`); this node reads
//! parameters, moves messages and calls the session once a period. The safety rules:
//! stale `joint_states`/`robot_status`, `in_error`, `e_stopped` or drives off stop streaming at
//! once (the empty `joint_command`), the reason is logged and published on `~status`, and the
//! node exits with status 1 (`~on_fault: exit`) or waits for recovery (`~on_fault: wait`; the
//! node never re-enables the servos itself). In trajectory mode the same rules call the
//! driver's `stop_motion` instead, and the node exits (no resume).
//! SIGINT/SIGTERM (Ctrl-C) stops the arm first, then the node exits; so does the launch's death
//! (the parent roslaunch killed, even with SIGKILL, or the master gone: `dik::launch_watch`).
//!
//! Before anything moves (every parameter is checked at start-up, before the node waits for
//! the reference; then, before robot_enable, `motomini_dik::dik::feasibility::preflight`): the
//! whole reference is checked for IK with the tool orientation (each sample's own when the data
//! file has roll/pitch/yaw columns, `per_point_orientation`; else the held one) inside the joint
//! limits on a continuous joint path clear of singularities, and refused with the data-file line, the
//! sample's time and the joint (exit 1, nothing sent); a degenerate path (one point, or
//! shorter than `~degenerate_path_m`) the arm is at ends at once as "already at the goal".
//! Every phase has a timeout parameter (`~startup_timeout_s`, `~enable_timeout_s`,
//! `~service_timeout_s`, `~goal_timeout_s`, `~position_mode_timeout_s`).
//!
//! Every parameter is documented in config/smooth_trajectory_generation.yaml.

use motomini_dik_ros::node::params::{self, param_bool, param_f64};
use motomini_dik_ros::node::{obstacles, shutdown};

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use motomini_dik::datafile::PathPoint;
use motomini_dik::dik::ahead::{joint_trajectory, AheadTrajectory};
use motomini_dik::dik::approach::{self, ApproachMode};
use motomini_dik::dik::feasibility::{self, FeasibilityOptions};
use motomini_dik::dik::guard::{
    Guard, GuardConfig, LiveSet, LiveUpdate, MotionBlocked, DEFAULT_APPROACH_TIME_S, DEFAULT_MAX_LIVE_SPHERES,
    DEFAULT_SLOW_DISTANCE_M,
};
use motomini_dik::dik::latency::EstimatorConfig;
use motomini_dik::dik::law::task_error;
use motomini_dik::dik::limits::{
    DEFAULT_BRAKE_ACCEL_RAD_S2, DEFAULT_JOINT_LIMIT_MARGIN_RAD, DEFAULT_VELOCITY_FRACTION,
};
use motomini_dik::dik::session::{
    Diagnostics, LogLevel, OnFault, SessionConfig, SessionStep, StatusReport, StreamIo, StreamingSession,
};
use motomini_dik::dik::stream::{PointClock, DEFAULT_STREAM_LEAD_S, DEFAULT_STREAM_MAX_GAP_S};
use motomini_dik::dik::supervisor::{DriverFeedback, JointSample, StatusSample, RECENT_LEN};
use motomini_dik::dik::timing::RunStats;
use motomini_dik::dik::tracker::ONSET_RAD;
use motomini_dik::dik::{launch_watch, position, realtime, retime};
use motomini_dik::dik::{
    Gains, JointLimiter, LatencyMode, Measured, Preset, SingularityRule, StatusCode, Tracker, TrackerConfig,
};
use motomini_dik::kinematics::{Chain, JointVector, DOF};
use motomini_dik::motoros::driver::motoman::PATH_START_TOLERANCE_RAD;
use motomini_dik::planner::swept::ArmModel;
use motomini_dik::planner::{ArmParams, Scene};
use motomini_dik::reference::{OrientationSample, Reference, ReferenceSample};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use rosrust_msg::geometry_msgs::{
    Point, Pose as PoseMsg, PoseStamped, Quaternion as QuaternionMsg, Vector3 as RosVector3,
};
use rosrust_msg::industrial_msgs::{CmdJointTrajectory, CmdJointTrajectoryReq, RobotStatus};
use rosrust_msg::motomini_dik::{Reference as ReferenceMsg, TrackingError, TrackingStatus};
use rosrust_msg::sensor_msgs::JointState;
use rosrust_msg::std_msgs::Header;
use rosrust_msg::std_srvs::{Trigger, TriggerReq};
use rosrust_msg::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};

// ---------------------------------------------------------------- parameters

fn param_string(name: &str, default: &str) -> Result<String, String> {
    Ok(params::param_string(name)?.unwrap_or_else(|| default.to_string()))
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Mode {
    Streaming,
    Position,
    Trajectory,
}

struct Params {
    mode: Mode,
    period_s: f64,
    tracker: TrackerConfig,
    velocity_fraction: f64,
    margin_rad: f64,
    brake_accel_rad_s2: f64,
    stream_lead_s: f64,
    stream_max_gap_s: f64,
    stale_state_s: f64,
    on_fault: OnFault,
    exit_when_done: bool,
    startup_timeout_s: f64,
    arrival_tolerance_m: f64,
    robot_description: String,
    base_frame: String,
    tip_frame: String,
    position_tolerance_rad: f64,
    position_timeout_s: f64,
    enable_timeout_s: f64,
    service_timeout_s: f64,
    degenerate_path_m: f64,
    /// `~scene`: the spheres the clearance guard keeps the whole arm clear of (None: only the
    /// live ones of the `obstacles` topic).
    scene: Option<Scene>,
    scene_file: String,
    guard: GuardConfig,
    on_path_collision: OnPathCollision,
    /// `~approach`: plan the approach to the path's start (default) or refuse away from it.
    approach: ApproachMode,
}

/// `~on_path_collision`: what the preflight does with a path the guard would halt on.
#[derive(Clone, Copy, Debug, PartialEq)]
enum OnPathCollision {
    /// Refuse it before anything moves (default).
    Refuse,
    /// Start, and let the online guard halt the arm.
    Guard,
}

fn read_params() -> Result<Params, String> {
    let mode = match param_string("~mode", "streaming")?.as_str() {
        "streaming" => Mode::Streaming,
        "position" => Mode::Position,
        "trajectory" => Mode::Trajectory,
        other => return Err(format!("parameter ~mode: `{other}`: expected `streaming`, `position` or `trajectory`")),
    };
    // Every default is the library's (TrackerConfig::default(), dik::limits, dik::stream,
    // dik::guard); config/smooth_trajectory_generation.yaml repeats them (core/tests/config_defaults.rs).
    let d = TrackerConfig::default();
    let preset_name = param_string("~preset", "fast")?;
    let base = match preset_name.as_str() {
        "custom" => Gains { gain: f64::NAN, damping: f64::NAN, feedforward: true },
        name => Preset::from_name(name).map_err(|e| format!("parameter ~preset: {e}"))?.gains(),
    };
    let gains = Gains {
        gain: param_f64("~gain", base.gain)?,
        damping: param_f64("~damping", base.damping)?,
        feedforward: param_bool("~feedforward", d.gains.feedforward)?,
    };
    gains.validate().map_err(|e| {
        format!("parameters ~preset/~gain/~damping: {e} (with ~preset: custom set both ~gain and ~damping)")
    })?;
    let default_prior_s = match d.latency {
        LatencyMode::Auto { prior_s } | LatencyMode::Fixed(prior_s) => prior_s,
        LatencyMode::Off => 0.0,
    };
    let prior_s = param_f64("~latency_prior_s", default_prior_s)?;
    let latency = LatencyMode::parse(&param_string("~latency_compensation", "auto")?, prior_s)
        .map_err(|e| format!("parameter ~latency_compensation: {e}"))?;
    let estimator = EstimatorConfig {
        max_delay_s: param_f64("~latency_max_s", d.estimator.max_delay_s)?,
        window_s: param_f64("~latency_window_s", d.estimator.window_s)?,
        ..EstimatorConfig::default()
    };
    estimator.validate().map_err(|e| format!("parameters ~latency_max_s/~latency_window_s: {e}"))?;
    let singularity = SingularityRule {
        warn: param_f64("~singularity_warn", d.singularity.warn)?,
        halt: param_f64("~singularity_halt", d.singularity.halt)?,
        max_extra_damping: param_f64("~singularity_max_extra_damping", d.singularity.max_extra_damping)?,
    };
    singularity.validate().map_err(|e| format!("parameters ~singularity_*: {e}"))?;
    let period_s = param_f64("~period", 0.025)?;
    if !(0.004..=0.2).contains(&period_s) {
        return Err(format!("parameter ~period: {period_s} s must be in [0.004, 0.2]"));
    }
    let on_fault = match param_string("~on_fault", "exit")?.as_str() {
        "exit" => OnFault::Exit,
        "wait" => OnFault::Wait,
        other => return Err(format!("parameter ~on_fault: `{other}`: expected `exit` or `wait`")),
    };
    let positive = |name: &str, default: f64| -> Result<f64, String> {
        let v = param_f64(name, default)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(format!("parameter {name}: {v} must be > 0"))
        }
    };
    let tracker = TrackerConfig {
        gains,
        singularity,
        dls_refinement: {
            let n = param_f64("~dls_refinement", d.dls_refinement as f64)?;
            if !((0.0..=5.0).contains(&n) && n.fract() == 0.0) {
                return Err(format!("parameter ~dls_refinement: {n} must be an integer in [0, 5]"));
            }
            n as usize
        },
        max_correction: (
            positive("~max_correction_speed_m_s", d.max_correction.0)?,
            positive("~max_correction_rate_rad_s", d.max_correction.1)?,
        ),
        latency,
        estimator,
        estimate_every: d.estimate_every,
        start_tolerance: (
            positive("~start_tolerance_m", d.start_tolerance.0)?,
            positive("~start_tolerance_rad", d.start_tolerance.1)?,
        ),
        goal_tolerance: (
            positive("~goal_tolerance_m", d.goal_tolerance.0)?,
            positive("~goal_tolerance_rad", d.goal_tolerance.1)?,
        ),
        settle_s: param_f64("~settle_time_s", d.settle_s)?,
        goal_timeout_s: positive("~goal_timeout_s", d.goal_timeout_s)?,
        max_deviation_rad: positive("~max_deviation_rad", d.max_deviation_rad)?,
        deviation_cycles: d.deviation_cycles,
        collision_halt_timeout_s: positive("~collision_halt_timeout_s", d.collision_halt_timeout_s)?,
    };
    // The clearance guard: the scene's spheres and margin (arm.min_clearance_m).
    let scene_file = param_string("~scene", "")?;
    let scene = if scene_file.is_empty() {
        None
    } else {
        Some(Scene::read(&scene_file).map_err(|e| format!("parameter ~scene: {e}"))?)
    };
    let base_frame = param_string("~base_frame", "base")?;
    if let Some(sc) = &scene {
        if sc.frame != base_frame {
            return Err(format!(
                "parameter ~scene: {scene_file}: frame `{}` is not the trajectory node's ~base_frame `{base_frame}`",
                sc.frame
            ));
        }
    }
    let guard = GuardConfig {
        margin_m: scene.as_ref().map(|sc| sc.arm.min_clearance_m).unwrap_or(ArmParams::default().min_clearance_m),
        slow_distance_m: param_f64("~collision_slow_distance_m", DEFAULT_SLOW_DISTANCE_M)?,
        approach_time_s: param_f64("~collision_approach_time_s", DEFAULT_APPROACH_TIME_S)?,
        max_live_spheres: {
            let n = param_f64("~max_live_spheres", DEFAULT_MAX_LIVE_SPHERES as f64)?;
            if !(n >= 1.0 && n.fract() == 0.0 && n <= u32::MAX as f64) {
                return Err(format!("parameter ~max_live_spheres: {n} must be a whole number of spheres >= 1"));
            }
            n as usize
        },
    };
    guard.validate().map_err(|e| format!("parameters ~collision_slow_distance_m/~collision_approach_time_s/~max_live_spheres (or the scene's arm.min_clearance_m): {e}"))?;
    let on_path_collision = match param_string("~on_path_collision", "refuse")?.as_str() {
        "refuse" => OnPathCollision::Refuse,
        "guard" => OnPathCollision::Guard,
        other => return Err(format!("parameter ~on_path_collision: `{other}`: expected `refuse` or `guard`")),
    };
    // Every value is checked here, before the node waits for anything or touches the robot.
    if !(0.0..=estimator.max_delay_s.max(1.0)).contains(&prior_s) {
        return Err(format!(
            "parameter ~latency_prior_s: {prior_s} s must be in [0, {}] s",
            estimator.max_delay_s.max(1.0)
        ));
    }
    tracker.validate().map_err(|e| {
        format!("parameters ~start_tolerance_*/~goal_tolerance_*/~settle_time_s/~goal_timeout_s/~max_*: {e}")
    })?;
    let velocity_fraction = param_f64("~velocity_limit_fraction", DEFAULT_VELOCITY_FRACTION)?;
    if !(velocity_fraction > 0.0 && velocity_fraction <= 1.0) {
        return Err(format!("parameter ~velocity_limit_fraction: {velocity_fraction} must be in (0, 1] (a fraction of the URDF's joint velocity limits)"));
    }
    let brake_accel_rad_s2 = positive("~brake_accel_rad_s2", DEFAULT_BRAKE_ACCEL_RAD_S2)?;
    let margin_rad = param_f64("~joint_limit_margin_rad", DEFAULT_JOINT_LIMIT_MARGIN_RAD)?;
    if !(margin_rad >= 0.0) {
        return Err(format!("parameter ~joint_limit_margin_rad: {margin_rad} must be >= 0"));
    }
    let stream_lead_s = param_f64("~stream_lead_s", DEFAULT_STREAM_LEAD_S)?;
    let stream_max_gap_s = param_f64("~stream_max_gap_s", DEFAULT_STREAM_MAX_GAP_S)?;
    // The stream's own rules (the driver's queue and idle timeout); the message names the value.
    // (PointClock's messages start with the value's name: "stream_lead_s 5 must be ...".)
    if let Err(e) = PointClock::new(stream_lead_s, DEFAULT_STREAM_MAX_GAP_S) {
        return Err(format!("parameter ~{}", e.replacen(' ', ": ", 1)));
    }
    if let Err(e) = PointClock::new(DEFAULT_STREAM_LEAD_S, stream_max_gap_s) {
        return Err(format!("parameter ~{}", e.replacen(' ', ": ", 1)));
    }
    Ok(Params {
        mode,
        period_s,
        tracker,
        velocity_fraction,
        margin_rad,
        brake_accel_rad_s2,
        stream_lead_s,
        stream_max_gap_s,
        stale_state_s: positive("~stale_state_timeout_s", 0.2)?,
        on_fault,
        exit_when_done: param_bool("~exit_when_done", false)?,
        startup_timeout_s: positive("~startup_timeout_s", 60.0)?,
        arrival_tolerance_m: positive("~arrival_tolerance_m", 0.0005)?,
        robot_description: param_string("~robot_description_param", "robot_description")?,
        base_frame,
        tip_frame: param_string("~tip_frame", "tool0")?,
        position_tolerance_rad: positive("~position_mode_tolerance_rad", 0.001)?,
        position_timeout_s: positive("~position_mode_timeout_s", 20.0)?,
        enable_timeout_s: positive("~enable_timeout_s", 10.0)?,
        service_timeout_s: positive("~service_timeout_s", 10.0)?,
        degenerate_path_m: positive("~degenerate_path_m", 0.001)?,
        scene,
        scene_file,
        guard,
        on_path_collision,
        approach: ApproachMode::parse(&param_string("~approach", "plan")?)
            .map_err(|e| format!("parameter ~approach: {e}"))?,
    })
}

// ---------------------------------------------------------------- shared state from callbacks

/// What the callbacks fill: the driver's feedback (safety rules in the library) and the reference.
#[derive(Default)]
struct Shared {
    feedback: DriverFeedback,
    reference: Option<ReferenceMsg>,
    /// The live obstacles of the `obstacles` topic as the subscriber last finished them (its
    /// spheres, or why they hold the arm) and a counter of changes: swapped in whole.
    live: Arc<LiveUpdate>,
    live_version: u64,
}

fn now_s() -> f64 {
    rosrust::now().seconds()
}

// ---------------------------------------------------------------- messages out

struct Outputs {
    command: rosrust::Publisher<JointTrajectory>,
    status: rosrust::Publisher<TrackingStatus>,
    error: rosrust::Publisher<TrackingError>,
    desired: rosrust::Publisher<PoseStamped>,
    actual: rosrust::Publisher<PoseStamped>,
    joint_names: Vec<String>,
    frame_id: String,
}

impl Outputs {
    fn point(&self, q: &JointVector, qdot: &JointVector, time_from_start_s: f64) {
        let msg = JointTrajectory {
            header: Header { seq: 0, stamp: rosrust::now(), frame_id: String::new() },
            joint_names: self.joint_names.clone(),
            points: vec![JointTrajectoryPoint {
                positions: q.iter().copied().collect(),
                velocities: qdot.iter().copied().collect(),
                accelerations: vec![],
                effort: vec![],
                time_from_start: rosrust::Duration::from_nanos((time_from_start_s * 1e9).round() as i64),
            }],
        };
        let _ = self.command.send(msg);
    }

    /// The empty message: MotoROS stops streaming at once.
    fn stop_stream(&self) {
        let msg = JointTrajectory {
            header: Header { seq: 0, stamp: rosrust::now(), frame_id: String::new() },
            joint_names: self.joint_names.clone(),
            points: vec![],
        };
        let _ = self.command.send(msg);
    }

    fn header(&self, stamp_s: f64) -> Header {
        Header { seq: 0, stamp: rosrust::Time::from_nanos((stamp_s * 1e9) as i64), frame_id: self.frame_id.clone() }
    }

    fn pose(&self, stamp_s: f64, position: &Vector3<f64>, rotation: &Matrix3<f64>) -> PoseStamped {
        let q = UnitQuaternion::from_matrix(rotation);
        PoseStamped {
            header: self.header(stamp_s),
            pose: PoseMsg {
                position: Point { x: position.x, y: position.y, z: position.z },
                orientation: QuaternionMsg { x: q.i, y: q.j, z: q.k, w: q.w },
            },
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn status(
        &self,
        code: StatusCode,
        message: String,
        scale: f64,
        sigma: f64,
        damping: f64,
        latency_used: f64,
        latency_est: Option<f64>,
        joint: Option<usize>,
    ) {
        self.status_with_clearance(code, message, scale, sigma, damping, latency_used, latency_est, joint, f64::NAN);
    }

    /// `~status` with the guard's whole-arm clearance of the command (m).
    #[allow(clippy::too_many_arguments)]
    fn status_with_clearance(
        &self,
        code: StatusCode,
        message: String,
        scale: f64,
        sigma: f64,
        damping: f64,
        latency_used: f64,
        latency_est: Option<f64>,
        joint: Option<usize>,
        clearance_m: f64,
    ) {
        let _ = self.status.send(TrackingStatus {
            header: self.header(now_s()),
            code: code.code(),
            message,
            velocity_scale: scale,
            min_singular_value: sigma,
            damping,
            latency_used_s: latency_used,
            latency_estimate_s: latency_est.unwrap_or(-1.0),
            limiting_joint: joint.map(|j| j as i8).unwrap_or(-1),
            clearance_m,
        });
    }

    /// `~tracking_error`, `~desired_pose` (with the measurement's R_d: the reference's R_d(t),
    /// or the held one) and `~actual_pose` (with the arm's rotation `actual_rotation`) of one
    /// measurement.
    fn measured(&self, m: &Measured, actual_rotation: &Matrix3<f64>) {
        let _ = self.error.send(TrackingError {
            header: self.header(m.stamp_s),
            position_m: RosVector3 { x: m.error[0], y: m.error[1], z: m.error[2] },
            position_norm_m: m.error.fixed_rows::<3>(0).norm(),
            orientation_rad: RosVector3 { x: m.error[3], y: m.error[4], z: m.error[5] },
            orientation_norm_rad: m.error.fixed_rows::<3>(3).norm(),
            reference_time_s: m.reference_time_s.unwrap_or(-1.0),
        });
        let _ = self.desired.send(self.pose(m.stamp_s, &m.desired_position_m, &m.desired_rotation));
        let _ = self.actual.send(self.pose(m.stamp_s, &m.actual_position_m, actual_rotation));
    }

    fn stopped(&self, code: StatusCode, message: &str, tracker: Option<&Tracker>) {
        let (used, est) = tracker.map(|t| (t.latency_s(), t.latency_estimate_s())).unwrap_or((0.0, None));
        self.status(code, message.to_string(), 0.0, f64::NAN, f64::NAN, used, est, None);
    }

    /// `~status` from the streaming session.
    fn report(&self, r: &StatusReport) {
        self.status_with_clearance(
            r.code,
            r.message.to_string(),
            r.velocity_scale,
            r.min_singular_value,
            r.damping,
            r.latency_used_s,
            r.latency_estimate_s,
            r.limiting_joint,
            r.clearance_m,
        );
    }

    /// What a session cycle leaves to publish, in its order: the cycle's `~status`, the
    /// measurement (`~tracking_error`, `~desired_pose`, `~actual_pose`), DONE at the goal.
    fn diagnostics(&self, d: &Diagnostics) {
        if let Some(r) = &d.status {
            self.report(r);
        }
        if let Some((m, actual_rotation)) = &d.measured {
            self.measured(m, actual_rotation);
        }
        if let Some(r) = &d.done {
            self.report(r);
        }
    }
}

/// The driver as the streaming session sees it: `joint_command`, the callbacks' feedback, the
/// live obstacles of `obstacles`, rosout.
struct NodeIo<'a> {
    node: &'a Node,
    /// The version of the live obstacle set the guard has.
    live_version: u64,
    /// The origin of the loop's own wall clock.
    wall: Instant,
}

impl StreamIo for NodeIo<'_> {
    fn send_point(&mut self, q_rad: &JointVector, qdot_rad_s: &JointVector, time_from_start_s: f64) {
        self.node.out.point(q_rad, qdot_rad_s, time_from_start_s);
    }

    fn end_stream(&mut self) {
        self.node.out.stop_stream();
    }

    fn feedback<R>(&mut self, f: impl FnOnce(&mut DriverFeedback) -> R) -> R {
        f(&mut self.node.shared.lock().unwrap().feedback)
    }

    fn wall_s(&mut self) -> f64 {
        self.wall.elapsed().as_secs_f64()
    }

    fn take_live(&mut self) -> Option<LiveUpdate> {
        let live = {
            let s = self.node.shared.lock().unwrap();
            if s.live_version == self.live_version {
                return None;
            }
            self.live_version = s.live_version;
            Arc::clone(&s.live)
        };
        Some((*live).clone())
    }

    fn log(&mut self, level: LogLevel, message: std::fmt::Arguments<'_>) {
        match level {
            LogLevel::Info => {
                rosrust::ros_info!("{message}");
            }
            LogLevel::Warn => {
                rosrust::ros_warn!("{message}");
            }
            LogLevel::Error => {
                rosrust::ros_err!("{message}");
            }
        }
    }
}

// ---------------------------------------------------------------- the node

/// Calls the driver's stop_motion (position mode: a whole trajectory may be executing).
fn stop_motion() {
    match rosrust::client::<rosrust_msg::industrial_msgs::StopMotion>("stop_motion") {
        Ok(c) => {
            if let Err(e) = c.req(&rosrust_msg::industrial_msgs::StopMotionReq {}) {
                rosrust::ros_err!("stop_motion call failed: {e}");
            }
        }
        Err(e) => {
            rosrust::ros_err!("stop_motion unavailable: {e}");
        }
    }
}

static SIGNALLED: AtomicBool = AtomicBool::new(false);

enum Exit {
    Done,
    Fault(String),
    Signal,
}

struct Node {
    params: Params,
    shared: Arc<Mutex<Shared>>,
    out: Outputs,
    chain: Chain,
    joint_names: Vec<String>,
    /// Orientation to hold R_d (base frame) when the reference has no orientation track (with
    /// one: the track's first orientation, unused by the loop, which follows R_d(t)).
    rd: Matrix3<f64>,
    /// The joint limits of the loop (from the parameters, checked at start-up).
    limiter: JointLimiter,
    /// The clearance guard with the scene's spheres (the live ones are added where it is used).
    guard: Guard,
}

fn wait_until<F: FnMut(&Shared) -> bool>(shared: &Arc<Mutex<Shared>>, timeout_s: f64, mut ready: F) -> bool {
    let start = Instant::now();
    while rosrust::is_ok() && !SIGNALLED.load(Ordering::SeqCst) {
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

/// A message quaternion as a unit quaternion (normalised; a zero or non-finite one is an error).
fn unit_quaternion(o: &QuaternionMsg) -> Option<UnitQuaternion<f64>> {
    let q = Quaternion::new(o.w, o.x, o.y, o.z);
    let n = q.norm();
    (n.is_finite() && n > 0.5).then(|| UnitQuaternion::from_quaternion(q))
}

/// The Reference (with its orientation track when `per_point_orientation`) from the message.
fn reference_from_msg(msg: &ReferenceMsg) -> Result<Reference, String> {
    let samples = msg
        .points
        .iter()
        .map(|p| ReferenceSample {
            time_s: p.time_from_start_s,
            position_m: Vector3::new(p.position.x, p.position.y, p.position.z),
            velocity_m_s: Vector3::new(p.velocity.x, p.velocity.y, p.velocity.z),
        })
        .collect();
    let lines: Vec<usize> = msg.path_lines.iter().map(|&l| l as usize).collect();
    let mut reference = Reference::from_samples(msg.period_s, msg.duration_s, samples)
        .map_err(|e| format!("reference from {}: {e}", msg.path_file))?;
    if msg.per_point_orientation {
        if msg.hold_current_orientation {
            return Err(format!("reference from {}: per_point_orientation and hold_current_orientation are both set: one orientation rule only", msg.path_file));
        }
        let mut track = Vec::with_capacity(msg.points.len());
        for (k, p) in msg.points.iter().enumerate() {
            let rotation = unit_quaternion(&p.orientation).ok_or_else(|| {
                format!(
                    "reference from {}: point {k}: orientation ({}, {}, {}, {}) is not a rotation (zero or not finite)",
                    msg.path_file, p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w
                )
            })?;
            track.push(OrientationSample {
                rotation,
                angular_velocity_rad_s: Vector3::new(p.angular_velocity.x, p.angular_velocity.y, p.angular_velocity.z),
            });
        }
        reference = reference.with_orientations(track).map_err(|e| format!("reference from {}: {e}", msg.path_file))?;
        if !(msg.path_orientations.is_empty() || msg.path_orientations.len() == msg.path_points.len()) {
            return Err(format!(
                "reference from {}: {} path_orientations for {} path_points",
                msg.path_file,
                msg.path_orientations.len(),
                msg.path_points.len()
            ));
        }
        if let Some(i) = msg.path_orientations.iter().position(|o| unit_quaternion(o).is_none()) {
            return Err(format!(
                "reference from {}: path point {i}: orientation is not a rotation (zero or not finite)",
                msg.path_file
            ));
        }
    }
    if msg.path_times_s.is_empty() {
        return Ok(reference);
    }
    reference.with_path(&msg.path_times_s, &lines).map_err(|e| format!("reference from {}: {e}", msg.path_file))
}

/// Path points and the data-file line of each (0: the approach's).
type PathWithLines = (Vec<PathPoint>, Vec<usize>);

/// The data file's path points and lines as the message carries them (`dik::retime`'s rule).
fn msg_path(msg: &ReferenceMsg, period_s: f64) -> PathWithLines {
    let positions: Vec<Vector3<f64>> = msg.path_points.iter().map(|q| Vector3::new(q.x, q.y, q.z)).collect();
    let rotations: Option<Vec<UnitQuaternion<f64>>> = (msg.per_point_orientation
        && msg.path_orientations.len() == positions.len())
    .then(|| msg.path_orientations.iter().filter_map(unit_quaternion).collect());
    let points = retime::path_points_from(&positions, &msg.path_times_s, rotations.as_deref(), period_s);
    let mut lines: Vec<usize> = msg.path_lines.iter().map(|&l| l as usize).collect();
    if lines.len() != points.len() {
        lines = (1..=points.len()).collect();
    }
    (points, lines)
}

/// What the checks before any motion decided.
enum Preflight {
    /// Feasible: enable the servos and track. The IK joint path of every reference sample, and
    /// the reference re-timed along the path for the joint speed limits when it had to be.
    Go(Vec<JointVector>, Option<Reference>),
    /// A degenerate path (one point, or shorter than ~degenerate_path_m) the arm is already at.
    AlreadyAtGoal,
}

impl Node {
    /// Runs before robot_enable (nothing has moved, the servos are as they were): a degenerate
    /// path the arm is at ends the run; one it is not at, or a reference the arm cannot follow
    /// (`dik::feasibility`: IK with the tool orientation and the joint limits at every sample,
    /// on a continuous joint path), is refused with the data-file line, time and joint. Where the
    /// planned timing needs more than the joint speed limits, a warning says how much later the
    /// arm will arrive.
    fn preflight(
        &self,
        msg: &ReferenceMsg,
        reference: &Reference,
        path: &(Vec<PathPoint>, Vec<usize>),
    ) -> Result<Preflight, String> {
        let q_arm = self.shared.lock().unwrap().feedback.joint.map(|j| j.q).ok_or("no joint_states")?;
        let p = &self.params;
        let started = Instant::now();
        match feasibility::preflight(
            &self.chain,
            reference,
            &self.rd,
            &self.limiter,
            &q_arm,
            p.degenerate_path_m,
            p.tracker.start_tolerance.1,
            &FeasibilityOptions { singularity_halt: p.tracker.singularity.halt, ..FeasibilityOptions::default() },
        ) {
            feasibility::Preflight::Go(f) => {
                rosrust::ros_info!(
                    "feasibility: all {} reference samples of {} reachable with the tool orientation, inside the joint limits, on a continuous joint path clear of singularities (largest joint step {:.4} rad; checked in {:.1} ms)",
                    reference.samples().len(),
                    msg.path_file,
                    f.max_joint_step_rad,
                    started.elapsed().as_secs_f64() * 1e3
                );
                if f.worst_speed_ratio <= 1.0 || path.0.len() < 2 {
                    return Ok(Preflight::Go(f.q_rad, None));
                }
                // Faster than the joints allow: slowed along the path (dik::retime), not cut
                // short by the loop's velocity scaling.
                if let Some(w) = f.timing_warning(&self.chain.joint_names()) {
                    rosrust::ros_info!("{}: as received: {w}", msg.path_file);
                }
                self.retime_for_speeds(msg, reference, path, &q_arm).map(|(q, r)| Preflight::Go(q, Some(r)))
            }
            feasibility::Preflight::AlreadyAtGoal { path_length_m, distance_m } => {
                rosrust::ros_info!(
                    "{}: a degenerate path ({} point(s), {:.3} mm long, under ~degenerate_path_m {} mm): the tool is {:.3} mm from its goal: already at the goal, nothing to move",
                    msg.path_file,
                    msg.path_points.len(),
                    path_length_m * 1e3,
                    p.degenerate_path_m * 1e3,
                    distance_m * 1e3
                );
                Ok(Preflight::AlreadyAtGoal)
            }
            feasibility::Preflight::DegenerateElsewhere { path_length_m, distance_m, angle_rad } => {
                let why = format!(
                    "{}: refused before moving (robot_enable not called, nothing sent): a degenerate path ({} point(s), {:.3} mm long, under ~degenerate_path_m {} mm) has no timing for a move, and the tool is {:.2} mm, {:.4} rad from its point: give a path from the arm's position",
                    msg.path_file,
                    msg.path_points.len(),
                    path_length_m * 1e3,
                    p.degenerate_path_m * 1e3,
                    distance_m * 1e3,
                    angle_rad
                );
                self.out.stopped(StatusCode::StoppedFault, &why, None);
                Err(why)
            }
            feasibility::Preflight::Refuse(e) => {
                let why = format!(
                    "{}:{}: refused before moving (robot_enable not called, nothing sent): {e}",
                    msg.path_file,
                    e.line().map(|l| l.to_string()).unwrap_or_else(|| "?".into())
                );
                self.out.stopped(StatusCode::StoppedFault, &why, None);
                Err(why)
            }
        }
    }

    /// Before the checks: the arm away from the path's start (beyond ~start_tolerance_*): the
    /// approach planned (`dik::approach`, the whole-arm planner with a scene) and prepended to
    /// the path, so the preflight checks and the run cover it; `~approach: refuse`, or no plan,
    /// refuses before anything moves. Returns the new reference and path, None at the start.
    fn plan_approach(
        &self,
        msg: &ReferenceMsg,
        reference: &Reference,
        path: &(Vec<PathPoint>, Vec<usize>),
    ) -> Result<Option<(Reference, PathWithLines)>, String> {
        let p = &self.params;
        if path.0.is_empty() || reference.path_length_m() < p.degenerate_path_m {
            return Ok(None); // a degenerate path: the preflight's rule
        }
        let q_arm = {
            let s = self.shared.lock().unwrap();
            s.feedback.start_position().or(s.feedback.joint.map(|j| j.q)).ok_or("no joint_states")?
        };
        let start_rotation = reference.desired_of_sample(0).rotation_or(&self.rd);
        let (tol_m, tol_rad) = p.tracker.start_tolerance;
        let refuse = |why: String| {
            let why =
                format!("{}: refused before moving (robot_enable not called, nothing sent): {why}", msg.path_file);
            self.out.stopped(StatusCode::StoppedFault, &why, None);
            why
        };
        let started = Instant::now();
        let planned = approach::plan(
            &self.chain,
            &q_arm,
            &path.0[0],
            &start_rotation,
            p.scene.as_ref(),
            p.approach,
            tol_m,
            tol_rad,
        )
        .map_err(|e| refuse(e.to_string()))?;
        let Some(a) = planned else { return Ok(None) };
        rosrust::ros_info!(
            "{a}: planned in {:.0} ms; it runs as the first part of the checked motion",
            started.elapsed().as_secs_f64() * 1e3
        );
        let (points, lines) = approach::prepend(&a, &path.0, &path.1);
        let r = Reference::from_path(&points, reference.period_s())
            .and_then(|r| r.with_source_lines(&lines))
            .map_err(|e| refuse(format!("the approach and the path: {e}")))?;
        if let Some(note) = r.retiming_note() {
            rosrust::ros_info!("approach and path: {note}");
        }
        Ok(Some((r, (points, lines))))
    }

    /// The reference of `msg`'s path points re-timed along the path until every sample interval
    /// is within the joint speed limits (`dik::retime`), with the exact arrival delay logged; or
    /// the refusal naming the line.
    fn retime_for_speeds(
        &self,
        msg: &ReferenceMsg,
        reference: &Reference,
        (points, lines): &(Vec<PathPoint>, Vec<usize>),
        q_arm: &JointVector,
    ) -> Result<(Vec<JointVector>, Reference), String> {
        let p = &self.params;
        let options =
            FeasibilityOptions { singularity_halt: p.tracker.singularity.halt, ..FeasibilityOptions::default() };
        match retime::follow_joint_speeds(
            &self.chain,
            points,
            lines,
            reference.period_s(),
            &self.rd,
            &self.limiter,
            q_arm,
            &options,
        ) {
            Ok(r) => {
                rosrust::ros_warn!(
                    "{}: re-timed along the path for the joint speed limits ({} round(s)): every 25 ms interval within them; arrives {:.3} s later than received ({:.3} s instead of {:.3} s)",
                    msg.path_file,
                    r.rounds,
                    r.delay_s(),
                    r.reference.duration_s(),
                    r.planned_s
                );
                Ok((r.feasibility.q_rad, r.reference))
            }
            Err(e) => {
                let why =
                    format!("{}: refused before moving (robot_enable not called, nothing sent): {e}", msg.path_file);
                self.out.stopped(StatusCode::StoppedFault, &why, None);
                Err(why)
            }
        }
    }

    /// The clearance guard with the spheres known now: the scene's and the live ones.
    fn current_guard(&self) -> Guard {
        let mut guard = self.guard.clone();
        let live = Arc::clone(&self.shared.lock().unwrap().live);
        if let Err(e) = guard.apply_update((*live).clone()) {
            rosrust::ros_err!("obstacles: {e}: holding the arm until a usable message");
        }
        guard
    }

    /// After a new valid set of live spheres (`obstacles`; `seen` the set's version last checked):
    /// the joint path still to run (`rest()`, from where the arm is) against every sphere known
    /// now; `Some(why)` when it would take a link within the margin. Allocates only on a change.
    fn live_change_blocks(&self, seen: &mut u64, rest: impl FnOnce() -> Vec<JointVector>) -> Option<String> {
        let version = self.shared.lock().unwrap().live_version;
        if version == *seen {
            return None;
        }
        *seen = version;
        match self.current_guard().check_motion(&rest()) {
            Ok(_) => None,
            Err(MotionBlocked::Hold(why)) => {
                Some(format!("the obstacles input cannot be used safely ({why}): the motion cannot go on"))
            }
            Err(c) => Some(format!("a live sphere blocks the motion still to run: {c}")),
        }
    }

    /// Before robot_enable: the whole arm along the reference's IK joint path (`q_path`, one
    /// configuration a sample) against every sphere known now, continuously between samples.
    /// A path that would take a link within the margin is refused naming the data-file line,
    /// the link and the sphere (`~on_path_collision: refuse`), or only warned about (`guard`:
    /// the online guard will halt the arm there).
    fn clearance_preflight(
        &self,
        msg: &ReferenceMsg,
        reference: &Reference,
        q_path: &[JointVector],
    ) -> Result<(), String> {
        let guard = self.current_guard();
        if let Some(why) = guard.hold() {
            let why = format!("{}: refused before moving (robot_enable not called, nothing sent): the obstacles input cannot be used safely: {why}", msg.path_file);
            self.out.stopped(StatusCode::StoppedCollision, &why, None);
            return Err(why);
        }
        if guard.spheres().is_empty() {
            rosrust::ros_info!("clearance guard: no spheres (no ~scene, none on `obstacles` yet): it will check live ones as they come");
            return Ok(());
        }
        let started = Instant::now();
        match guard.check_path(q_path) {
            Ok(lowest_m) => {
                rosrust::ros_info!(
                    "clearance: the whole arm stays {:.2} mm or more from the {} sphere(s) along the whole path (margin arm.min_clearance_m {:.1} mm, certified between samples; {:.1} ms)",
                    lowest_m * 1e3,
                    guard.spheres().len(),
                    guard.config().margin_m * 1e3,
                    started.elapsed().as_secs_f64() * 1e3
                );
                Ok(())
            }
            Err(c) => {
                let t_s = (c.segment + 1) as f64 * reference.period_s();
                let at = reference.source_of(t_s).map(|src| src.to_string()).unwrap_or_else(|| "line ?".into());
                let what = format!("{}: {at}: the whole arm would come too close to a sphere: {c} (reference sample {} at t = {t_s:.3} s)", msg.path_file, c.segment + 1);
                match self.on_path_collision {
                    OnPathCollision::Refuse => {
                        let why = format!("{what}: refused before moving (robot_enable not called, nothing sent; ~on_path_collision: guard would start and halt there)");
                        self.out.stopped(StatusCode::StoppedCollision, &why, None);
                        Err(why)
                    }
                    OnPathCollision::Guard => {
                        rosrust::ros_warn!("{what}: starting anyway (~on_path_collision: guard): the clearance guard will halt the arm there");
                        Ok(())
                    }
                }
            }
        }
    }

    /// The end of a run that needed no motion: DONE, then as after any goal (exit or stay).
    fn finish_at_goal(&self) -> Exit {
        self.out.stopped(StatusCode::Done, "already at the goal (degenerate path)", None);
        if self.params.exit_when_done {
            return Exit::Done;
        }
        let rate = rosrust::rate(1.0 / self.params.period_s);
        loop {
            if SIGNALLED.load(Ordering::SeqCst) || !rosrust::is_ok() {
                self.out.stopped(StatusCode::StoppedShutdown, "shutdown requested (SIGINT/SIGTERM)", None);
                return Exit::Signal;
            }
            self.out.stopped(StatusCode::Done, "already at the goal (degenerate path)", None);
            rate.sleep();
        }
    }

    fn enable(&self) -> Result<(), String> {
        rosrust::wait_for_service("robot_enable", Some(Duration::from_secs_f64(self.params.startup_timeout_s)))
            .map_err(|e| format!("service robot_enable not available: {e}"))?;
        let client = rosrust::client::<Trigger>("robot_enable").map_err(|e| format!("robot_enable: {e}"))?;
        let res = client
            .req(&TriggerReq {})
            .map_err(|e| format!("robot_enable call failed: {e}"))?
            .map_err(|e| format!("robot_enable failed: {e}"))?;
        if !res.success {
            return Err(format!("robot_enable refused: {}", res.message));
        }
        rosrust::ros_info!("robot_enable: {}", res.message);
        let ok = wait_until(&self.shared, self.params.enable_timeout_s, |s| {
            s.feedback.status.is_some_and(|st| st.motion_possible && st.drives_powered)
        });
        if !ok {
            let st = self.shared.lock().unwrap().feedback.status;
            return Err(match st {
                Some(s) => format!("motion not possible {} s (~enable_timeout_s) after robot_enable (drives_powered {}, e_stopped {}, in_error {} code {})", self.params.enable_timeout_s, s.drives_powered, s.e_stopped, s.in_error, s.error_code),
                None => "no robot_status".into(),
            });
        }
        Ok(())
    }

    /// The held R_d: the arm's (`hold_current_orientation`) or the message's `orientation`; with
    /// `per_point_orientation`, the first point's (the loop follows the track, not this).
    fn desired_rotation(&self, msg: &ReferenceMsg) -> Matrix3<f64> {
        if msg.per_point_orientation {
            if let Some(q) = msg.points.first().and_then(|p| unit_quaternion(&p.orientation)) {
                return *q.to_rotation_matrix().matrix();
            }
        }
        if msg.hold_current_orientation {
            let q = self.shared.lock().unwrap().feedback.joint.map(|j| j.q).unwrap_or_else(JointVector::zeros);
            return *self.chain.forward(&q).rotation.matrix();
        }
        let o = &msg.orientation;
        *UnitQuaternion::from_quaternion(Quaternion::new(o.w, o.x, o.y, o.z)).to_rotation_matrix().matrix()
    }

    /// Streaming mode: the library's session (`dik::session`: stop rules, `~on_fault`, restarts,
    /// the stream's clock, the tracker, the run's figures) called once a period; the node moves
    /// its messages (`NodeIo`) and publishes what each cycle returns.
    fn run_streaming(&self, tracker: Tracker) -> Exit {
        let p = &self.params;
        let config = SessionConfig {
            period_s: p.period_s,
            stream_lead_s: p.stream_lead_s,
            stream_max_gap_s: p.stream_max_gap_s,
            stale_state_s: p.stale_state_s,
            on_fault: p.on_fault,
            exit_when_done: p.exit_when_done,
            arrival_tolerance_m: p.arrival_tolerance_m,
        };
        let mut session = match StreamingSession::new(tracker, config) {
            Ok(s) => s,
            Err(e) => return Exit::Fault(format!("parameters ~stream_lead_s/~stream_max_gap_s: {e}")),
        };
        // A full window of joint states for the averaged start point.
        wait_until(&self.shared, 3.0, |s| s.feedback.recent_len() >= RECENT_LEN);
        // A message published before the driver's subscription is connected is lost, and a lost
        // start point makes the next one an invalid start: wait for the connection first.
        if !wait_until(&self.shared, p.startup_timeout_s, |_| self.out.command.subscriber_count() > 0) {
            return Exit::Fault(format!(
                "nobody subscribes joint_command within {} s: is the driver running?",
                p.startup_timeout_s
            ));
        }
        std::thread::sleep(Duration::from_millis(100));
        let rate = rosrust::rate(1.0 / p.period_s);
        let mut io =
            NodeIo { node: self, live_version: self.shared.lock().unwrap().live_version, wall: Instant::now() };
        loop {
            if SIGNALLED.load(Ordering::SeqCst) || !rosrust::is_ok() {
                let stop = session.shutdown(&mut io);
                self.out.report(&stop.status());
                return Exit::Signal;
            }
            match session.cycle(now_s(), &mut io) {
                SessionStep::Continue(d) => self.out.diagnostics(&d),
                SessionStep::Done(d) => {
                    self.out.diagnostics(&d);
                    return Exit::Done;
                }
                SessionStep::Stopped(stop) => {
                    self.out.report(&stop.status());
                    return Exit::Fault(stop.why);
                }
            }
            rate.sleep();
        }
    }

    /// The paper's traditional route (Fig. 13): each data-file point as its own
    /// joint_path_command (current position -> IK of the point, zero velocities), awaited.
    fn run_position(&self, msg: &ReferenceMsg, points: &[PathPoint]) -> Exit {
        let p = &self.params;
        let rd = self.rd;
        let client =
            match rosrust::wait_for_service("joint_path_command", Some(Duration::from_secs_f64(p.service_timeout_s)))
                .and_then(|_| rosrust::client::<CmdJointTrajectory>("joint_path_command"))
            {
                Ok(c) => c,
                Err(e) => {
                    return Exit::Fault(format!(
                        "service joint_path_command not available within ~service_timeout_s {} s: {e}",
                        p.service_timeout_s
                    ))
                }
            };
        let limiter_v = self.chain.velocity_limits_rad_s() * p.velocity_fraction;
        let start = Instant::now();
        // The last point sent and reached: the controller's commanded position.
        let mut last_sent: Option<JointVector> = None;
        let mut seed = match self.shared.lock().unwrap().feedback.joint {
            Some(j) => j.q,
            None => return Exit::Fault("no joint_states".into()),
        };
        for (i, path_point) in points.iter().enumerate() {
            let point = Point { x: path_point.position_m.x, y: path_point.position_m.y, z: path_point.position_m.z };
            let point = &point;
            // The point's own orientation (the data file's rpy) when the reference tracks them.
            let rd = match path_point.rpy_rad.filter(|_| msg.per_point_orientation) {
                Some(a) => *UnitQuaternion::from_euler_angles(a.x, a.y, a.z).to_rotation_matrix().matrix(),
                None => rd,
            };
            let q_goal = match position::point_configuration(
                &self.chain,
                &Vector3::new(point.x, point.y, point.z),
                &rd,
                &seed,
            ) {
                Ok(q) => {
                    seed = q;
                    q
                }
                Err(e) => {
                    return Exit::Fault(format!(
                        "path point {i} ({:.4}, {:.4}, {:.4}): IK failed: {e}",
                        point.x, point.y, point.z
                    ))
                }
            };
            let (q_measured, q_rest) = {
                let s = self.shared.lock().unwrap();
                match (s.feedback.joint, s.feedback.start_position()) {
                    (Some(j), Some(rest)) => (j.q, rest),
                    _ => return Exit::Fault("no joint_states".into()),
                }
            };
            if (q_goal - q_measured).amax() < p.position_tolerance_rad {
                continue; // already there (the path's first point, typically)
            }
            // The trajectory must start where the controller's command stands (MotoROS checks
            // its first point against the commanded position: 30 pulses, else 3011), and the
            // driver checks it against the feedback (1e-4 rad). After an awaited point the
            // command is that point, exactly as sent; the feedback only converges to it. At the
            // first point the arm is at rest: the mean of the resting feedback.
            let q_now = position::move_start(last_sent, &q_measured, &q_rest, PATH_START_TOLERANCE_RAD);
            // The joint-space move to the point against every sphere known now (the controller
            // interpolates it in the joints).
            if let Err(c) = self.current_guard().check_motion(&[q_now, q_goal]) {
                let why = format!("position mode: the move to path point {i} ({:.4}, {:.4}, {:.4}) would take the arm too close to a sphere: {c}; not sent", point.x, point.y, point.z);
                self.out.stopped(StatusCode::StoppedCollision, &why, None);
                return Exit::Fault(why);
            }
            // Duration: the planned Δt, or longer if a joint would exceed its velocity limit.
            let planned = (i > 0).then(|| points[i - 1].dt_s);
            let duration = position::move_duration_s(planned, &q_now, &q_goal, &limiter_v);
            let traj = JointTrajectory {
                header: Header::default(),
                joint_names: self.joint_names.clone(),
                points: vec![
                    JointTrajectoryPoint {
                        positions: q_now.iter().copied().collect(),
                        velocities: vec![0.0; DOF],
                        accelerations: vec![],
                        effort: vec![],
                        time_from_start: rosrust::Duration::from_nanos(0),
                    },
                    JointTrajectoryPoint {
                        positions: q_goal.iter().copied().collect(),
                        velocities: vec![0.0; DOF],
                        accelerations: vec![],
                        effort: vec![],
                        time_from_start: rosrust::Duration::from_nanos((duration * 1e9) as i64),
                    },
                ],
            };
            match client.req(&CmdJointTrajectoryReq { trajectory: traj }) {
                Ok(Ok(res)) if res.code.val == 1 => last_sent = Some(q_goal),
                Ok(Ok(res)) => {
                    return Exit::Fault(format!("joint_path_command refused point {i} (code {})", res.code.val))
                }
                Ok(Err(e)) => return Exit::Fault(format!("joint_path_command point {i}: {e}")),
                Err(e) => return Exit::Fault(format!("joint_path_command point {i}: {e}")),
            }
            // Await: the arm at the point and no longer in motion.
            let t0 = Instant::now();
            let sent_s = now_s();
            let mut live_version = self.shared.lock().unwrap().live_version;
            loop {
                if SIGNALLED.load(Ordering::SeqCst) || !rosrust::is_ok() {
                    stop_motion();
                    self.out.stopped(StatusCode::StoppedShutdown, "shutdown requested", None);
                    return Exit::Signal;
                }
                let now = now_s();
                let (check, joint, status) = {
                    let s = self.shared.lock().unwrap();
                    (s.feedback.stop_reason(now, p.stale_state_s), s.feedback.joint, s.feedback.status)
                };
                if let Some((code, why)) = check {
                    stop_motion();
                    self.out.stopped(code, &why, None);
                    return Exit::Fault(why);
                }
                let j = joint.expect("checked");
                if let Some(why) = self.live_change_blocks(&mut live_version, || vec![j.q, q_goal]) {
                    stop_motion();
                    let why = format!("position mode: the move to path point {i}: {why}: stop_motion called");
                    self.out.stopped(StatusCode::StoppedCollision, &why, None);
                    return Exit::Fault(why);
                }
                let pose = self.chain.forward(&j.q);
                let _ =
                    self.out.actual.send(self.out.pose(j.stamp_s, &pose.translation.vector, pose.rotation.matrix()));
                let _ = self.out.desired.send(self.out.pose(j.stamp_s, &Vector3::new(point.x, point.y, point.z), &rd));
                // Done: the trajectory's time has passed, and a robot_status received since
                // then says the arm is at rest at the point (robot_status lags the motion start).
                let at_rest_since = status.filter(|s| !s.in_motion).map(|s| s.received_s);
                if position::move_settled(
                    t0.elapsed().as_secs_f64(),
                    duration,
                    &j.q,
                    &q_goal,
                    p.position_tolerance_rad,
                    sent_s,
                    at_rest_since,
                ) {
                    break;
                }
                if t0.elapsed().as_secs_f64() > p.position_timeout_s + duration {
                    return Exit::Fault(format!(
                        "path point {i} not reached within {:.1} s",
                        p.position_timeout_s + duration
                    ));
                }
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        let total = start.elapsed().as_secs_f64();
        let planned: f64 = points.iter().rev().skip(1).map(|p| p.dt_s).sum();
        rosrust::ros_info!(
            "position mode: {} points in {:.2} s (planned {:.2} s, {:.2} s per point)",
            points.len(),
            total,
            planned,
            total / points.len().max(1) as f64
        );
        self.out.stopped(StatusCode::Done, "goal reached (position mode)", None);
        Exit::Done
    }

    /// Stops a joint_path_command in execution (the driver's stop_motion), logs and publishes why.
    fn halt_motion(&self, code: StatusCode, why: &str) {
        stop_motion();
        rosrust::ros_err!("stopping the arm: {why}");
        self.out.stopped(code, why, None);
    }

    /// The closed-loop DIK computed ahead on an ideal plant (`dik::ahead`: the streaming law
    /// and limits) from the arm's position at rest, sent as ONE joint_path_command, then
    /// watched: the measured arm against the reference on `~tracking_error`, `~desired_pose`,
    /// `~actual_pose`, the planned step's status on `~status`; the stop rules stop it.
    ///
    /// Reference clock: the driver starts the trajectory at a time the node does not know
    /// (motoman_driver's own overhead, the controller's latency), so the clock starts at the
    /// motion's onset: the first joint state a joint of which is `tracker::ONSET_RAD` from the
    /// start (the rule the streaming tracker uses), placed at the planned trajectory time at
    /// which the plan crosses the same rule.
    fn run_trajectory(&self, reference: &Reference, limiter: &JointLimiter) -> Exit {
        let p = &self.params;
        let client =
            match rosrust::wait_for_service("joint_path_command", Some(Duration::from_secs_f64(p.service_timeout_s)))
                .and_then(|_| rosrust::client::<CmdJointTrajectory>("joint_path_command"))
            {
                Ok(c) => c,
                Err(e) => {
                    return Exit::Fault(format!(
                        "service joint_path_command not available within ~service_timeout_s {} s: {e}",
                        p.service_timeout_s
                    ))
                }
            };
        if p.on_fault == OnFault::Wait {
            rosrust::ros_warn!(
                "~on_fault: wait does not apply to ~mode: trajectory: a fault stops the arm and the node exits"
            );
        }
        // A full window of joint states for the averaged start point (as a stream's start).
        wait_until(&self.shared, 3.0, |s| s.feedback.recent_len() >= RECENT_LEN);
        let (check, q_start) = {
            let s = self.shared.lock().unwrap();
            (s.feedback.stop_reason(now_s(), p.stale_state_s), s.feedback.start_position())
        };
        if let Some((code, why)) = check {
            self.out.stopped(code, &why, None);
            return Exit::Fault(why);
        }
        let q_start = q_start.expect("checked by stop_reason");
        let compute_start = Instant::now();
        let ahead = match joint_trajectory(&self.chain, reference, &self.rd, limiter, &p.tracker, &q_start, p.period_s)
        {
            Ok(t) => t,
            Err(e) => {
                let why = format!("the trajectory computed ahead failed: {e}");
                self.out.stopped(StatusCode::StoppedFault, &why, None);
                return Exit::Fault(why);
            }
        };
        let duration = reference.duration_s();
        let planned_s = ahead.duration_s();
        rosrust::ros_info!(
            "trajectory computed ahead in {:.1} ms: {} points every {} s over {:.3} s (reference {:.3} s from {:.3} s), joint velocity at most {:.3} of the URDF limits",
            compute_start.elapsed().as_secs_f64() * 1e3,
            ahead.samples.len(),
            p.period_s,
            planned_s,
            duration,
            ahead.reference_start_s,
            ahead.max_velocity_fraction(&self.chain.velocity_limits_rad_s())
        );
        // The whole trajectory against every sphere known now, before it is sent (the controller
        // executes it as sent: live spheres that come later are not checked in this mode).
        let q_points: Vec<JointVector> = ahead.samples.iter().map(|s| s.q_rad).collect();
        if let Err(c) = self.current_guard().check_motion(&q_points) {
            let why = match c.segment() {
                Some(k) => format!("trajectory mode: the computed trajectory would take the arm too close to a sphere at point {} (t = {:.3} s): {c}; nothing sent", k + 1, (k + 1) as f64 * p.period_s),
                None => format!("trajectory mode: {c}; nothing sent"),
            };
            self.out.stopped(StatusCode::StoppedCollision, &why, None);
            return Exit::Fault(why);
        }
        let plan_onset_s = ahead.onset_s(ONSET_RAD);
        if SIGNALLED.load(Ordering::SeqCst) || !rosrust::is_ok() {
            self.out.stopped(StatusCode::StoppedShutdown, "shutdown requested (SIGINT/SIGTERM)", None);
            return Exit::Signal;
        }
        let traj = JointTrajectory {
            header: Header::default(),
            joint_names: self.joint_names.clone(),
            points: ahead
                .samples
                .iter()
                .map(|s| JointTrajectoryPoint {
                    positions: s.q_rad.iter().copied().collect(),
                    velocities: s.qdot_rad_s.iter().copied().collect(),
                    accelerations: vec![],
                    effort: vec![],
                    time_from_start: rosrust::Duration::from_nanos((s.time_s * 1e9).round() as i64),
                })
                .collect(),
        };
        match client.req(&CmdJointTrajectoryReq { trajectory: traj }) {
            Ok(Ok(res)) if res.code.val == 1 => {}
            Ok(Ok(res)) => {
                let why = format!(
                    "joint_path_command refused the trajectory of {} points (code {})",
                    ahead.samples.len(),
                    res.code.val
                );
                self.out.stopped(StatusCode::StoppedRefused, &why, None);
                return Exit::Fault(why);
            }
            Ok(Err(e)) => {
                let why = format!("joint_path_command: {e}");
                self.out.stopped(StatusCode::StoppedFault, &why, None);
                return Exit::Fault(why);
            }
            Err(e) => {
                let why = format!("joint_path_command: {e}");
                self.out.stopped(StatusCode::StoppedFault, &why, None);
                return Exit::Fault(why);
            }
        }
        let sent_s = now_s();
        rosrust::ros_info!("joint_path_command accepted: {} points, {:.3} s", ahead.samples.len(), planned_s);

        let goal = reference.goal_m();
        let (goal_m, goal_rad) = p.tracker.goal_tolerance;
        let timeout_s = planned_s + p.tracker.goal_timeout_s;
        let mut stats = RunStats::default();
        let mut last_stamp = f64::NEG_INFINITY;
        // ROS time of the trajectory's time 0 on the arm, from the onset.
        let mut plan_origin_s: Option<f64> = None;
        let mut live_version = self.shared.lock().unwrap().live_version;
        loop {
            if SIGNALLED.load(Ordering::SeqCst) || !rosrust::is_ok() {
                stop_motion();
                rosrust::ros_info!("shutdown requested (SIGINT/SIGTERM): stop_motion called");
                self.out.stopped(StatusCode::StoppedShutdown, "shutdown requested (SIGINT/SIGTERM)", None);
                return Exit::Signal;
            }
            let now = now_s();
            let (check, joint, status) = {
                let s = self.shared.lock().unwrap();
                (s.feedback.stop_reason(now, p.stale_state_s), s.feedback.joint, s.feedback.status)
            };
            if let Some((code, why)) = check {
                self.halt_motion(code, &why);
                return Exit::Fault(why);
            }
            if now - sent_s > timeout_s {
                let why = format!(
                    "goal not reached {:.1} s after the joint_path_command ({:.3} s planned + ~goal_timeout_s {} s)",
                    now - sent_s,
                    planned_s,
                    p.tracker.goal_timeout_s
                );
                self.halt_motion(StatusCode::StoppedFault, &why);
                return Exit::Fault(why);
            }
            let j = joint.expect("checked by stop_reason");
            if j.stamp_s <= last_stamp {
                std::thread::sleep(Duration::from_millis(5));
                continue;
            }
            last_stamp = j.stamp_s;
            // New live spheres: the rest of the trajectory, from where the arm is, against them;
            // the controller executes what was sent, so a collision ahead stops the motion.
            if let Some(why) = self.live_change_blocks(&mut live_version, || {
                let k = plan_origin_s.map(|o| ((j.stamp_s - o) / p.period_s).floor().max(0.0) as usize).unwrap_or(0);
                std::iter::once(j.q).chain(ahead.samples.iter().skip(k).map(|s| s.q_rad)).collect()
            }) {
                let why = format!("trajectory mode: {why}: stop_motion called");
                self.halt_motion(StatusCode::StoppedCollision, &why);
                return Exit::Fault(why);
            }
            if plan_origin_s.is_none() && (j.q - q_start).amax() > ONSET_RAD {
                plan_origin_s = Some(j.stamp_s - plan_onset_s.unwrap_or(0.0));
                rosrust::ros_info!(
                    "motion onset {:.3} s after the joint_path_command was accepted",
                    j.stamp_s - sent_s
                );
            }
            let plan_t = plan_origin_s.map(|o| j.stamp_s - o);
            let pose = self.chain.forward(&j.q);
            let reference_time_s = plan_t.map(|t| ahead.reference_time_s(t)).filter(|t| *t >= 0.0);
            let desired = reference.sample_at(reference_time_s.unwrap_or(0.0));
            let desired_rotation = desired.rotation_or(&self.rd);
            let m = Measured {
                stamp_s: j.stamp_s,
                reference_time_s,
                desired_position_m: desired.position_m,
                desired_rotation,
                actual_position_m: pose.translation.vector,
                error: task_error(&desired.position_m, &desired_rotation, &pose),
                goal_distance_m: (goal - pose.translation.vector).norm(),
            };
            self.out.measured(&m, pose.rotation.matrix());
            stats.record_measured(&m, &goal, duration, p.arrival_tolerance_m);
            self.publish_planned_status(&ahead, plan_t);

            // Done: at the goal, and a robot_status received after the earliest possible end
            // says the arm no longer moves.
            let at_rest = status.is_some_and(|s| !s.in_motion && s.received_s > sent_s + planned_s);
            if m.goal_distance_m < goal_m && m.error.fixed_rows::<3>(3).norm() < goal_rad && at_rest {
                rosrust::ros_info!(
                    "goal reached: {}",
                    stats.accuracy_summary(m.goal_distance_m, p.arrival_tolerance_m, duration)
                );
                rosrust::ros_info!(
                    "trajectory mode: motion onset {} after the joint_path_command, done {:.3} s after it (trajectory {:.3} s)",
                    plan_origin_s.map(|o| format!("{:.3} s", o + plan_onset_s.unwrap_or(0.0) - sent_s)).unwrap_or_else(|| "-".into()),
                    j.stamp_s - sent_s,
                    planned_s
                );
                self.out.stopped(StatusCode::Done, "goal reached (trajectory mode)", None);
                break;
            }
        }
        if p.exit_when_done {
            return Exit::Done;
        }
        let rate = rosrust::rate(1.0 / p.period_s);
        loop {
            if SIGNALLED.load(Ordering::SeqCst) || !rosrust::is_ok() {
                self.out.stopped(StatusCode::StoppedShutdown, "shutdown requested (SIGINT/SIGTERM)", None);
                return Exit::Signal;
            }
            self.out.stopped(StatusCode::Done, "goal reached (trajectory mode)", None);
            rate.sleep();
        }
    }

    /// `~status` in trajectory mode: the planned step the arm executes at trajectory time
    /// `plan_t` (None: the motion has not started).
    fn publish_planned_status(&self, ahead: &AheadTrajectory, plan_t: Option<f64>) {
        match plan_t {
            None => self.out.status(
                StatusCode::Waiting,
                "joint_path_command accepted: waiting for the motion to start".into(),
                1.0,
                f64::NAN,
                f64::NAN,
                0.0,
                None,
                None,
            ),
            Some(t) if t > ahead.duration_s() => self.out.status(
                StatusCode::HoldingGoal,
                "trajectory executed: waiting for the arm to settle".into(),
                1.0,
                f64::NAN,
                f64::NAN,
                0.0,
                None,
                None,
            ),
            Some(t) => {
                let s = ahead.sample_at(t);
                let message = match s.limiting_joint {
                    Some(j) => format!("{} (joint {})", s.status.name(), self.joint_names[j]),
                    None => s.status.name().to_string(),
                };
                self.out.status(
                    s.status,
                    message,
                    s.velocity_scale,
                    s.min_singular_value,
                    s.damping,
                    0.0,
                    None,
                    s.limiting_joint,
                );
            }
        }
    }
}

impl std::ops::Deref for Node {
    type Target = Params;
    fn deref(&self) -> &Params {
        &self.params
    }
}

/// What `setup` hands the run: the node, its shared state and the subscriptions to keep alive.
type Setup = (Node, Arc<Mutex<Shared>>, Vec<rosrust::Subscriber>);

fn setup() -> Result<Setup, String> {
    let params = read_params()?;
    // Set with another type (e.g. an integer) is an error naming the parameter, not a fallback.
    let (chain, from_param) = params::robot_chain(&params.robot_description, &params.base_frame, &params.tip_frame)
        .map_err(|e| format!("{e} (the parameter is named by ~robot_description_param)"))?;
    if from_param {
        rosrust::ros_info!(
            "kinematics from parameter {} ({} -> {})",
            params.robot_description,
            params.base_frame,
            params.tip_frame
        );
    } else {
        rosrust::ros_warn!("parameter {} not set: using the bundled MotoMINI URDF", params.robot_description);
    }
    // The loop's joint limits: the only parameter not checked by read_params is the margin
    // against the chain's joint ranges.
    let limiter = JointLimiter::new(&chain, params.velocity_fraction, params.margin_rad, params.brake_accel_rad_s2)
        .map_err(|e| format!("parameter ~joint_limit_margin_rad: {e}"))?;
    let joint_names: Vec<String> = chain.joint_names().iter().map(|s| s.to_string()).collect();
    let shared = Arc::new(Mutex::new(Shared::default()));

    let mut subs = Vec::new();
    {
        let shared = shared.clone();
        let names = joint_names.clone();
        subs.push(
            rosrust::subscribe("joint_states", 10, move |msg: JointState| {
                let received_s = now_s();
                let q = match motomini_dik::kinematics::joint_vector_by_name(&names, &msg.name, &msg.position) {
                    Ok(q) => q,
                    Err(e) => {
                        shared.lock().unwrap().feedback.joint_names_error = Some(format!("joint_states: {e}"));
                        return;
                    }
                };
                let stamp = msg.header.stamp.seconds();
                let stamp_s = if stamp > 0.0 { stamp } else { received_s };
                let mut s = shared.lock().unwrap();
                s.feedback.record_joints(JointSample { stamp_s, received_s, q });
            })
            .map_err(|e| format!("subscribe joint_states: {e}"))?,
        );
    }
    {
        let shared = shared.clone();
        subs.push(
            rosrust::subscribe("robot_status", 10, move |msg: RobotStatus| {
                // Values outside the TriState enum or UNKNOWN where one is needed: unsafe
                // (supervisor::robot_status_fault, the same rule in every mode).
                let sample = StatusSample::from_tri_states(
                    now_s(),
                    msg.e_stopped.val.into(),
                    msg.drives_powered.val.into(),
                    msg.motion_possible.val.into(),
                    msg.in_error.val.into(),
                    msg.in_motion.val.into(),
                    msg.error_code,
                );
                shared.lock().unwrap().feedback.status = Some(sample);
            })
            .map_err(|e| format!("subscribe robot_status: {e}"))?,
        );
    }
    {
        // A point the controller refused (3011 from a real controller included, which
        // robot_status never shows): the stream is over.
        let shared = shared.clone();
        subs.push(
            rosrust::subscribe("motion_refused", 10, move |msg: rosrust_msg::motomini_dik::MotionRefused| {
                if msg.sequence < 0 {
                    return; // a control command (robot_enable's answer is read from the service)
                }
                let why = format!("MotoROS refused {} {}: {}", msg.request, msg.sequence, msg.text);
                rosrust::ros_err!("{}", why);
                shared.lock().unwrap().feedback.refused =
                    Some(motomini_dik::dik::supervisor::refusal_stop(msg.result, msg.subcode, &why));
            })
            .map_err(|e| format!("subscribe motion_refused: {e}"))?,
        );
    }
    {
        // Live obstacles for the clearance guard: each message parsed and applied here, in the
        // subscriber's thread (refused markers logged by index and field, the others apply;
        // what cannot be used safely holds the arm), then swapped in whole under the lock.
        let shared = shared.clone();
        let frame = params.base_frame.clone();
        let set = Mutex::new(LiveSet::new(params.guard.max_live_spheres));
        subs.push(
            rosrust::subscribe(obstacles::TOPIC, 10, move |msg: rosrust_msg::visualization_msgs::MarkerArray| {
                let (report, update) = {
                    let mut set = set.lock().unwrap();
                    let report = obstacles::apply_to_set(&mut set, &frame, &msg);
                    (report, Arc::new(set.snapshot()))
                };
                const LOGGED: usize = 10;
                for e in report.refused.iter().take(LOGGED) {
                    rosrust::ros_err!("obstacles: marker refused and skipped (the message's other markers apply): {e}");
                }
                if report.refused.len() > LOGGED {
                    rosrust::ros_err!(
                        "obstacles: {} more markers of the message refused",
                        report.refused.len() - LOGGED
                    );
                }
                if let Some(why) = &update.hold {
                    rosrust::ros_err!("obstacles: holding the arm until a usable message: {why}");
                }
                let mut s = shared.lock().unwrap();
                s.live = update;
                s.live_version += 1;
            })
            .map_err(|e| format!("subscribe {}: {e}", obstacles::TOPIC))?,
        );
    }
    {
        let shared = shared.clone();
        subs.push(
            rosrust::subscribe("reference", 1, move |msg: ReferenceMsg| {
                shared.lock().unwrap().reference = Some(msg);
            })
            .map_err(|e| format!("subscribe reference: {e}"))?,
        );
    }
    let out = Outputs {
        command: rosrust::publish("joint_command", 1).map_err(|e| format!("advertise joint_command: {e}"))?,
        status: rosrust::publish("~status", 10).map_err(|e| format!("advertise ~status: {e}"))?,
        error: rosrust::publish("~tracking_error", 10).map_err(|e| format!("advertise ~tracking_error: {e}"))?,
        desired: rosrust::publish("~desired_pose", 10).map_err(|e| format!("advertise ~desired_pose: {e}"))?,
        actual: rosrust::publish("~actual_pose", 10).map_err(|e| format!("advertise ~actual_pose: {e}"))?,
        joint_names: joint_names.clone(),
        frame_id: params.base_frame.clone(),
    };
    // The guard's arm: the scene's capsules, or the defaults (bundled URDF, frame ~base_frame).
    let guard = match &params.scene {
        Some(sc) => Guard::for_scene(sc, params.guard.clone())
            .map_err(|e| format!("parameter ~scene: {}: {e}", params.scene_file))?,
        None => {
            let a = ArmParams::default();
            let model = ArmModel::new(&params.base_frame, a.link_radii, a.base_column_radius_m)
                .map_err(|e| format!("clearance guard: arm model in ~base_frame {}: {e}", params.base_frame))?;
            Guard::new(model, &params.base_frame, &[], params.guard.clone())
                .map_err(|e| format!("clearance guard: {e}"))?
        }
    };
    match &params.scene {
        Some(sc) => {
            rosrust::ros_info!("clearance guard: {} sphere(s) of {} and live ones on `obstacles`; margin {:.1} mm, slowing from {:.1} mm", sc.obstacles.len(), params.scene_file, params.guard.margin_m * 1e3, params.guard.slow_distance_m * 1e3);
        }
        None => {
            rosrust::ros_info!(
                "clearance guard: no ~scene: live spheres on `obstacles` only; margin {:.1} mm",
                params.guard.margin_m * 1e3
            );
        }
    }
    Ok((
        Node { params, shared: shared.clone(), out, chain, joint_names, rd: Matrix3::identity(), limiter, guard },
        shared,
        subs,
    ))
}

fn run() -> Result<Exit, String> {
    let (mut node, shared, _subs) = setup()?;
    let p = &node.params;
    rosrust::ros_info!("waiting for reference, joint_states and robot_status (up to {} s)", p.startup_timeout_s);
    if !wait_until(&shared, p.startup_timeout_s, |s| {
        s.reference.is_some() && s.feedback.joint.is_some() && s.feedback.status.is_some()
    }) {
        if SIGNALLED.load(Ordering::SeqCst) {
            return Ok(Exit::Signal);
        }
        let s = shared.lock().unwrap();
        let missing: Vec<&str> = [
            ("reference", s.reference.is_none()),
            ("joint_states", s.feedback.joint.is_none()),
            ("robot_status", s.feedback.status.is_none()),
        ]
        .iter()
        .filter(|(_, m)| *m)
        .map(|(n, _)| *n)
        .collect();
        return Err(format!(
            "nothing received on {} within ~startup_timeout_s {} s",
            missing.join(", "),
            p.startup_timeout_s
        ));
    }
    let msg = shared.lock().unwrap().reference.clone().expect("waited");
    let mut reference = reference_from_msg(&msg)?;
    node.rd = node.desired_rotation(&msg);
    if reference.has_orientation_track() {
        rosrust::ros_info!("{}: the tool orientation follows the reference point by point (the data file's roll/pitch/yaw, {:.3} rad of turn in total)", msg.path_file, reference.path_angle_rad());
    }
    // Away from the start: the approach planned and prepended (or refused).
    let mut path = msg_path(&msg, reference.period_s());
    if let Some((r, p)) = node.plan_approach(&msg, &reference, &path)? {
        reference = r;
        path = p;
    }
    // Before anything moves: the whole reference checked; a degenerate path ends here.
    let q_path = match node.preflight(&msg, &reference, &path)? {
        Preflight::Go(q_path, retimed) => {
            if let Some(r) = retimed {
                reference = r;
            }
            q_path
        }
        Preflight::AlreadyAtGoal => return Ok(node.finish_at_goal()),
    };
    node.clearance_preflight(&msg, &reference, &q_path)?;
    node.enable()?;
    if node.params.mode == Mode::Position {
        return Ok(node.run_position(&msg, &path.0));
    }
    let limiter = node.limiter.clone();
    if node.params.mode == Mode::Trajectory {
        rosrust::ros_info!(
            "trajectory mode: {} ({} samples, planned {:.3} s) computed ahead, sent as one joint_path_command: K {} k {} feedforward {}",
            msg.path_file,
            msg.points.len(),
            msg.duration_s,
            node.params.tracker.gains.gain,
            node.params.tracker.gains.damping,
            node.params.tracker.gains.feedforward
        );
        return Ok(node.run_trajectory(&reference, &limiter));
    }
    let mut tracker = Tracker::new(node.chain.clone(), reference, node.rd, limiter, node.params.tracker.clone())
        .map_err(|e| e.to_string())?;
    tracker.set_guard(node.current_guard());
    rosrust::ros_info!(
        "tracking {} ({} samples, planned {:.3} s): K {} k {} feedforward {} latency {:?}",
        msg.path_file,
        msg.points.len(),
        msg.duration_s,
        node.params.tracker.gains.gain,
        node.params.tracker.gains.damping,
        node.params.tracker.gains.feedforward,
        node.params.tracker.latency
    );
    Ok(node.run_streaming(tracker))
}

/// The launch's death (the parent killed, even with SIGKILL; the master gone) takes the Ctrl-C
/// path (`dik::launch_watch`): SIGTERM from the kernel, and a thread polling the parent (every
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

fn main() {
    // Our own SIGINT/SIGTERM handler: the loop must stop the arm before the node goes away.
    if let Err(e) = rosrust::try_init_with_options("smooth_trajectory_generation", false) {
        eprintln!("smooth_trajectory_generation: cannot reach the ROS master: {e}");
        std::process::exit(1);
    }
    if let Err(e) = ctrlc::set_handler(|| SIGNALLED.store(true, Ordering::SeqCst)) {
        eprintln!("smooth_trajectory_generation: cannot install the signal handler: {e}");
        std::process::exit(1);
    }
    // Real-time scheduling, before the subscriptions' threads are started (they inherit it).
    match param_f64("~realtime_priority", 50.0) {
        Ok(p) if (0.0..=99.0).contains(&p) && p.fract() == 0.0 => {
            let rt = realtime::request(p as i32);
            if rt.is_full() {
                rosrust::ros_info!("{rt}");
            } else {
                rosrust::ros_warn!("{rt}: under load the loop may miss cycles (SCHED_FIFO needs CAP_SYS_NICE or `ulimit -r`, the memory lock `ulimit -l unlimited`)");
            }
        }
        Ok(p) => {
            eprintln!("smooth_trajectory_generation: parameter ~realtime_priority: {p} must be a whole number in [0, 99] (0: normal scheduling)");
            rosrust::ros_err!(
                "parameter ~realtime_priority: {p} must be a whole number in [0, 99] (0: normal scheduling)"
            );
            std::process::exit(1);
        }
        Err(e) => {
            rosrust::ros_err!("{e}");
            std::process::exit(1);
        }
    }
    watch_launch();
    let code = match run() {
        Ok(Exit::Done) => 0,
        Ok(Exit::Signal) => 0,
        Ok(Exit::Fault(why)) => {
            rosrust::ros_err!("smooth_trajectory_generation: exiting after a fault: {why}");
            1
        }
        Err(e) => {
            rosrust::ros_err!("smooth_trajectory_generation: {e}");
            // Also on stdout: with output="log" roslaunch keeps it in the node's log file.
            println!("ERROR smooth_trajectory_generation: {e}");
            eprintln!("smooth_trajectory_generation: {e}");
            1
        }
    };
    rosrust::ros_info!("smooth_trajectory_generation: exiting with status {code}");
    // Let the last messages (empty command, status, rosout) leave before the process ends.
    std::thread::sleep(Duration::from_millis(300));
    shutdown::leave_graph();
    std::process::exit(code);
}
