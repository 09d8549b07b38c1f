//! The streaming session (`dik::modes::session`, what the trajectory node runs every `~period` in
//! streaming mode) against the simulated driver (`motomini_dik::sim::SimDriver`: the delayed plant of
//! the mock, MotoROS' start rule, injectable faults): the stop rules and their codes and
//! messages, `~on_fault: wait` and the restart at the current position, a refused point, a
//! stream gap, the guard's collision stop, live obstacles, the goal, a shutdown; and a
//! streaming cycle makes no heap allocation. Before this, only the rostests reached these rules.

use motomini_dik_test_support::alloc;
mod common;

use alloc::allocations;
use common::*;
use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::datafile::{self, PathPoint};
use motomini_dik::dik::guard::{Guard, GuardConfig, LiveSphere, LiveUpdate};
use motomini_dik::dik::modes::session::{
    LogLevel, OnFault, SessionConfig, SessionStep, Stop, StreamingSession, GOAL_REACHED, RESUME_READY_S,
    SHUTDOWN_MESSAGE, WAIT_MESSAGE,
};
use motomini_dik::dik::modes::supervisor::RECENT_LEN;
use motomini_dik::dik::{Measured, StatusCode, Tracker, TrackerConfig};
use motomini_dik::kinematics::{tool_down_rotation, Chain, JointVector};
use motomini_dik::motoros::emulator::firmware::firmware_start_tolerance_rad;
use motomini_dik::reference::Reference;
use motomini_dik::results::metrics::{error_series, error_series_on_clock, TrackingMetrics, CONVERGENCE_THRESHOLD_M};
use motomini_dik::results::Trajectory;
use motomini_dik::sim::{DelayedPlant, SimArm, SimDriver, REFUSED_3011};
use nalgebra::Vector3;

const PERIOD_S: f64 = 0.025;
const DELAY_S: f64 = 0.18;
const SERVO_LAG_S: f64 = 0.02;
/// Joint noise of the simulated feedback (rad, uniform): more than MotoROS' 30 pulses
/// (1.3e-5 rad on joints 1-2), so a start point from one sample could be refused (3011); the
/// session's averaged resting position is not.
const NOISE_RAD: f64 = 2e-5;
/// Joint noise below the 30 pulses, for the restarts that find a single sample at rest (the
/// start is then that sample: [`DriverFeedback::start_position`] averages only the samples
/// within 5e-4 rad of the latest, and the ones before the stop are the arm in motion).
///
/// [`DriverFeedback::start_position`]: motomini_dik::dik::modes::supervisor::DriverFeedback::start_position
const SINGLE_SAMPLE_NOISE_RAD: f64 = 5e-6;

/// An arm whose feedback is off by `offset` (an encoder offset: the emulator's
/// `--feedback-offset-rad`).
struct OffsetArm {
    plant: DelayedPlant,
    offset: JointVector,
}

impl SimArm for OffsetArm {
    fn command(&mut self, now_s: f64, time_from_start_s: f64, q: &JointVector, qdot: &JointVector) {
        SimArm::command(&mut self.plant, now_s, time_from_start_s, q, qdot)
    }
    fn stop(&mut self, now_s: f64) {
        SimArm::stop(&mut self.plant, now_s)
    }
    fn advance(&mut self, now_s: f64) {
        SimArm::advance(&mut self.plant, now_s)
    }
    fn q_rad(&self) -> JointVector {
        self.plant.q_rad()
    }
    fn measure(&mut self) -> JointVector {
        self.plant.measure() + self.offset
    }
}

/// What a cycle came to (owned).
#[derive(Debug)]
enum Outcome {
    Continue,
    Stopped(Stop),
    Done,
}

/// A session, its simulated driver and what the node would have published.
struct Rig<A> {
    session: StreamingSession,
    driver: SimDriver<A>,
    chain: Chain,
    goal_m: Vector3<f64>,
    t: f64,
    /// Every `~status`: (time, code, message).
    statuses: Vec<(f64, StatusCode, String)>,
    /// Times of the cycles that streamed a point (after a start point).
    streamed: Vec<f64>,
    /// Every measurement the node would publish on `~tracking_error`.
    measured: Vec<Measured>,
}

struct Setup {
    path: Vec<PathPoint>,
    tracker: TrackerConfig,
    session: SessionConfig,
    guard: Option<Guard>,
    noise_rad: f64,
}

impl Default for Setup {
    fn default() -> Self {
        Setup {
            path: paper_like_path(),
            tracker: auto_config(),
            session: SessionConfig { exit_when_done: true, ..SessionConfig::default() },
            guard: None,
            noise_rad: NOISE_RAD,
        }
    }
}

fn on_fault(on_fault: OnFault, noise_rad: f64) -> Setup {
    Setup {
        session: SessionConfig { on_fault, exit_when_done: true, ..SessionConfig::default() },
        noise_rad,
        ..Setup::default()
    }
}

fn rig(setup: Setup) -> Rig<DelayedPlant> {
    let q0 = q_at(&setup.path[0].position_m);
    let mut plant = DelayedPlant::new(q0, DELAY_S);
    plant.servo_lag_s = SERVO_LAG_S;
    plant.noise_rad = setup.noise_rad;
    rig_with(setup, plant)
}

fn rig_with<A: SimArm>(setup: Setup, arm: A) -> Rig<A> {
    let chain = Chain::motomini().unwrap();
    let reference = Reference::from_path(&setup.path, PERIOD_S).unwrap();
    let goal_m = reference.goal_m();
    let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
    let mut tracker =
        Tracker::new(chain.clone(), reference, *tool_down_rotation().matrix(), limiter, setup.tracker).unwrap();
    if let Some(g) = setup.guard {
        tracker.set_guard(g).unwrap();
    }
    let session = StreamingSession::new(tracker, setup.session).unwrap();
    let mut driver = SimDriver::new(arm);
    driver.start_tolerance_rad = Some(firmware_start_tolerance_rad(chain.limits()));
    driver.print_log = std::env::var("DIK_TRACE").is_ok();
    // A full window of joint states at rest before the first cycle (the node waits for it).
    for k in 0..RECENT_LEN {
        driver.tick(-((RECENT_LEN - k) as f64) * PERIOD_S);
    }
    Rig {
        session,
        driver,
        chain,
        goal_m,
        t: -PERIOD_S,
        statuses: Vec::new(),
        streamed: Vec::new(),
        measured: Vec::new(),
    }
}

impl<A: SimArm> Rig<A> {
    /// The next period: the driver's state published, one session cycle, its output recorded.
    fn cycle(&mut self) -> Outcome {
        self.t += PERIOD_S;
        let t = self.t;
        self.driver.tick(t);
        let (diagnostics, outcome) = match self.session.cycle(t, &mut self.driver) {
            SessionStep::Continue(d) => (Some(d), Outcome::Continue),
            SessionStep::Done(d) => (Some(d), Outcome::Done),
            SessionStep::Stopped(stop) => (None, Outcome::Stopped(stop)),
        };
        if let Some(d) = diagnostics {
            for s in d.statuses() {
                self.statuses.push((t, s.code, s.message.to_string()));
            }
            if d.cycle.is_some() {
                self.streamed.push(t);
            }
            if let Some((m, _)) = &d.measured {
                self.measured.push(*m);
            }
        }
        if let Outcome::Stopped(stop) = &outcome {
            let s = stop.status();
            self.statuses.push((t, s.code, s.message.to_string()));
        }
        outcome
    }

    /// Cycles until `until` holds (Continue) or the session stops or ends; panics after `max_s`.
    fn run_until(&mut self, max_s: f64, mut until: impl FnMut(&Self) -> bool) -> Outcome {
        let end = self.t + max_s;
        while self.t < end {
            let outcome = self.cycle();
            if !matches!(outcome, Outcome::Continue) || until(self) {
                return outcome;
            }
        }
        panic!("nothing happened within {max_s} s (t {:.3})", self.t);
    }

    /// Cycles to the end of the session.
    fn run_to_end(&mut self, max_s: f64) -> Outcome {
        self.run_until(max_s, |_| false)
    }

    /// The true tool position (m).
    fn tool_m(&self) -> Vector3<f64> {
        self.chain.forward(&self.driver.arm.q_rad()).translation.vector
    }

    /// Cycles until the tool is `distance_m` from the path's start.
    fn run_into_path(&mut self, distance_m: f64) {
        let start = paper_like_path()[0].position_m;
        let outcome = self.run_until(10.0, |r| (r.tool_m() - start).norm() > distance_m);
        assert!(matches!(outcome, Outcome::Continue), "{outcome:?}");
        assert_eq!(self.driver.starts.len(), 1);
    }

    fn logged(&self, level: LogLevel, text: &str) -> usize {
        self.driver.log.iter().filter(|(l, m)| *l == level && m.contains(text)).count()
    }

    fn final_error_m(&self) -> f64 {
        (self.goal_m - self.tool_m()).norm()
    }

    /// Every stream start: zero velocity, accepted by MotoROS' rules, at the arm's position
    /// within the 30 pulses (no 3011, no jump).
    fn check_starts(&self) {
        let tolerance = firmware_start_tolerance_rad(self.chain.limits());
        for (k, s) in self.driver.starts.iter().enumerate() {
            assert!(s.accepted, "start {k} refused: {s:?}");
            assert_eq!(s.qdot_rad_s, JointVector::zeros(), "start {k}: not a zero-velocity point");
            for j in 0..6 {
                assert!(
                    (s.q_rad[j] - s.arm_q_rad[j]).abs() <= tolerance[j],
                    "start {k} joint {j}: {:.2e} rad from the arm",
                    s.q_rad[j] - s.arm_q_rad[j]
                );
            }
        }
    }
}

fn stopped(outcome: Outcome) -> Stop {
    match outcome {
        Outcome::Stopped(stop) => stop,
        other => panic!("not stopped: {other:?}"),
    }
}

#[test]
fn a_run_starts_at_the_averaged_resting_position_and_ends_at_the_goal() {
    let mut r = rig(Setup::default());
    assert!(matches!(r.cycle(), Outcome::Continue));
    // The first cycle sends the start point only (nothing published).
    assert!(r.statuses.is_empty() && r.streamed.is_empty());
    assert_eq!(r.driver.starts.len(), 1);
    assert_eq!(r.logged(LogLevel::Info, "stream started at the current position ["), 1);
    // The start is the mean of the resting samples, not the last (noisy) one.
    let last = r.driver.feedback.joint.unwrap().q;
    let start = r.driver.starts[0];
    assert!((start.q_rad - start.arm_q_rad).amax() < 0.3 * NOISE_RAD, "{:.2e}", (start.q_rad - start.arm_q_rad).amax());
    assert!((start.q_rad - last).amax() > 0.0);
    let outcome = r.run_to_end(40.0);
    assert!(matches!(outcome, Outcome::Done), "{outcome:?}");
    r.check_starts();
    assert_eq!(r.driver.starts.len(), 1);
    assert_eq!(r.driver.ends, vec![r.t], "the goal ends the stream, once");
    let (t, code, message) = r.statuses.last().unwrap();
    assert_eq!((*t, *code, message.as_str()), (r.t, StatusCode::Done, GOAL_REACHED));
    assert!(r.final_error_m() < 0.0005, "{}", r.final_error_m());
    assert_eq!(r.logged(LogLevel::Info, "goal reached: max position error during motion "), 1);
    assert_eq!(r.logged(LogLevel::Info, "loop compute per cycle: "), 1);
    assert_eq!(r.session.stats().cycles(), r.streamed.len());
    assert!(r.session.stats().arrival_s.is_some());
}

#[test]
fn at_the_goal_without_exit_when_done_the_session_holds_done() {
    let mut r = rig(Setup { session: SessionConfig::default(), ..Setup::default() });
    r.run_until(40.0, |r| r.statuses.last().is_some_and(|s| s.1 == StatusCode::Done));
    let (t_done, points) = (r.t, r.driver.points);
    // The goal's cycle: the step's status (DONE as the tracker names it), then DONE "goal reached".
    let n = r.statuses.len();
    assert_eq!(
        (r.statuses[n - 2].0, r.statuses[n - 2].1, r.statuses[n - 2].2.as_str()),
        (t_done, StatusCode::Done, "DONE")
    );
    assert_eq!((r.statuses[n - 1].0, r.statuses[n - 1].2.as_str()), (t_done, GOAL_REACHED));
    for _ in 0..20 {
        assert!(matches!(r.cycle(), Outcome::Continue));
        let (t, code, message) = r.statuses.last().unwrap();
        assert_eq!((*t, *code, message.as_str()), (r.t, StatusCode::Done, GOAL_REACHED));
    }
    assert_eq!(r.driver.points, points, "nothing streamed after the goal");
    assert_eq!(r.driver.ends, vec![t_done]);
}

#[test]
fn stale_state_stops_at_once_with_the_empty_stream() {
    let mut r = rig(Setup::default());
    r.run_into_path(0.02);
    let t_fault = r.t;
    r.driver.silent_until_s = t_fault + 2.0;
    let stop = stopped(r.run_to_end(1.0));
    assert_eq!(stop.code, StatusCode::StoppedStaleState);
    assert!(
        stop.why.starts_with("joint_states is stale: last one 0.2")
            && stop.why.ends_with(" s ago (~stale_state_timeout_s 0.2 s)"),
        "{}",
        stop.why
    );
    assert!(r.t - t_fault <= 0.2 + 2.0 * PERIOD_S, "stopped {:.3} s after the fault", r.t - t_fault);
    assert_eq!(r.driver.ends, vec![r.t], "the empty message at the stop");
    assert!(!r.driver.is_streaming());
    let status = stop.status();
    assert_eq!(
        (status.code, status.message.to_string(), status.velocity_scale),
        (StatusCode::StoppedStaleState, stop.why.clone(), 0.0)
    );
    assert_eq!(r.logged(LogLevel::Error, &format!("stopping the arm: {}", stop.why)), 1);
    assert_eq!(r.logged(LogLevel::Info, "loop compute per cycle: "), 1);
    // The arm at rest.
    let q = r.driver.arm.q_rad();
    r.driver.arm.advance(r.t + 1.0);
    assert_eq!(r.driver.arm.q_rad(), q);
}

#[test]
fn alarm_e_stop_and_drives_off_stop_with_their_codes() {
    type Inject = fn(&mut SimDriver<DelayedPlant>);
    let cases: [(Inject, StatusCode, &str); 3] = [
        (|d| d.inject_alarm(4321), StatusCode::StoppedRobotError, "robot_status: in_error, alarm code 4321"),
        (|d| d.set_estop(true), StatusCode::StoppedEStop, "robot_status: e_stopped (emergency stop pressed)"),
        (|d| d.set_drives(false), StatusCode::StoppedDrivesOff, "robot_status: drives_powered is false (servos off)"),
    ];
    for (inject, code, why) in cases {
        let mut r = rig(Setup::default());
        r.run_into_path(0.02);
        let (t_fault, points) = (r.t, r.driver.points);
        inject(&mut r.driver);
        let stop = stopped(r.cycle());
        assert_eq!((stop.code, stop.why.as_str()), (code, why));
        assert!((r.t - t_fault - PERIOD_S).abs() < 1e-9, "{why}: stopped at the next cycle");
        assert_eq!(r.driver.points, points, "{why}: nothing sent after the fault");
        assert_eq!(r.driver.ends, vec![r.t]);
        assert_eq!(r.logged(LogLevel::Error, &format!("stopping the arm: {why}")), 1);
        assert_eq!(r.statuses.last().unwrap().1, code);
    }
}

#[test]
fn on_fault_wait_an_alarm_waits_then_restarts_at_the_current_position_and_reaches_the_goal() {
    let mut r = rig(on_fault(OnFault::Wait, NOISE_RAD));
    r.run_into_path(0.02);
    r.driver.inject_alarm(4321);
    let (t_fault, points) = (r.t, r.driver.points);
    let why = "robot_status: in_error, alarm code 4321";
    // 3 s in alarm: the fault's status every cycle, nothing streamed, the node waits.
    while r.t < t_fault + 3.0 {
        assert!(matches!(r.cycle(), Outcome::Continue));
        let (t, code, message) = r.statuses.last().unwrap();
        assert_eq!((*t, *code, message.as_str()), (r.t, StatusCode::StoppedRobotError, why));
    }
    assert_eq!(r.session.fault(), Some(StatusCode::StoppedRobotError));
    assert_eq!(r.driver.points, points, "nothing streamed while in alarm");
    assert_eq!(r.driver.ends.len(), 1, "one empty message");
    assert_eq!(r.logged(LogLevel::Error, &format!("stopping the arm: {why}")), 1);
    assert_eq!(r.logged(LogLevel::Warn, WAIT_MESSAGE), 1);
    // The operator's robot_enable: the stream restarts at the current position once the
    // controller has been ready for RESUME_READY_S.
    assert!(r.driver.robot_enable());
    let t_enable = r.t;
    r.run_until(1.0, |r| r.driver.starts.len() == 2);
    assert_eq!(
        r.logged(LogLevel::Info, "recovered from STOPPED_ROBOT_ERROR: restarting the stream at the current position"),
        1
    );
    assert_eq!(r.driver.starts[1].time_s, r.t);
    let waited_s = r.t - t_enable;
    assert!((RESUME_READY_S - 1e-9..=RESUME_READY_S + 2.0 * PERIOD_S).contains(&waited_s), "{waited_s}");
    let outcome = r.run_to_end(60.0);
    assert!(matches!(outcome, Outcome::Done), "{outcome:?}");
    r.check_starts();
    assert_eq!(r.driver.starts.len(), 2, "two streams");
    assert!(r.final_error_m() < 0.0005, "{}", r.final_error_m());
    let done = &r.statuses.last().unwrap().2;
    assert_eq!(done, &format!("{GOAL_REACHED} after recovering from STOPPED_ROBOT_ERROR ({why})"));
}

#[test]
fn on_fault_wait_never_streams_while_start_traj_mode_runs() {
    // robot_enable's START_TRAJ_MODE takes 1.5 s (the emulator's default): the servos are on at
    // once, motion_possible only at its end. A point meanwhile would be refused.
    let mut r = rig(on_fault(OnFault::Wait, NOISE_RAD));
    r.driver.enable_delay_s = 1.5;
    r.run_into_path(0.02);
    r.driver.set_estop(true);
    r.run_until(1.0, |r| r.session.fault() == Some(StatusCode::StoppedEStop));
    r.driver.set_estop(false);
    let points = r.driver.points;
    for _ in 0..20 {
        assert!(matches!(r.cycle(), Outcome::Continue));
    }
    assert_eq!(r.session.fault(), Some(StatusCode::StoppedDrivesOff), "released, the servos still off");
    assert!(r.driver.robot_enable());
    let t_enable = r.t;
    r.run_until(3.0, |r| r.driver.starts.len() == 2);
    let waited_s = r.t - t_enable;
    assert!((1.5 + RESUME_READY_S - 1e-9..=1.5 + RESUME_READY_S + 2.0 * PERIOD_S).contains(&waited_s), "{waited_s}");
    assert_eq!(r.driver.points, points + 1, "nothing sent while START_TRAJ_MODE ran, then the start point");
    let waiting: Vec<_> = r.statuses.iter().filter(|s| s.0 > t_enable && s.0 < t_enable + 1.5).collect();
    assert!(
        !waiting.is_empty()
            && waiting.iter().all(|s| s.1 == StatusCode::StoppedDrivesOff && s.2.contains("motion_possible is false")),
        "{waiting:?}"
    );
    assert!(r.driver.feedback.refused.is_none());
    let outcome = r.run_to_end(60.0);
    assert!(matches!(outcome, Outcome::Done), "{outcome:?}");
    r.check_starts();
    assert!(r.final_error_m() < 0.0005, "{}", r.final_error_m());
    let done = &r.statuses.last().unwrap().2;
    assert!(
        done.starts_with("goal reached after recovering from STOPPED_E_STOP (robot_status: e_stopped")
            && done.contains(", then STOPPED_DRIVES_OFF (robot_status: drives_powered is false"),
        "{done}"
    );
}

#[test]
fn on_fault_wait_stale_state_longer_than_the_driver_timeout_restarts_and_reaches_the_goal() {
    let mut r = rig(on_fault(OnFault::Wait, SINGLE_SAMPLE_NOISE_RAD));
    r.run_into_path(0.02);
    let t_fault = r.t;
    r.driver.silent_until_s = t_fault + 3.5;
    r.run_until(1.0, |r| r.session.fault().is_some());
    let t_stop = r.t;
    assert!(t_stop - t_fault <= 0.2 + 2.0 * PERIOD_S);
    assert_eq!(r.driver.ends, vec![t_stop]);
    r.run_until(5.0, |r| r.driver.starts.len() == 2);
    let back_s = t_fault + 3.5 + RESUME_READY_S;
    // Ready on 8 cycles in a row, the first one at the end of the silence.
    assert!(r.t >= back_s - PERIOD_S - 1e-9 && r.t < back_s + 2.0 * PERIOD_S, "restarted at {:.3} s", r.t - t_fault);
    let faulted: Vec<_> = r.statuses.iter().filter(|s| s.0 >= t_stop && s.0 < t_fault + 3.5).collect();
    assert!(
        faulted.len() > 100
            && faulted
                .iter()
                .all(|s| s.1 == StatusCode::StoppedStaleState && s.2.starts_with("joint_states is stale: last one ")),
        "{faulted:?}"
    );
    assert_eq!(
        r.logged(LogLevel::Info, "recovered from STOPPED_STALE_STATE: restarting the stream at the current position"),
        1
    );
    assert_eq!(r.logged(LogLevel::Warn, WAIT_MESSAGE), 1);
    let outcome = r.run_to_end(60.0);
    assert!(matches!(outcome, Outcome::Done), "{outcome:?}");
    r.check_starts();
    assert!(r.final_error_m() < 0.0005, "{}", r.final_error_m());
}

#[test]
fn a_refused_point_stops_with_stopped_refused() {
    let mut r = rig(Setup::default());
    r.run_into_path(0.02);
    r.driver.refuse_next = Some((3, 3013));
    let points = r.driver.points;
    assert!(matches!(r.cycle(), Outcome::Continue), "the refusal comes back after the point");
    let stop = stopped(r.cycle());
    assert_eq!(stop.code, StatusCode::StoppedRefused);
    assert_eq!(stop.why, format!("MotoROS refused joint_command point {points}: injected (3) / 3013"));
    assert_eq!(r.driver.ends, vec![r.t]);
    assert_eq!(r.driver.points, points);
}

#[test]
fn a_start_point_off_the_arm_is_refused_3011_and_the_arm_never_moves() {
    // The feedback 1e-3 rad off on joint 1 (e2e_tcp_refused's encoder offset).
    let setup = Setup { noise_rad: 0.0, ..Setup::default() };
    let q0 = q_at(&setup.path[0].position_m);
    let mut offset = JointVector::zeros();
    offset[0] = 1e-3;
    let mut r = rig_with(setup, OffsetArm { plant: DelayedPlant::new(q0, DELAY_S), offset });
    let stop = stopped(r.run_to_end(1.0));
    assert_eq!(stop.code, StatusCode::StoppedRefused);
    assert_eq!(stop.why, REFUSED_3011);
    assert!(
        stop.why.contains("3011")
            && stop.why.contains("Trajectory start position doesn't match current robot position")
    );
    assert_eq!(r.driver.starts.len(), 1);
    assert!(!r.driver.starts[0].accepted);
    assert_eq!(r.driver.points, 0);
    assert!(r.streamed.len() <= 8, "{} points before the stop", r.streamed.len());
    assert_eq!(r.driver.ends, vec![r.t]);
    assert_eq!(r.driver.arm.q_rad(), q0, "the arm moved");
}

#[test]
fn on_fault_wait_a_refused_stream_restarts_once_the_controller_is_ready() {
    let mut r = rig(on_fault(OnFault::Wait, SINGLE_SAMPLE_NOISE_RAD));
    r.run_into_path(0.02);
    r.driver.refuse_next = Some((3, 3013));
    r.run_until(1.0, |r| r.session.fault().is_some());
    assert_eq!(r.statuses.last().unwrap().1, StatusCode::StoppedRefused);
    assert!(
        r.driver.feedback.refused.is_none(),
        "the refusal is cleared: the next stream starts at the current position"
    );
    let t_stop = r.t;
    r.run_until(1.0, |r| r.driver.starts.len() == 2);
    assert!(r.t - t_stop <= RESUME_READY_S + 2.0 * PERIOD_S, "restarted {:.3} s after the stop", r.t - t_stop);
    assert_eq!(r.logged(LogLevel::Info, "recovered from STOPPED_REFUSED"), 1);
    let outcome = r.run_to_end(60.0);
    assert!(matches!(outcome, Outcome::Done), "{outcome:?}");
    r.check_starts();
    assert!(r.final_error_m() < 0.0005, "{}", r.final_error_m());
}

#[test]
fn a_stream_gap_longer_than_max_gap_restarts_the_stream() {
    let mut r = rig(Setup::default());
    r.run_into_path(0.02);
    let t_last = r.t;
    // The loop stalls for 2 s (> stream_max_gap_s 0.5 s, < the driver's 3 s timeout): the
    // driver goes on publishing, the arm comes to rest at the last point. (2 s: a full window
    // of samples at rest for the averaged start; after a stall of 0.6 s the window would still
    // hold the servo lag's tail, within 5e-4 rad of the rest, and the mean be off by ~3e-5 rad.)
    while r.t < t_last + 2.0 {
        r.t += PERIOD_S;
        let t = r.t;
        r.driver.tick(t);
    }
    assert!(matches!(r.cycle(), Outcome::Continue));
    assert_eq!(
        r.logged(
            LogLevel::Warn,
            "no point sent for 0.50 s (> ~stream_max_gap_s): ending the stream and restarting at the current position"
        ),
        1
    );
    assert!(r.driver.starts[0].accepted);
    assert_eq!(r.driver.ends, vec![r.t], "the old stream ended");
    assert_eq!(r.driver.starts.len(), 2, "and a new one started in the same cycle");
    assert_eq!(r.driver.starts[1].time_s, r.t);
    assert!(r.statuses.iter().all(|s| !s.1.is_stop()), "no stop");
    let outcome = r.run_to_end(60.0);
    assert!(matches!(outcome, Outcome::Done), "{outcome:?}");
    r.check_starts();
    assert!(r.final_error_m() < 0.0005, "{}", r.final_error_m());
}

#[test]
fn the_guard_halts_before_a_sphere_and_stops_with_stopped_collision() {
    let scene = Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../test/data/guard_scene.yaml")).unwrap();
    let path = datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../test/data/guard_into_obstacle.txt")).unwrap();
    let guard = Guard::for_scene(&scene, GuardConfig::for_scene(&scene)).unwrap();
    let mut r = rig(Setup {
        path,
        tracker: TrackerConfig { collision_halt_timeout_s: 2.0, ..auto_config() },
        guard: Some(guard),
        ..Setup::default()
    });
    let stop = stopped(r.run_to_end(40.0));
    assert_eq!(stop.code, StatusCode::StoppedCollision);
    assert!(
        stop.why.starts_with("held 2.0 s by the clearance guard (~collision_halt_timeout_s 2 s): ")
            && stop.why.contains("obstacles[0]"),
        "{}",
        stop.why
    );
    assert_eq!(r.driver.ends, vec![r.t]);
    let slowed: Vec<_> = r.statuses.iter().filter(|s| s.1 == StatusCode::DecelerateForCollision).collect();
    let halted: Vec<_> = r.statuses.iter().filter(|s| s.1 == StatusCode::HaltForCollision).collect();
    assert!(!slowed.is_empty() && slowed.iter().all(|s| s.2.starts_with("DECELERATE_FOR_COLLISION: ")), "{slowed:?}");
    assert!(!halted.is_empty() && halted.iter().all(|s| s.2.starts_with("HALT_FOR_COLLISION: halted")), "{halted:?}");
    // The halt is logged when it begins, not every cycle.
    let warned = r.logged(LogLevel::Warn, "HALT_FOR_COLLISION: halted");
    assert!(warned >= 1 && warned < halted.len(), "{warned} warnings for {} halted cycles", halted.len());
    assert_eq!(r.logged(LogLevel::Error, &format!("stopping the arm: {}", stop.why)), 1);
}

#[test]
fn live_obstacles_go_to_the_guard_and_an_invalid_set_is_refused() {
    let guard = Guard::without_scene("base", GuardConfig::default()).unwrap();
    let mut r = rig(Setup { guard: Some(guard), ..Setup::default() });
    r.run_into_path(0.01);
    let far = Sphere { center_m: Vector3::new(-0.3, -0.3, 0.3), radius_m: 0.02 };
    r.driver.live =
        Some(LiveUpdate { spheres: vec![LiveSphere::fixed("test".into(), 1, far)], shapes: vec![], hold: None });
    assert!(matches!(r.cycle(), Outcome::Continue));
    assert_eq!(r.logged(LogLevel::Info, "clearance guard: 1 live sphere(s) from `obstacles`"), 1);
    assert_eq!(r.session.tracker_mut().guard_mut().unwrap().live().len(), 1);
    let bad = Sphere { center_m: Vector3::new(0.3, 0.3, 0.3), radius_m: -1.0 };
    r.driver.live =
        Some(LiveUpdate { spheres: vec![LiveSphere::fixed("test".into(), 2, bad)], shapes: vec![], hold: None });
    assert!(matches!(r.cycle(), Outcome::Continue));
    assert_eq!(r.logged(LogLevel::Error, "obstacles: live[0] (ns \"test\", id 2): "), 1);
    assert_eq!(r.logged(LogLevel::Error, "holding the arm until a usable message"), 1);
    assert_eq!(r.session.tracker_mut().guard_mut().unwrap().live()[0].id, 1);
    // Held: the arm does not move, `~status` says why, every cycle.
    let mut held_tool = None;
    for k in 0..40 {
        assert!(matches!(r.cycle(), Outcome::Continue));
        let (_, code, message) = r.statuses.last().unwrap();
        assert_eq!(*code, StatusCode::HaltForCollision, "{message}");
        assert!(message.contains("the obstacles input cannot be used safely"), "{message}");
        if k == 20 {
            held_tool = Some(r.tool_m()); // after the plant's delay
        }
    }
    assert!((r.tool_m() - held_tool.unwrap()).norm() < 1e-6, "the arm moved while held");
    // A usable set lifts the hold; a hold from the subscriber (an unresolvable frame) holds again.
    r.driver.live =
        Some(LiveUpdate { spheres: vec![LiveSphere::fixed("test".into(), 1, far)], shapes: vec![], hold: None });
    assert!(matches!(r.cycle(), Outcome::Continue));
    assert_eq!(r.logged(LogLevel::Info, "obstacles: usable again, the hold is lifted"), 1);
    r.driver.live = Some(LiveUpdate {
        spheres: vec![],
        shapes: vec![],
        hold: Some("markers[0] (ns \"w\", id 1): header.frame_id is `world`".into()),
    });
    assert!(matches!(r.cycle(), Outcome::Continue));
    assert_eq!(
        r.logged(LogLevel::Error, "obstacles: holding the arm until a usable message: markers[0] (ns \"w\", id 1)"),
        1
    );
    r.driver.live = Some(LiveUpdate { spheres: vec![], shapes: vec![], hold: None });
    assert!(matches!(r.cycle(), Outcome::Continue));
    let outcome = r.run_to_end(40.0);
    assert!(matches!(outcome, Outcome::Done), "{outcome:?}");
}

#[test]
fn shutdown_stops_the_arm_first() {
    let mut r = rig(Setup::default());
    r.run_into_path(0.02);
    let stop = r.session.shutdown(&mut r.driver);
    assert_eq!((stop.code, stop.why.as_str()), (StatusCode::StoppedShutdown, SHUTDOWN_MESSAGE));
    assert_eq!(r.driver.ends, vec![r.t]);
    assert!(!r.driver.is_streaming());
    assert_eq!(r.logged(LogLevel::Error, "stopping the arm: shutdown requested (SIGINT/SIGTERM)"), 1);
    assert_eq!(r.logged(LogLevel::Info, "loop compute per cycle: "), 1);
}

#[test]
fn a_shutdown_the_drivers_death_brought_is_a_fault_and_stops_the_arm_first() {
    let mut r = rig(Setup::default());
    r.run_into_path(0.02);
    let why = "the driver died before the shutdown: /d (http://127.0.0.1:1/)".to_string();
    let stop = r.session.shutdown_for(&mut r.driver, StatusCode::StoppedFault, why.clone());
    assert_eq!((stop.code, stop.why.as_str()), (StatusCode::StoppedFault, why.as_str()));
    assert_eq!(stop.status().code, StatusCode::StoppedFault);
    assert_eq!(r.driver.ends, vec![r.t]);
    assert!(!r.driver.is_streaming());
    assert_eq!(r.logged(LogLevel::Error, &format!("stopping the arm: {why}")), 1);
    assert_eq!(r.logged(LogLevel::Info, "loop compute per cycle: "), 1);
}

#[test]
fn a_streaming_cycle_does_not_allocate() {
    let scene = Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap();
    let guard = Guard::for_scene(&scene, GuardConfig::for_scene(&scene)).unwrap();
    let damp = motomini_dik::dik::law::tracker::Avoidance::damp();
    let halt = motomini_dik::dik::law::tracker::Avoidance::Halt;
    for (guard, avoidance) in [(None, halt), (Some(guard.clone()), halt), (Some(guard), damp)] {
        let with_guard = format!("{} {avoidance:?}", guard.is_some());
        let tracker = TrackerConfig { avoidance, ..Setup::default().tracker };
        let mut r = rig(Setup { guard, tracker, ..Setup::default() });
        r.run_into_path(0.01);
        r.driver.keep_log = false;
        r.driver.print_log = false;
        // The counter works.
        let before = allocations();
        let probe = std::hint::black_box(vec![1u8; 16]);
        assert!(allocations() > before, "counting allocator not active");
        drop(probe);
        let before = allocations();
        let mut t = r.t;
        let mut streamed = 0;
        for _ in 0..200 {
            t += PERIOD_S;
            r.driver.tick(t);
            if let SessionStep::Continue(d) = r.session.cycle(t, &mut r.driver) {
                streamed += usize::from(d.cycle.is_some() && d.measured.is_some() && d.status.is_some());
            }
        }
        let n = allocations() - before;
        assert_eq!(streamed, 200, "guard {with_guard}: every cycle streamed");
        assert_eq!(n, 0, "guard {with_guard}: {n} allocations in 200 streaming cycles");
    }
}

#[test]
fn tracking_error_and_the_bag_figure_agree_from_the_same_stamps() {
    // A run whose reference clock pauses (stale state, ~on_fault: wait, then a restart): the
    // node's reference time is not the stamp less one origin any more.
    let mut r = rig(on_fault(OnFault::Wait, NOISE_RAD));
    r.run_into_path(0.02);
    let t_fault = r.t;
    r.driver.silent_until_s = t_fault + 1.0;
    let outcome = r.run_to_end(60.0);
    assert!(matches!(outcome, Outcome::Done), "{outcome:?}");
    let reference = r.session.tracker().reference().clone();
    let planned = Trajectory::new(
        reference.samples().iter().map(|s| s.time_s).collect(),
        reference.samples().iter().map(|s| s.position_m).collect(),
    )
    .unwrap();
    // What a bag of the run holds: the joint states' tool positions by stamp, and each
    // tracking_error's stamp, reference_time_s (-1: none) and position_norm_m.
    // (One measurement a joint state: a repeated stamp adds nothing, as in bag.rs.)
    let mut ms = r.measured.clone();
    ms.dedup_by(|b, a| b.stamp_s <= a.stamp_s);
    let ms = &ms;
    let actual =
        Trajectory::new(ms.iter().map(|m| m.stamp_s).collect(), ms.iter().map(|m| m.actual_position_m).collect())
            .unwrap();
    let clock: Vec<(f64, f64)> = ms.iter().map(|m| (m.stamp_s, m.reference_time_s.unwrap_or(-1.0))).collect();
    let reported: Vec<f64> = ms.iter().map(|m| m.error.fixed_rows::<3>(0).norm()).collect();
    let recomputed = error_series_on_clock(&planned, &actual, &clock);
    let worst_diff = recomputed.iter().zip(&reported).map(|((_, _, e), n)| (e - n).abs()).fold(0.0, f64::max);
    let max_node = reported
        .iter()
        .zip(ms)
        .filter(|(_, m)| m.reference_time_s.is_some_and(|t| t <= reference.duration_s()))
        .map(|(e, _)| *e)
        .fold(0.0, f64::max);
    let m = TrackingMetrics::compute_on_clock(&planned, &actual, &clock, CONVERGENCE_THRESHOLD_M);
    // The old figure: one origin (the first clock entry) for the whole run.
    let origin = ms.iter().find_map(|m| m.reference_time_s.map(|t| m.stamp_s - t)).unwrap();
    let shifted =
        Trajectory::new(actual.times_s().iter().map(|t| t - origin).collect(), actual.positions_m().to_vec()).unwrap();
    let old = error_series(&planned, &shifted)
        .iter()
        .filter(|(t, _)| *t <= reference.duration_s())
        .map(|(_, e)| *e)
        .fold(0.0, f64::max);
    println!(
        "{} measurements: node max {:.4} mm, bag figure on the node's clock {:.4} mm (largest per-sample difference {:.2e} m); one origin for the run: {:.4} mm",
        ms.len(),
        max_node * 1e3,
        m.max_error_in_motion_m * 1e3,
        worst_diff,
        old * 1e3
    );
    assert!(worst_diff < 1e-9, "{worst_diff}");
    assert!((m.max_error_in_motion_m - max_node).abs() < 1e-4, "{} vs {max_node}", m.max_error_in_motion_m);
    assert!(old > m.max_error_in_motion_m + 1e-3, "the single-origin figure differs after the pause: {old}");
}

#[test]
fn a_stall_of_the_node_itself_is_not_stale_state() {
    let mut r = rig(Setup::default());
    r.run_into_path(0.02);
    // The node's threads get no CPU for 0.3 s (two CPU hogs): no cycle, no joint state read;
    // the controller goes on. The loop wakes before its subscriber has read the backlog: the
    // last joint state is 0.3 s old, but the loop has missed no controller cycle of its own.
    r.t += 0.3;
    let t = r.t;
    if let SessionStep::Stopped(stop) = r.session.cycle(t, &mut r.driver) {
        panic!("a stall of the node stopped the arm: {}", stop.why);
    }
    let outcome = r.run_to_end(40.0);
    assert!(matches!(outcome, Outcome::Done), "{outcome:?}");
    assert!(r.statuses.iter().all(|s| s.1 != StatusCode::StoppedStaleState));
    assert!(r.final_error_m() < 0.0005, "{}", r.final_error_m());
}
