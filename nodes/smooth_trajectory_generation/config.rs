//! The node's parameters (every one documented in config/smooth_trajectory_generation.yaml),
//! read and checked at start-up, before the node waits for anything or touches the robot.
//! Every default and every range is the library's (`TrackerConfig::default()`,
//! `SessionConfig::default()`, `arm::limits`, `dik::guard`, `dik::modes::position_mode`): a value is
//! checked by the library's own `validate`, and the refusal is named by its parameter here.

use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::arm::limits::{
    DEFAULT_BRAKE_ACCEL_RAD_S2, DEFAULT_JOINT_LIMIT_MARGIN_RAD, DEFAULT_MAX_ACCEL_RAD_S2, DEFAULT_VELOCITY_FRACTION,
};
use motomini_dik::arm::scene::{ArmParams, Scene};
use motomini_dik::arm::singularity::SingularityRule;
use motomini_dik::dik::checks::preflight::OnPathCollision;
use motomini_dik::dik::guard::{
    GuardConfig, GuardError, DEFAULT_APPROACH_TIME_S, DEFAULT_MAX_LIVE_SPHERES, DEFAULT_SLOW_DISTANCE_M,
};
use motomini_dik::dik::law::latency::EstimatorConfig;
use motomini_dik::dik::law::tracker::Avoidance;
use motomini_dik::dik::law::tracker::TrackerConfigError;
use motomini_dik::dik::modes::position_mode::{DEFAULT_POSITION_TIMEOUT_S, DEFAULT_POSITION_TOLERANCE_RAD};
use motomini_dik::dik::modes::session::{OnFault, SessionConfig};
use motomini_dik::dik::{Gains, LatencyMode, Preset, TrackerConfig};
use motomini_dik::kinematics::{Chain, JointVector};
use motomini_dik::planner::approach::ApproachMode;

use crate::params::{
    param_bool, param_f64, param_per_joint, param_positive, param_string_or as param_string, param_whole,
};

#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Streaming,
    Position,
    Trajectory,
}

pub struct Params {
    pub mode: Mode,
    /// `~period`, `~stream_lead_s`, `~stream_max_gap_s`, `~stale_state_timeout_s`,
    /// `~on_fault`, `~exit_when_done`, `~arrival_tolerance_m`.
    pub session: SessionConfig,
    pub tracker: TrackerConfig,
    pub velocity_fraction: f64,
    pub margin_rad: f64,
    pub brake_accel_rad_s2: f64,
    /// `~max_accel_rad_s2`: each joint's acceleration limit (rad/s², chain order).
    pub max_accel_rad_s2: JointVector,
    pub startup_timeout_s: f64,
    pub robot_description: String,
    pub base_frame: String,
    pub tip_frame: String,
    pub position_tolerance_rad: f64,
    pub position_timeout_s: f64,
    pub enable_timeout_s: f64,
    pub service_timeout_s: f64,
    pub degenerate_path_m: f64,
    /// `~scene`: the spheres the clearance guard keeps the whole arm clear of (None: only the
    /// live ones of the `obstacles` topic).
    pub scene: Option<Scene>,
    pub scene_file: String,
    /// The guard's settings; its `max_live_spheres` is `~max_live_spheres` + `~cloud_max_volumes`
    /// (the markers' and the cloud's spheres together), [`Params::marker_spheres`] the markers' own.
    pub guard: GuardConfig,
    /// `~max_live_spheres`: the most the `obstacles` markers may stand for.
    pub marker_spheres: usize,
    /// `~cloud_*`: the `obstacle_cloud` reduction (`cloud_input.rs`).
    pub cloud: crate::cloud_input::CloudParams,
    pub on_path_collision: OnPathCollision,
    /// `~approach`: plan the approach to the path's start (default) or refuse away from it.
    pub approach: ApproachMode,
}

fn read_mode() -> Result<Mode, String> {
    match param_string("~mode", "streaming", "streaming (closed-loop DIK, a point every ~period on joint_command), trajectory (the same DIK computed ahead, one joint_path_command) or position (one joint_path_command per data-file point, awaited)")?.as_str() {
        "streaming" => Ok(Mode::Streaming),
        "position" => Ok(Mode::Position),
        "trajectory" => Ok(Mode::Trajectory),
        other => Err(format!("parameter ~mode: `{other}`: expected `streaming`, `position` or `trajectory`")),
    }
}

fn read_session() -> Result<SessionConfig, String> {
    let d = SessionConfig::default();
    let on_fault = match param_string(
        "~on_fault",
        "exit",
        "after a fault: exit (status 1) or wait for an operator's robot_enable",
    )?
    .as_str()
    {
        "exit" => OnFault::Exit,
        "wait" => OnFault::Wait,
        other => return Err(format!("parameter ~on_fault: `{other}`: expected `exit` or `wait`")),
    };
    let session = SessionConfig {
        period_s: param_f64("~period", d.period_s, "control period (s), in [0.004, 0.2]")?,
        stream_lead_s: param_f64(
            "~stream_lead_s",
            d.stream_lead_s,
            "how far ahead of the controller's clock a streamed point is timed (s)",
        )?,
        stream_max_gap_s: param_f64(
            "~stream_max_gap_s",
            d.stream_max_gap_s,
            "longest gap between streamed points before the stream is restarted at rest (s)",
        )?,
        stale_state_s: param_f64(
            "~stale_state_timeout_s",
            d.stale_state_s,
            "joint_states/robot_status older than this stop the arm (s)",
        )?,
        on_fault,
        exit_when_done: param_bool(
            "~exit_when_done",
            d.exit_when_done,
            "exit (status 0) when the goal is reached; false: publish DONE until shut down",
        )?,
        arrival_tolerance_m: param_f64(
            "~arrival_tolerance_m",
            d.arrival_tolerance_m,
            "tool distance to the goal counted as arrived (m), for the arrival time",
        )?,
    };
    session.validate().map_err(|e| format!("parameter ~{}: {e}", e.param()))?;
    Ok(session)
}

fn read_gains(d: &TrackerConfig) -> Result<Gains, String> {
    let base = match param_string(
        "~preset",
        "fast",
        "slow (K 2.0, k 0.05), fast (K 3.25, k 0.05) or custom (set ~gain and ~damping)",
    )?
    .as_str()
    {
        "custom" => Gains { gain: f64::NAN, damping: f64::NAN, feedforward: true },
        name => Preset::from_name(name).map_err(|e| format!("parameter ~preset: {e}"))?.gains(),
    };
    let gains = Gains {
        gain: param_f64("~gain", base.gain, "K (1/s) of the control law; unset: the preset's")?,
        damping: param_f64("~damping", base.damping, "k of eq. 19 (DLS damping); unset: the preset's")?,
        feedforward: param_bool(
            "~feedforward",
            d.gains.feedforward,
            "true: v_d + K e; false: the paper's eq. 23 (K e only)",
        )?,
    };
    Ok(gains)
}

/// The latency compensation and its estimator (checked with the rest, [`read_tracker`]).
fn read_latency(d: &TrackerConfig) -> Result<(LatencyMode, EstimatorConfig), String> {
    let default_prior_s = match d.latency {
        LatencyMode::Auto { prior_s } | LatencyMode::Fixed(prior_s) => prior_s,
        LatencyMode::Off => 0.0,
    };
    let prior_s =
        param_f64("~latency_prior_s", default_prior_s, "command-to-motion delay assumed before it is measured (s)")?;
    let latency = LatencyMode::parse(
        &param_string("~latency_compensation", "auto", "auto (measured), off, or a fixed delay in seconds")?,
        prior_s,
    )
    .map_err(|e| format!("parameter ~latency_compensation: {e}"))?;
    let estimator = EstimatorConfig {
        max_delay_s: param_f64("~latency_max_s", d.estimator.max_delay_s, "largest delay the estimator considers (s)")?,
        window_s: param_f64("~latency_window_s", d.estimator.window_s, "history the delay is estimated over (s)")?,
        ..EstimatorConfig::default()
    };
    Ok((latency, estimator))
}

fn read_tracker() -> Result<TrackerConfig, String> {
    let d = TrackerConfig::default();
    let gains = read_gains(&d)?;
    let (latency, estimator) = read_latency(&d)?;
    let singularity = read_singularity(&d)?;
    let dls_refinement = param_whole(
        "~dls_refinement",
        d.dls_refinement,
        0.0,
        5.0,
        "refinement steps of the DLS solution per cycle, in [0, 5]",
    )?;
    let (max_correction, start_tolerance, goal_tolerance) = read_tolerances(&d)?;
    let tracker = TrackerConfig {
        gains,
        singularity,
        dls_refinement,
        max_correction,
        latency,
        estimator,
        estimate_every: d.estimate_every,
        start_tolerance,
        goal_tolerance,
        settle_s: param_f64(
            "~settle_time_s",
            d.settle_s,
            "time the tool stays within the goal tolerance before DONE (s)",
        )?,
        goal_timeout_s: param_f64(
            "~goal_timeout_s",
            d.goal_timeout_s,
            "fault when the goal is not reached this long after the planned arrival (s)",
        )?,
        max_deviation_rad: param_f64(
            "~max_deviation_rad",
            d.max_deviation_rad,
            "largest joint deviation from the commanded path before a fault (rad)",
        )?,
        deviation_cycles: d.deviation_cycles,
        collision_halt_timeout_s: param_f64(
            "~collision_halt_timeout_s",
            d.collision_halt_timeout_s,
            "fault when the clearance guard holds the arm this long (s)",
        )?,
        avoidance: read_avoidance()?,
    };
    tracker.validate().map_err(|e| refused_parameters(&e))?;
    Ok(tracker)
}

/// `~avoidance`: how obstacles near the arm are met (`motomini_dik::dik::law::damper`).
fn read_avoidance() -> Result<Avoidance, String> {
    let word = param_string(
        "~avoidance",
        "halt",
        "halt (the guard slows and halts before obstacles), damp (velocity dampers steer the arm around them, the path waits) or scale (MoveIt Servo's exponential slowing within 0.05 m of a live obstacle, the path slowed with it); the guard still judges every command",
    )?;
    match word.as_str() {
        "halt" => Ok(Avoidance::Halt),
        "damp" => Ok(Avoidance::damp()),
        "scale" => Ok(Avoidance::scale()),
        other => Err(format!("parameter ~avoidance: `{other}`: expected `halt`, `damp` or `scale`")),
    }
}

/// The tracker's one check ([`TrackerConfig::validate`]) of what the parameters gave, its
/// refusal said with the parameters it came from.
fn refused_parameters(e: &TrackerConfigError) -> String {
    match e {
        TrackerConfigError::Gains(_) => {
            format!("parameters ~preset/~gain/~damping: {e} (with ~preset: custom set both ~gain and ~damping)")
        }
        TrackerConfigError::Singularity(_) => format!("parameters ~singularity_*: {e}"),
        TrackerConfigError::Estimator(_) => format!("parameters ~latency_max_s/~latency_window_s: {e}"),
        TrackerConfigError::Latency { prior_s, .. } => format!("parameter ~latency_prior_s: {prior_s} s refused ({e})"),
        _ => format!(
            "parameters ~max_correction_*/~start_tolerance_*/~goal_tolerance_*/~settle_time_s/~goal_timeout_s/~max_*/~collision_halt_timeout_s: {e}"
        ),
    }
}

/// The singularity rule: `~singularity_warn`, `~singularity_halt`, `~singularity_max_extra_damping`.
fn read_singularity(d: &TrackerConfig) -> Result<SingularityRule, String> {
    let singularity = SingularityRule {
        warn: param_f64(
            "~singularity_warn",
            d.singularity.warn,
            "manipulability below which the loop slows and warns",
        )?,
        halt: param_f64("~singularity_halt", d.singularity.halt, "manipulability below which the loop halts")?,
        max_extra_damping: param_f64(
            "~singularity_max_extra_damping",
            d.singularity.max_extra_damping,
            "DLS damping added near a singularity, at most",
        )?,
    };
    Ok(singularity)
}

/// The feedback correction's limits (m/s, rad/s), the start and the goal tolerances (m, rad).
type Tolerances = ((f64, f64), (f64, f64), (f64, f64));

/// `~max_correction_*`, `~start_tolerance_*` and `~goal_tolerance_*`, in that order.
fn read_tolerances(d: &TrackerConfig) -> Result<Tolerances, String> {
    let max_correction = (
        param_f64(
            "~max_correction_speed_m_s",
            d.max_correction.0,
            "largest feedback correction speed of the tool (m/s)",
        )?,
        param_f64(
            "~max_correction_rate_rad_s",
            d.max_correction.1,
            "largest feedback correction rate of the tool orientation (rad/s)",
        )?,
    );
    let start_tolerance = (
        param_f64(
            "~start_tolerance_m",
            d.start_tolerance.0,
            "tool distance from the path's start counted as at the start (m)",
        )?,
        param_f64(
            "~start_tolerance_rad",
            d.start_tolerance.1,
            "tool angle from the start orientation counted as at the start (rad)",
        )?,
    );
    let goal_tolerance = (
        param_f64("~goal_tolerance_m", d.goal_tolerance.0, "tool distance to the goal counted as reached (m)")?,
        param_f64(
            "~goal_tolerance_rad",
            d.goal_tolerance.1,
            "tool angle to the goal orientation counted as reached (rad)",
        )?,
    );
    Ok((max_correction, start_tolerance, goal_tolerance))
}

/// The guard's model of moving obstacles and of the arm's stop (`motomini_dik::dik::guard`'s
/// `motion`), the other fields the defaults.
fn read_obstacle_motion() -> Result<GuardConfig, String> {
    let d = GuardConfig::default();
    Ok(GuardConfig {
        max_obstacle_speed_m_s: param_f64(
            "~max_obstacle_speed_m_s",
            d.max_obstacle_speed_m_s,
            "largest believable speed of a live obstacle (m/s), > 0: a faster one holds the arm, one not updated within ~obstacle_timeout_s grows at it",
        )?,
        obstacle_timeout_s: param_f64(
            "~obstacle_timeout_s",
            d.obstacle_timeout_s,
            "how long a moving live obstacle's last pose is trusted (s), > 0; after it its motion is unknown (the worst case)",
        )?,
        servo_settle_s: param_f64(
            "~servo_settle_s",
            d.servo_settle_s,
            "how long the arm still moves after its command holds, beyond the measured delay (s): commands are certified against where moving obstacles can be over the delay + the period + this",
        )?,
        ..d
    })
}

/// The scene (`~scene`, in `~base_frame`) and the clearance guard's settings.
fn read_guard(base_frame: &str) -> Result<(Option<Scene>, String, GuardConfig), String> {
    let scene_file = param_string("~scene", "", "scene YAML whose spheres the clearance guard keeps the whole arm clear of; \"\": live spheres of `obstacles` only")?;
    let scene = if scene_file.is_empty() {
        None
    } else {
        Some(Scene::read(&scene_file).map_err(|e| format!("parameter ~scene: {e}"))?)
    };
    if let Some(sc) = scene.as_ref().filter(|sc| sc.frame != base_frame) {
        return Err(format!(
            "parameter ~scene: {scene_file}: frame `{}` is not the trajectory node's ~base_frame `{base_frame}`",
            sc.frame
        ));
    }
    let guard = GuardConfig {
        margin_m: scene.as_ref().map(|sc| sc.arm.min_clearance_m).unwrap_or(ArmParams::default().min_clearance_m),
        slow_distance_m: param_f64(
            "~collision_slow_distance_m",
            DEFAULT_SLOW_DISTANCE_M,
            "clearance below which the guard slows the arm (m), >= the scene's margin",
        )?,
        approach_time_s: param_f64(
            "~collision_approach_time_s",
            DEFAULT_APPROACH_TIME_S,
            "look-ahead of the guard along the motion (s), > 0",
        )?,
        max_live_spheres: param_whole(
            "~max_live_spheres",
            DEFAULT_MAX_LIVE_SPHERES,
            0.0,
            u32::MAX as f64,
            "most live spheres from `obstacles` the guard checks (more hold the arm)",
        )?,
        ..read_obstacle_motion()?
    };
    // The guard's rules; its error names the field, here the parameter.
    guard.validate().map_err(|e| match &e {
        GuardError::Config { field, message } => match *field {
            "margin_m" => format!("parameter ~scene: {scene_file}: arm.min_clearance_m: {message}"),
            "slow_distance_m" => format!("parameter ~collision_slow_distance_m: {message}"),
            "approach_time_s" => format!("parameter ~collision_approach_time_s: {message}"),
            "max_live_spheres" => format!("parameter ~max_live_spheres: {message}"),
            "max_obstacle_speed_m_s" => format!("parameter ~max_obstacle_speed_m_s: {message}"),
            "obstacle_timeout_s" => format!("parameter ~obstacle_timeout_s: {message}"),
            "servo_settle_s" => format!("parameter ~servo_settle_s: {message}"),
            _ => format!("parameters ~collision_*/~max_live_spheres: {e}"),
        },
        _ => format!("parameters ~collision_*/~max_live_spheres: {e}"),
    })?;
    Ok((scene, scene_file, guard))
}

pub fn read_params() -> Result<Params, String> {
    let mode = read_mode()?;
    let session = read_session()?;
    let tracker = read_tracker()?;
    let base_frame = param_string("~base_frame", "base", "the URDF frame the reference and the scene are in")?;
    let (scene, scene_file, mut guard) = read_guard(&base_frame)?;
    let cloud = crate::cloud_input::read_params()?;
    let max_accel_rad_s2 = read_max_accel()?;
    let marker_spheres = crate::cloud_input::with_cloud_limit(&mut guard, &cloud)?;
    let on_path_collision = match param_string("~on_path_collision", "refuse", "refuse (a path the guard would halt on is refused before anything moves) or guard (start, and let the guard halt)")?.as_str() {
        "refuse" => OnPathCollision::Refuse,
        "guard" => OnPathCollision::Guard,
        other => return Err(format!("parameter ~on_path_collision: `{other}`: expected `refuse` or `guard`")),
    };
    Ok(Params {
        mode,
        session,
        tracker,
        velocity_fraction: param_f64(
            "~velocity_limit_fraction",
            DEFAULT_VELOCITY_FRACTION,
            "fraction of the URDF joint velocity limits the loop may use, in (0, 1]",
        )?,
        margin_rad: param_f64(
            "~joint_limit_margin_rad",
            DEFAULT_JOINT_LIMIT_MARGIN_RAD,
            "margin kept inside the URDF joint position limits (rad)",
        )?,
        brake_accel_rad_s2: param_f64(
            "~brake_accel_rad_s2",
            DEFAULT_BRAKE_ACCEL_RAD_S2,
            "deceleration of the braking before a position limit (rad/s^2; a joint's ~max_accel_rad_s2 if lower)",
        )?,
        max_accel_rad_s2,
        startup_timeout_s: param_positive(
            "~startup_timeout_s",
            60.0,
            "wait for reference, joint_states and robot_status at most this long (s)",
        )?,
        robot_description: param_string(
            "~robot_description_param",
            "robot_description",
            "name of the parameter holding the URDF (unset there: the bundled MotoMINI URDF)",
        )?,
        base_frame,
        tip_frame: param_string("~tip_frame", "tool0", "the URDF frame tracked along the path")?,
        position_tolerance_rad: param_positive(
            "~position_mode_tolerance_rad",
            DEFAULT_POSITION_TOLERANCE_RAD,
            "position mode: joint distance counted as at a point (rad)",
        )?,
        position_timeout_s: param_positive(
            "~position_mode_timeout_s",
            DEFAULT_POSITION_TIMEOUT_S,
            "position mode: fault when a point is not reached within this (s)",
        )?,
        enable_timeout_s: param_positive(
            "~enable_timeout_s",
            10.0,
            "after robot_enable, wait for motion_possible and drives on at most this long (s)",
        )?,
        service_timeout_s: param_positive("~service_timeout_s", 10.0, "longest wait for a driver service's reply (s)")?,
        degenerate_path_m: param_positive(
            "~degenerate_path_m",
            0.001,
            "a path shorter than this the arm is at ends at once as already at the goal (m)",
        )?,
        scene,
        scene_file,
        guard,
        marker_spheres,
        cloud,
        on_path_collision,
        approach: ApproachMode::parse(&param_string(
            "~approach",
            "plan",
            "arm away from the path's start: plan (planned, checked and run with the path) or refuse",
        )?)
        .map_err(|e| format!("parameter ~approach: {e}"))?,
    })
}

/// `~max_accel_rad_s2`: one number for every joint or one per joint (the limiter checks the values).
fn read_max_accel() -> Result<JointVector, String> {
    param_per_joint(
        "~max_accel_rad_s2",
        DEFAULT_MAX_ACCEL_RAD_S2,
        "joint acceleration limit of every command, all modes (rad/s^2; one number, or one per joint in chain order)",
    )
}

/// The loop's joint limits by the limiter's rules (`JointLimiter::new`); a refused value is
/// named by its parameter: each is tried with the other two at their defaults.
pub fn limiter(chain: &Chain, p: &Params) -> Result<JointLimiter, String> {
    let (f, m, b) = (DEFAULT_VELOCITY_FRACTION, DEFAULT_JOINT_LIMIT_MARGIN_RAD, DEFAULT_BRAKE_ACCEL_RAD_S2);
    let tries = [
        ("velocity_limit_fraction", p.velocity_fraction, (p.velocity_fraction, m, b)),
        ("joint_limit_margin_rad", p.margin_rad, (f, p.margin_rad, b)),
        ("brake_accel_rad_s2", p.brake_accel_rad_s2, (f, m, p.brake_accel_rad_s2)),
    ];
    for (name, value, (f, m, b)) in tries {
        JointLimiter::new(chain, f, m, b).map_err(|e| format!("parameter ~{name}: {value} refused ({e})"))?;
    }
    JointLimiter::new(chain, p.velocity_fraction, p.margin_rad, p.brake_accel_rad_s2)
        .map_err(|e| format!("parameters ~velocity_limit_fraction/~joint_limit_margin_rad/~brake_accel_rad_s2: {e}"))?
        .with_max_accel(&p.max_accel_rad_s2)
        .map_err(|e| format!("parameter ~max_accel_rad_s2: {e}"))
}
