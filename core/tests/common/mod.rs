//! Shared helpers of the DIK integration tests: a paper-like test path and a simulated run.

// A simulation run or a benchmark reads top to bottom as one scenario: the 80-line rule
// (clippy.toml) is for the library, the nodes and the tools.
#![allow(clippy::too_many_lines)]
#![allow(dead_code)]

use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::datafile::PathPoint;
use motomini_dik::dik::guard::{Guard, LiveUpdate};
use motomini_dik::dik::modes::session::{SessionConfig, SessionStep, Stop, StreamingSession};
use motomini_dik::dik::{LatencyMode, StatusCode, Tracker, TrackerConfig};
use motomini_dik::kinematics::{
    ik, orientation_error, tool_down_pose, tool_down_rotation, Chain, IkOptions, JointVector, Pose,
};
use motomini_dik::motoros::emulator::plant::PlantConfig;
use motomini_dik::reference::Reference;
use motomini_dik::sim::{DelayedPlant, SimArm, SimDriver, StreamedPlant};
use nalgebra::{Translation3, UnitQuaternion, Vector3};

pub mod moving;

/// The paper's start and goal (section V.A) joined by a curve bulging sideways, 133 points,
/// 14.2 s in total with uneven Δt (like the adaptive step of the modified APF).
pub fn paper_like_path() -> Vec<PathPoint> {
    let start = Vector3::new(0.207, 0.1, 0.015);
    let goal = Vector3::new(0.096, -0.201, -0.14);
    let side = Vector3::new(0.04, 0.0, 0.01);
    let n = 133;
    let weights: Vec<f64> = (0..n - 1).map(|i| 1.0 + 0.4 * (i as f64 * 0.3).sin()).collect();
    let total: f64 = weights.iter().sum();
    (0..n)
        .map(|i| {
            let s = i as f64 / (n - 1) as f64;
            let position_m = start + (goal - start) * s + side * (std::f64::consts::PI * s).sin();
            let dt_s = if i + 1 < n { 14.2 * weights[i] / total } else { 0.1 };
            PathPoint { position_m, rpy_rad: None, dt_s }
        })
        .collect()
}

pub struct RunResult {
    /// Largest |p_d(t) - p(t)| while the reference moves, t in [0, T] on the tracker's clock.
    pub max_error_during_motion_m: f64,
    /// Largest |p_d(t) - p(t)| over every measurement after the clock started, also past the
    /// plan's end (the goal is then p_d): what the ROS rostest peer takes as its max.
    pub max_error_whole_run_m: f64,
    /// Reference time of that maximum (s).
    pub max_error_at_s: f64,
    pub final_error_m: f64,
    /// Reference time at which the true arm first came within 0.5 mm of the goal, minus T.
    pub arrival_delay_s: Option<f64>,
    pub latency_estimate_s: Option<f64>,
    pub done: bool,
    pub max_velocity_ratio: f64,
    /// Largest |e_o(R_d, R)| of the true arm while the reference moves (rad): against the
    /// reference's R_d(t) when it has an orientation track, else the held tool-down R_d.
    pub max_orientation_error_rad: f64,
    /// Orientation error of the true arm against the goal's R_d at the end (rad).
    pub final_orientation_error_rad: f64,
    /// With a guard: the smallest whole-arm clearance of the true (simulated) arm over the run
    /// (m, the guard's spheres; +∞ without a guard), cycles the guard slowed and held the
    /// command, and the session's stop that ended the run (a collision stop), if any.
    pub min_clearance_m: f64,
    /// Wall time of each session cycle (s): the step time.
    pub cycle_times_s: Vec<f64>,
    pub slowed_cycles: usize,
    pub halted_cycles: usize,
    pub stopped: Option<Stop>,
}

/// The simulated arm of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SimPlant {
    /// [`DelayedPlant`]: each point reached `delay_s` after its due time (stream start +
    /// time_from_start), linear between points, the servo lag stepped once a loop period;
    /// measured at the loop's time, stamped 3 ms earlier; uniform noise (rad).
    Delayed { delay_s: f64, servo_lag_s: f64, noise_rad: f64 },
    /// [`StreamedPlant`]: the mock's plant with the firmware's timing (segments from the
    /// streamed (q, q_dot, time) points, cubic Hermite at 4 ms, `transport_latency_s` from
    /// arrival, first-order servo lag, the URDF's limits); joint states every 25 ms at
    /// `state_phase_s` of the period, each read by the first loop cycle 0.5 ms or more after it
    /// (once, like the node's stamp check); the loop wakes every 25 ms within ±`loop_jitter_s`
    /// (deterministic); Gaussian noise sd `noise_rad`. The figures of the ROS mock and the TCP
    /// emulator, without the driver and the wire.
    Mock { transport_latency_s: f64, servo_lag_s: f64, state_phase_s: f64, loop_jitter_s: f64, noise_rad: f64 },
}

impl SimPlant {
    /// The mock's defaults (0.18 s transport latency, 20 ms servo lag) at `transport_latency_s`,
    /// joint states half a period off the loop, 0.5 ms of loop jitter (the node's p99 is
    /// 0.4-0.8 ms on the live mock), no noise.
    pub fn mock(transport_latency_s: f64) -> SimPlant {
        SimPlant::Mock {
            transport_latency_s,
            servo_lag_s: PlantConfig::default().servo_time_constant_s,
            state_phase_s: 0.0125,
            loop_jitter_s: 0.0005,
            noise_rad: 0.0,
        }
    }
}

/// Either plant behind one interface.
pub enum Arm {
    Delayed(Box<DelayedPlant>),
    Mock(Box<StreamedPlant>),
}

impl SimArm for Arm {
    fn command(&mut self, now_s: f64, time_from_start_s: f64, q: &JointVector, qdot: &JointVector) {
        match self {
            Arm::Delayed(p) => p.command(now_s, time_from_start_s, q),
            Arm::Mock(p) => p.command(now_s, time_from_start_s, q, qdot),
        }
    }
    fn stop(&mut self, now_s: f64) {
        match self {
            Arm::Delayed(p) => p.stop(now_s),
            Arm::Mock(p) => p.stop(now_s),
        }
    }
    fn advance(&mut self, now_s: f64) {
        match self {
            Arm::Delayed(p) => p.advance(now_s),
            Arm::Mock(p) => p.advance(now_s),
        }
    }
    fn q_rad(&self) -> JointVector {
        match self {
            Arm::Delayed(p) => p.q_rad(),
            Arm::Mock(p) => p.q_rad(),
        }
    }
    fn measure(&mut self) -> JointVector {
        match self {
            Arm::Delayed(p) => p.measure(),
            Arm::Mock(p) => p.measure(),
        }
    }
}

/// The session settings of the simulated runs: the node's defaults at 40 Hz, the run ending at
/// the goal.
pub fn sim_session_config() -> SessionConfig {
    SessionConfig {
        period_s: 0.025,
        stream_lead_s: 0.05,
        stream_max_gap_s: 0.5,
        exit_when_done: true,
        ..SessionConfig::default()
    }
}

/// Runs the tracker against a delayed plant at 40 Hz for up to `max_s` simulated seconds.
pub fn simulate(config: TrackerConfig, q0: JointVector, plant_delay_s: f64, noise_rad: f64, max_s: f64) -> RunResult {
    simulate_path(&paper_like_path(), config, q0, plant_delay_s, 0.0, noise_rad, max_s)
}

/// The project's modified-APF path on the paper scene (config/paper_path_modified.txt).
pub fn paper_path() -> Vec<PathPoint> {
    motomini_dik::datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_path_modified.txt")).unwrap()
}

/// Like [`simulate`] on any path, with a first-order servo lag in the plant.
pub fn simulate_path(
    path: &[PathPoint],
    config: TrackerConfig,
    q0: JointVector,
    plant_delay_s: f64,
    servo_lag_s: f64,
    noise_rad: f64,
    max_s: f64,
) -> RunResult {
    simulate_guarded(path, config, q0, plant_delay_s, servo_lag_s, noise_rad, max_s, None)
}

/// Like [`simulate_path`] with the whole-arm clearance guard on every command: the run ends
/// at the goal, at `max_s`, or when the tracker stops (a collision stop is returned in
/// `stopped`, anything else panics).
#[allow(clippy::too_many_arguments)]
pub fn simulate_guarded(
    path: &[PathPoint],
    config: TrackerConfig,
    q0: JointVector,
    plant_delay_s: f64,
    servo_lag_s: f64,
    noise_rad: f64,
    max_s: f64,
    guard: Option<Guard>,
) -> RunResult {
    simulate_on(path, config, q0, SimPlant::Delayed { delay_s: plant_delay_s, servo_lag_s, noise_rad }, max_s, guard)
}

/// The run of [`simulate_guarded`] on any [`SimPlant`].
pub fn simulate_on(
    path: &[PathPoint],
    config: TrackerConfig,
    q0: JointVector,
    plant: SimPlant,
    max_s: f64,
    guard: Option<Guard>,
) -> RunResult {
    simulate_among(path, config, q0, plant, max_s, guard, &mut |_, _| None, false)
}

/// The run of [`simulate_on`] with live obstacles: before every cycle `obstacles(t, q)` (the
/// time and the arm's true joints then) may hand the session a new live set. `any_stop`: any
/// stop of the session ends the run in `stopped` (else only a collision stop does, and any
/// other panics).
#[allow(clippy::too_many_arguments)]
pub fn simulate_among(
    path: &[PathPoint],
    config: TrackerConfig,
    q0: JointVector,
    plant: SimPlant,
    max_s: f64,
    guard: Option<Guard>,
    obstacles: &mut dyn FnMut(f64, &JointVector) -> Option<LiveUpdate>,
    any_stop: bool,
) -> RunResult {
    let chain = Chain::motomini().unwrap();
    let reference = Reference::from_path(path, 0.025).unwrap();
    let goal = reference.goal_m();
    let duration = reference.duration_s();
    let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
    let vmax = chain.velocity_limits_rad_s();
    let mut tracker = Tracker::new(chain.clone(), reference, *tool_down_rotation().matrix(), limiter, config).unwrap();
    let checker = guard.clone();
    if let Some(g) = guard {
        tracker.set_guard(g).unwrap();
    }
    let (arm, state_phase_s, loop_jitter_s) = match plant {
        SimPlant::Delayed { delay_s, servo_lag_s, noise_rad } => {
            let mut p = DelayedPlant::new(q0, delay_s);
            p.noise_rad = noise_rad;
            p.servo_lag_s = servo_lag_s;
            (Arm::Delayed(Box::new(p)), None, 0.0)
        }
        SimPlant::Mock { transport_latency_s, servo_lag_s, state_phase_s, loop_jitter_s, noise_rad } => {
            let config = PlantConfig {
                transport_latency_s,
                servo_time_constant_s: servo_lag_s,
                position_noise_rad: noise_rad,
                ..PlantConfig::default()
            };
            (
                Arm::Mock(Box::new(StreamedPlant::new(config, chain.limits().clone(), q0))),
                Some(state_phase_s),
                loop_jitter_s,
            )
        }
    };
    // The node's streaming session against the simulated driver: its first cycle opens the
    // stream at the arm's measured position (a zero-velocity start point).
    let mut session = StreamingSession::new(tracker, sim_session_config()).unwrap();
    let mut driver = SimDriver::new(arm);
    driver.print_log = std::env::var("DIK_TRACE").is_ok();
    let period = 0.025;
    let mut t = 0.0;
    driver.now_s = t;
    driver.publish_state(t, t);
    match session.cycle(t, &mut driver) {
        SessionStep::Continue(d) if d.cycle.is_none() && driver.is_streaming() => {}
        other => panic!("the stream did not start: {other:?}"),
    }
    // Mock: the next joint state's time, and the latest one read (stamp, joint positions).
    let mut next_state_s = state_phase_s.unwrap_or(0.0);
    let mut state = (0.0, q0);
    let mut jitter_state = 0.37f64;
    let mut result = RunResult {
        max_error_during_motion_m: 0.0,
        max_error_whole_run_m: 0.0,
        max_error_at_s: 0.0,
        final_error_m: f64::NAN,
        arrival_delay_s: None,
        latency_estimate_s: None,
        done: false,
        max_velocity_ratio: 0.0,
        max_orientation_error_rad: 0.0,
        final_orientation_error_rad: f64::NAN,
        min_clearance_m: f64::INFINITY,
        cycle_times_s: Vec::new(),
        slowed_cycles: 0,
        halted_cycles: 0,
        stopped: None,
    };
    let held = *tool_down_rotation().matrix();
    let mut k = 0u64;
    while t < max_s {
        k += 1;
        // 0.3183 is the recurrence's increment, not 1/pi.
        #[allow(clippy::approx_constant)]
        {
            jitter_state = (jitter_state * 7919.0 + 0.3183).fract();
        }
        t = k as f64 * period + (jitter_state - 0.5) * 2.0 * loop_jitter_s;
        driver.now_s = t;
        // The measurement the session reads this cycle: (stamp, joint positions).
        let (stamp, q_measured) = if state_phase_s.is_some() {
            while next_state_s <= t - 0.0005 {
                driver.arm.advance(next_state_s);
                driver.publish_state(next_state_s, next_state_s);
                state = (next_state_s, driver.feedback.joint.expect("published").q);
                next_state_s += period;
            }
            driver.arm.advance(t);
            state
        } else {
            driver.arm.advance(t);
            // joint_states stamped 3 ms before the loop wakes (another clock phase).
            driver.publish_state(t - 0.003, t);
            (t - 0.003, driver.arm.q_rad())
        };
        if let Some(update) = obstacles(t, &driver.arm.q_rad()) {
            driver.live = Some(update);
        }
        let cycle_start = std::time::Instant::now();
        let step = session.cycle(t, &mut driver);
        result.cycle_times_s.push(cycle_start.elapsed().as_secs_f64());
        let (cycle, done) = match step {
            SessionStep::Continue(d) => (d.cycle, false),
            SessionStep::Done(d) => (d.cycle, true),
            SessionStep::Stopped(stop) if any_stop || stop.code == StatusCode::StoppedCollision => {
                result.stopped = Some(stop);
                break;
            }
            SessionStep::Stopped(stop) => panic!("tracker: {}", stop.why),
        };
        let cycle = cycle.unwrap_or_else(|| panic!("no point streamed at t {t:.3}"));
        let tracker = session.tracker();
        match cycle.status {
            StatusCode::DecelerateForCollision => result.slowed_cycles += 1,
            StatusCode::HaltForCollision => result.halted_cycles += 1,
            _ => {}
        }
        if let Some(g) = &checker {
            result.min_clearance_m = result.min_clearance_m.min(g.clearance(&driver.arm.q_rad()).clearance_m);
        }
        if std::env::var("DIK_TRACE").is_ok() && k % 2 == 0 {
            let m = tracker.measured().unwrap();
            println!(
                "t {t:.3} tau {:.3} status {:?} d {:.3} tau_m {:?} err {:.3} mm",
                cycle.reference_time_s,
                cycle.status,
                cycle.latency_s,
                m.reference_time_s,
                m.error.fixed_rows::<3>(0).norm() * 1e3
            );
        }
        for i in 0..6 {
            result.max_velocity_ratio = result.max_velocity_ratio.max(cycle.qdot_rad_s[i].abs() / vmax[i]);
        }
        // The arm against the reference at the measurement's time: with the delayed plant its
        // true position at the loop's time; with the mock's, the joint state the tracker read
        // (what the node publishes and the rostest peer measures).
        let true_pose = chain.forward(&q_measured);
        let true_pos = true_pose.translation.vector;
        if let Some(start) = tracker.clock_start_s() {
            let tau = stamp - start;
            if tau >= 0.0 {
                let e = (tracker.reference().sample_at(tau).position_m - true_pos).norm();
                result.max_error_whole_run_m = result.max_error_whole_run_m.max(e);
            }
            if tau >= 0.0 && tau <= duration {
                let desired = tracker.reference().sample_at(tau);
                let e = (desired.position_m - true_pos).norm();
                if e > result.max_error_during_motion_m {
                    result.max_error_during_motion_m = e;
                    result.max_error_at_s = tau;
                }
                let eo = orientation_error(&desired.rotation_or(&held), &true_pose.rotation).norm();
                result.max_orientation_error_rad = result.max_orientation_error_rad.max(eo);
            }
            if result.arrival_delay_s.is_none() && (goal - true_pos).norm() < 0.0005 && tau > 0.5 * duration {
                result.arrival_delay_s = Some(tau - duration);
            }
        }
        if done {
            result.done = true;
            break;
        }
    }
    let tracker = session.tracker();
    let q_end = driver.arm.q_rad();
    result.final_error_m = (goal - chain.forward(&q_end).translation.vector).norm();
    let goal_rotation = tracker.reference().sample_at(f64::INFINITY).rotation_or(&held);
    result.final_orientation_error_rad = orientation_error(&goal_rotation, &chain.forward(&q_end).rotation).norm();
    result.latency_estimate_s = tracker.latency_estimate_s();
    result
}

/// Joint positions with the tool down at the path's start.
pub fn q_at_path_start() -> JointVector {
    q_at(&paper_like_path()[0].position_m)
}

/// Joint positions with the tool down at `start`.
pub fn q_at(start: &Vector3<f64>) -> JointVector {
    let chain = Chain::motomini().unwrap();
    let start = *start;
    ik(&chain, &tool_down_pose(&start), &JointVector::new(0.4, 0.3, -0.3, 0.0, -0.3, 0.4), &IkOptions::default())
        .unwrap()
        .q_rad
}

/// Joint positions with the tool at `start` with orientation `rotation` (near the tool-down
/// seed of [`q_at`]).
pub fn q_at_pose(start: &Vector3<f64>, rotation: &UnitQuaternion<f64>) -> JointVector {
    let chain = Chain::motomini().unwrap();
    let pose = Pose::from_parts(Translation3::from(*start), rotation.to_rotation_matrix());
    ik(&chain, &pose, &q_at(start), &IkOptions::default()).unwrap().q_rad
}

pub fn auto_config() -> TrackerConfig {
    TrackerConfig { latency: LatencyMode::Auto { prior_s: 0.2 }, ..TrackerConfig::default() }
}
