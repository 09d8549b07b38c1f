//! The trajectory node's two `joint_path_command` modes (`dik::modes::trajectory_mode`: one trajectory
//! computed ahead; `dik::modes::position_mode`: one awaited move a data-file point) against a
//! simulated driver (`motomini_dik::sim`'s delayed plant behind `dik::modes::path_mode::PathIo`): the goal and
//! DONE, every stop rule with its code and whether `stop_motion` was called (stale state, an
//! alarm, a refusal, a timeout, a signal, the launch's death through `os::launch_watch`, a
//! live sphere on the rest of the plan, a collision before anything is sent, an unreachable
//! point), and the DONE hold.

mod common;

use std::fmt;

use common::*;
use motomini_dik::arm::feasibility::ArmSetup;
use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::controller::PATH_START_TOLERANCE_RAD;
use motomini_dik::datafile::PathPoint;
use motomini_dik::dik::guard::{Guard, GuardConfig, LiveSphere, LiveUpdate, ObstacleMotion};
use motomini_dik::dik::modes::path_mode::{
    hold_done, JointPoint, LiveCheck, PathDone, PathIo, PathStop, SendError, Sent,
};
use motomini_dik::dik::modes::position_mode::{PositionRun, DEFAULT_POSITION_TOLERANCE_RAD};
use motomini_dik::dik::modes::session::{LogLevel, StatusReport, SHUTDOWN_MESSAGE};
use motomini_dik::dik::modes::supervisor::{DriverFeedback, RECENT_LEN};
use motomini_dik::dik::modes::trajectory_mode::TrajectoryRun;
use motomini_dik::dik::{Measured, StatusCode, TrackerConfig};
use motomini_dik::kinematics::{tool_down_rotation, Chain, JointVector};
use motomini_dik::os::launch_watch::{LaunchWatch, MASTER_MISSES};
use motomini_dik::reference::Reference;
use motomini_dik::sim::{DelayedPlant, SimDriver};
use nalgebra::{Matrix3, Vector3};

const PERIOD_S: f64 = 0.025;
/// The controller's delay from a trajectory's acceptance to its execution (s).
const DELAY_S: f64 = 0.05;
/// Joint states and robot_status every 10 ms (the driver's rate).
const STATE_PERIOD_S: f64 = 0.01;
const STALE_S: f64 = 0.2;

/// Something the simulated world does at a time.
enum Event {
    /// joint_states and robot_status stop coming (stale).
    Silence,
    Alarm(i32),
    Signal,
    /// roslaunch killed: the node re-parented to init.
    ParentDies,
    /// The master stops answering the watch's polls.
    MasterGone,
    Live(LiveUpdate),
}

/// The driver of the path modes, simulated: a trajectory goes to the delayed plant (linear
/// between its points, `DELAY_S` late), `robot_status` says in motion until its end, the
/// state is published every 10 ms as the clock advances in `sleep_s`.
struct PathSim {
    driver: SimDriver<DelayedPlant>,
    t: f64,
    next_state_s: f64,
    motion_end_s: f64,
    /// The arm ignores what it is sent (a stuck axis: the timeout rules).
    stuck: bool,
    refuse_next: Option<i8>,
    sent: Vec<(f64, Vec<JointPoint>)>,
    stop_motions: Vec<f64>,
    events: Vec<(f64, Event)>,
    signalled: bool,
    parent_pid: u32,
    master_up: bool,
    watch: LaunchWatch,
    live: Option<LiveUpdate>,
    /// What the I/O names as the cause of a shutdown (the node: the driver found dead).
    shutdown_cause: Option<(StatusCode, String)>,
    statuses: Vec<(f64, StatusCode, String)>,
    measured: Vec<Measured>,
    poses: usize,
    log: Vec<(LogLevel, String)>,
}

impl PathSim {
    fn new(q0: JointVector) -> PathSim {
        let mut driver = SimDriver::new(DelayedPlant::new(q0, DELAY_S));
        for k in 0..RECENT_LEN {
            driver.tick(-((RECENT_LEN - k) as f64) * STATE_PERIOD_S);
        }
        PathSim {
            driver,
            t: 0.0,
            next_state_s: 0.0,
            motion_end_s: f64::NEG_INFINITY,
            stuck: false,
            refuse_next: None,
            sent: Vec::new(),
            stop_motions: Vec::new(),
            events: Vec::new(),
            signalled: false,
            parent_pid: 4242,
            master_up: true,
            watch: LaunchWatch::new(4242),
            live: None,
            shutdown_cause: None,
            statuses: Vec::new(),
            measured: Vec::new(),
            poses: 0,
            log: Vec::new(),
        }
    }

    fn at(mut self, t_s: f64, event: Event) -> PathSim {
        self.events.push((t_s, event));
        self
    }

    fn apply_events(&mut self) {
        let t = self.t;
        let due: Vec<Event> = {
            let (due, later): (Vec<_>, Vec<_>) = self.events.drain(..).partition(|(at, _)| *at <= t);
            self.events = later;
            due.into_iter().map(|(_, e)| e).collect()
        };
        for e in due {
            match e {
                Event::Silence => self.driver.silent_until_s = f64::INFINITY,
                Event::Alarm(code) => {
                    self.driver.inject_alarm(code);
                    self.motion_end_s = t;
                }
                Event::Signal => self.signalled = true,
                Event::ParentDies => self.parent_pid = 1,
                Event::MasterGone => self.master_up = false,
                Event::Live(update) => self.live = Some(update),
            }
        }
    }

    fn tool_m(&self, chain: &Chain) -> Vector3<f64> {
        chain.forward(&self.driver.arm.q_rad()).translation.vector
    }

    fn last_status(&self) -> (StatusCode, &str) {
        let (_, code, message) = self.statuses.last().expect("a status");
        (*code, message)
    }

    fn logged(&self, level: LogLevel, text: &str) -> usize {
        self.log.iter().filter(|(l, m)| *l == level && m.contains(text)).count()
    }
}

impl PathIo for PathSim {
    fn send_path(&mut self, points: &[JointPoint]) -> Result<(), SendError> {
        self.sent.push((self.t, points.to_vec()));
        if let Some(code) = self.refuse_next.take() {
            return Err(SendError::Refused { code });
        }
        if !self.driver.ready() {
            return Err(SendError::Refused { code: -1 });
        }
        if !self.stuck {
            for p in points {
                self.driver.arm.command(self.t, p.time_s, &p.q_rad);
            }
            self.motion_end_s = self.t + DELAY_S + points.last().map_or(0.0, |p| p.time_s);
        }
        Ok(())
    }

    fn stop_motion(&mut self) {
        self.stop_motions.push(self.t);
        self.driver.arm.stop(self.t);
        self.motion_end_s = self.t;
    }

    fn feedback<R>(&mut self, f: impl FnOnce(&DriverFeedback) -> R) -> R {
        f(&self.driver.feedback)
    }

    fn now_s(&mut self) -> f64 {
        self.t
    }

    fn sleep_s(&mut self, s: f64) {
        let end = self.t + s;
        while self.next_state_s <= end {
            self.t = self.next_state_s;
            self.apply_events();
            self.driver.status.in_motion = self.t < self.motion_end_s;
            self.driver.tick(self.t);
            self.next_state_s += STATE_PERIOD_S;
        }
        self.t = end;
        self.apply_events();
    }

    fn shutdown_cause(&mut self) -> Option<(StatusCode, String)> {
        self.shutdown_cause.clone()
    }

    fn shutdown_requested(&mut self) -> bool {
        // The node's watch thread, polled here: the parent every call, the master as well.
        let lost = self.watch.observe(self.parent_pid, Some(self.master_up));
        if let Some(lost) = &lost {
            self.log.push((LogLevel::Error, format!("{lost}: stopping the arm (as on SIGINT/SIGTERM)")));
            self.signalled = true;
        }
        self.signalled
    }

    fn take_live(&mut self) -> Option<LiveUpdate> {
        self.live.take()
    }

    fn log(&mut self, level: LogLevel, message: fmt::Arguments<'_>) {
        if std::env::var("DIK_TRACE").is_ok() {
            println!("[{level:?}] t {:.3}: {message}", self.t);
        }
        self.log.push((level, message.to_string()));
    }

    fn status(&mut self, report: &StatusReport<'_>) {
        self.statuses.push((self.t, report.code, report.message.to_string()));
    }

    fn measured(&mut self, m: &Measured, _actual_rotation: &Matrix3<f64>) {
        self.measured.push(*m);
    }

    fn poses(&mut self, _: f64, _: (&Vector3<f64>, &Matrix3<f64>), _: (&Vector3<f64>, &Matrix3<f64>)) {
        self.poses += 1;
    }
}

struct World {
    chain: Chain,
    reference: Reference,
    path: Vec<PathPoint>,
    limiter: JointLimiter,
    tracker: TrackerConfig,
    rd: Matrix3<f64>,
}

fn world(path: Vec<PathPoint>) -> World {
    let chain = Chain::motomini().unwrap();
    let reference = Reference::from_path(&path, PERIOD_S).unwrap();
    let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
    World {
        chain,
        reference,
        path,
        limiter,
        tracker: TrackerConfig { goal_timeout_s: 3.0, ..auto_config() },
        rd: *tool_down_rotation().matrix(),
    }
}

/// A short path (2.4 s) from the paper's start.
fn short_path() -> Vec<PathPoint> {
    paper_like_path().into_iter().take(24).collect()
}

fn no_spheres() -> LiveCheck {
    let config = GuardConfig::default();
    let window_s = config.command_window_s(auto_config().latency.assumed_s(), PERIOD_S);
    LiveCheck::new(Guard::without_scene("base", config).unwrap(), window_s)
}

fn sphere_update(center_m: Vector3<f64>, radius_m: f64) -> LiveUpdate {
    LiveUpdate {
        spheres: vec![LiveSphere::fixed("test".into(), 1, Sphere { center_m, radius_m })],
        shapes: vec![],
        hold: None,
    }
}

/// The tool's position at the reference sample `fraction` of the way along.
fn along(w: &World, fraction: f64) -> Vector3<f64> {
    let samples = w.reference.samples();
    samples[((samples.len() - 1) as f64 * fraction) as usize].position_m
}

impl World {
    fn trajectory(&self) -> TrajectoryRun<'_> {
        TrajectoryRun {
            arm: ArmSetup::new(&self.chain, &self.rd, &self.limiter),
            reference: &self.reference,
            tracker: &self.tracker,
            period_s: PERIOD_S,
            stale_state_s: STALE_S,
            arrival_tolerance_m: 0.0005,
        }
    }

    fn position(&self) -> PositionRun<'_> {
        PositionRun {
            chain: &self.chain,
            points: &self.path,
            rotation_desired: &self.rd,
            per_point_orientation: false,
            velocity_limits_rad_s: self.chain.velocity_limits_rad_s() * 0.9,
            accel_limits_rad_s2: *self.limiter.accel_limits_rad_s2(),
            start_tolerance_rad: PATH_START_TOLERANCE_RAD,
            tolerance_rad: DEFAULT_POSITION_TOLERANCE_RAD,
            timeout_s: 2.0,
            stale_state_s: STALE_S,
        }
    }

    fn sim(&self) -> PathSim {
        PathSim::new(q_at(&self.path[0].position_m))
    }
}

// ---------------------------------------------------------------- trajectory mode

#[test]
fn trajectory_mode_reaches_the_goal_and_reports_done() {
    let w = world(short_path());
    let mut io = w.sim();
    let done = w.trajectory().run(&mut io, no_spheres()).unwrap();
    let PathDone::Trajectory { onset_after_s, done_after_s, planned_s, final_error_m } = done else {
        panic!("{done:?}")
    };
    assert_eq!(io.sent.len(), 1, "one joint_path_command");
    assert!(io.stop_motions.is_empty());
    assert!(final_error_m < w.tracker.goal_tolerance.0, "{final_error_m}");
    assert!((w.reference.goal_m() - io.tool_m(&w.chain)).norm() < w.tracker.goal_tolerance.0);
    // The onset is the plant's delay after the acceptance, the goal after the planned end.
    let onset = onset_after_s.expect("an onset");
    assert!(onset > 0.0 && onset < DELAY_S + 0.2, "onset {onset}");
    assert!(done_after_s > planned_s && done_after_s < planned_s + 1.0, "{done_after_s} vs {planned_s}");
    assert_eq!(io.last_status(), (StatusCode::Done, "goal reached (trajectory mode)"));
    assert!(io.statuses.iter().any(|(_, c, _)| *c == StatusCode::Waiting), "WAITING before the onset");
    // The arm against the reference on its clock: within millimetres while it moves.
    let worst = io.measured.iter().map(|m| m.error.fixed_rows::<3>(0).norm()).fold(0.0, f64::max);
    assert!(worst < 0.005, "worst tracking error {worst} m");
    assert!(io.measured.iter().any(|m| m.reference_time_s.is_some()));
}

#[test]
fn trajectory_mode_stops_the_motion_on_stale_state() {
    let w = world(short_path());
    let mut io = w.sim().at(1.0, Event::Silence);
    let stop = w.trajectory().run(&mut io, no_spheres()).unwrap_err();
    assert!(matches!(&stop, PathStop::Feedback { code: StatusCode::StoppedStaleState, .. }), "{stop:?}");
    assert_eq!(io.stop_motions.len(), 1);
    let t = io.stop_motions[0];
    // The last state came at 0.99 s: stale STALE_S after it, seen within a poll.
    assert!(t > 1.0 - STATE_PERIOD_S + STALE_S && t < 1.0 + STALE_S + 0.01, "stop_motion at {t}");
    assert_eq!(io.last_status().0, StatusCode::StoppedStaleState);
    assert!(io.logged(LogLevel::Error, "stopping the arm: ") == 1);
}

#[test]
fn trajectory_mode_stops_on_an_alarm() {
    let w = world(short_path());
    let mut io = w.sim().at(0.8, Event::Alarm(4321));
    let stop = w.trajectory().run(&mut io, no_spheres()).unwrap_err();
    assert_eq!(stop.code(), StatusCode::StoppedRobotError, "{stop}");
    assert!(stop.to_string().contains("4321"), "{stop}");
    assert_eq!(io.stop_motions.len(), 1);
    assert!(io.stop_motions[0] < 0.8 + 0.02);
}

#[test]
fn a_refused_trajectory_stops_before_any_motion() {
    let w = world(short_path());
    let mut io = w.sim();
    io.refuse_next = Some(-3);
    let q0 = io.driver.arm.q_rad();
    let stop = w.trajectory().run(&mut io, no_spheres()).unwrap_err();
    let points = io.sent[0].1.len();
    assert_eq!(stop, PathStop::Refused { sent: Sent::Trajectory { points }, code: -3 });
    assert_eq!(stop.code(), StatusCode::StoppedRefused);
    assert_eq!(io.last_status().1, format!("joint_path_command refused the trajectory of {points} points (code -3)"));
    assert!(io.stop_motions.is_empty(), "nothing was moving");
    assert_eq!(io.driver.arm.q_rad(), q0);
}

#[test]
fn trajectory_mode_times_out_when_the_arm_does_not_follow() {
    let w = world(short_path());
    let mut io = w.sim();
    io.stuck = true;
    let stop = w.trajectory().run(&mut io, no_spheres()).unwrap_err();
    let PathStop::GoalTimeout { after_s, planned_s, goal_timeout_s } = stop else { panic!("{stop:?}") };
    assert_eq!(goal_timeout_s, 3.0);
    assert!(after_s > planned_s + goal_timeout_s && after_s < planned_s + goal_timeout_s + 0.05, "{after_s}");
    assert_eq!(io.stop_motions.len(), 1);
    assert_eq!(io.last_status().0, StatusCode::StoppedFault);
}

/// A signal, the parent's death and the master's loss: the same path (stop_motion, then
/// STOPPED_SHUTDOWN with the shutdown message), in the motion.
fn stops_like_ctrl_c(event: fn() -> Event, position: bool) {
    let w = world(short_path());
    let mut io = w.sim().at(1.0, event());
    let stop =
        if position { w.position().run(&mut io, no_spheres()) } else { w.trajectory().run(&mut io, no_spheres()) }
            .unwrap_err();
    assert_eq!(stop, PathStop::Shutdown);
    assert_eq!(io.stop_motions.len(), 1, "stop_motion once");
    let t = io.stop_motions[0];
    let misses = if matches!(event(), Event::MasterGone) { MASTER_MISSES as f64 * 0.005 } else { 0.0 };
    assert!(t >= 1.0 && t < 1.0 + misses + 0.02, "stop_motion at {t}");
    assert_eq!(io.last_status(), (StatusCode::StoppedShutdown, SHUTDOWN_MESSAGE));
    // The arm stops where it was (the path's end is farther).
    let q = io.driver.arm.q_rad();
    io.sleep_s(1.0);
    assert_eq!(io.driver.arm.q_rad(), q, "the arm moved after stop_motion");
    assert!((w.reference.goal_m() - io.tool_m(&w.chain)).norm() > 0.01);
}

#[test]
fn a_shutdown_the_driver_s_death_brought_stops_the_motion_as_that_fault_in_both_modes() {
    for position in [false, true] {
        let w = world(short_path());
        let mut io = w.sim().at(1.0, Event::Signal);
        let why = "the driver died before the shutdown: `/d` (http://127.0.0.1:1/)".to_string();
        io.shutdown_cause = Some((StatusCode::StoppedFault, why.clone()));
        let stop =
            if position { w.position().run(&mut io, no_spheres()) } else { w.trajectory().run(&mut io, no_spheres()) }
                .unwrap_err();
        assert_eq!(stop, PathStop::Feedback { code: StatusCode::StoppedFault, why: why.clone() });
        assert_eq!(io.stop_motions.len(), 1, "stop_motion once");
        assert_eq!(io.last_status(), (StatusCode::StoppedFault, why.as_str()));
    }
}

#[test]
fn trajectory_mode_stops_the_motion_on_a_signal() {
    stops_like_ctrl_c(|| Event::Signal, false);
}

#[test]
fn trajectory_mode_stops_the_motion_when_the_launch_dies() {
    stops_like_ctrl_c(|| Event::ParentDies, false);
    stops_like_ctrl_c(|| Event::MasterGone, false);
}

#[test]
fn a_live_sphere_on_the_rest_of_the_trajectory_stops_it() {
    let w = world(short_path());
    // A sphere on the tool's path three quarters along, dropped at 0.5 s.
    let mut io = w.sim().at(0.5, Event::Live(sphere_update(along(&w, 0.75), 0.01)));
    let stop = w.trajectory().run(&mut io, no_spheres()).unwrap_err();
    let PathStop::Collision(why) = &stop else { panic!("{stop:?}") };
    assert!(why.starts_with("trajectory mode: a live sphere blocks the motion still to run: "), "{why}");
    assert_eq!(io.stop_motions.len(), 1);
    assert!(io.stop_motions[0] >= 0.5 && io.stop_motions[0] < 0.55);
    assert_eq!(io.last_status().0, StatusCode::StoppedCollision);
    // A sphere away from the rest of the plan changes nothing.
    let mut io = w.sim().at(0.5, Event::Live(sphere_update(Vector3::new(-0.3, -0.3, 0.3), 0.02)));
    assert!(w.trajectory().run(&mut io, no_spheres()).is_ok());
}

/// A 20 mm sphere moving at `v_m_s` from `from_m`, its pose sent every 25 ms from `t0_s` until
/// `t1_s`: stamped with its velocity (as the node's live set estimates it from successive
/// stamped markers) when `stamped`, else unstamped (a sphere judged where it is).
fn moving_sphere(
    mut io: PathSim,
    from_m: Vector3<f64>,
    v_m_s: Vector3<f64>,
    (t0_s, t1_s): (f64, f64),
    stamped: bool,
) -> PathSim {
    for k in 0..=((t1_s - t0_s) / 0.025).round() as usize {
        let t = t0_s + k as f64 * 0.025;
        let sphere = Sphere { center_m: from_m + v_m_s * (t - t0_s), radius_m: 0.02 };
        let live = match stamped {
            true => LiveSphere {
                motion: ObstacleMotion { stamp_s: t, velocity_m_s: v_m_s },
                ..LiveSphere::fixed("test".into(), 1, sphere)
            },
            false => LiveSphere::fixed("test".into(), 1, sphere),
        };
        io = io.at(t, Event::Live(LiveUpdate { spheres: vec![live], shapes: vec![], hold: None }));
    }
    io
}

/// When the run stopped (s) with its reason.
fn stopped_at(w: &World, io: &mut PathSim) -> (f64, String) {
    let stop = w.trajectory().run(io, no_spheres()).unwrap_err();
    let PathStop::Collision(why) = stop else { panic!("{stop:?}") };
    assert_eq!(io.stop_motions.len(), 1, "{why}");
    (io.stop_motions[0], why)
}

#[test]
fn a_sphere_moving_onto_the_rest_of_the_trajectory_stops_it_a_window_earlier_than_where_it_is() {
    let w = world(short_path());
    // Down onto the tool's path near its end at 0.1 m/s, from 0.15 m above it.
    let target = along(&w, 0.9);
    let (from, v) = (target + Vector3::new(0.0, 0.0, 0.15), Vector3::new(0.0, 0.0, -0.1));
    let (t_moving, why) = stopped_at(&w, &mut moving_sphere(w.sim(), from, v, (0.2, 2.0), true));
    assert!(why.starts_with("trajectory mode: a live sphere blocks the motion still to run: "), "{why}");
    assert!(why.contains("(moving at 0.100 m/s: judged where it can be over the next "), "{why}");
    let (t_still, _) = stopped_at(&w, &mut moving_sphere(w.sim(), from, v, (0.2, 2.0), false));
    // Judged over the window (delay assumed, period, settling) at its velocity, it stops the
    // motion the window's travel earlier than judged where its last pose put it.
    let window_s = GuardConfig::default().command_window_s(auto_config().latency.assumed_s(), PERIOD_S);
    assert!(
        t_still - t_moving > 0.8 * window_s,
        "stopped at {t_moving:.3} s with its velocity, {t_still:.3} s without (window {window_s:.3} s)"
    );
    // Moving away from the path, it never stops the run.
    let mut io = moving_sphere(w.sim(), from, -v, (0.2, 3.0), true);
    assert!(w.trajectory().run(&mut io, no_spheres()).is_ok());
}

#[test]
fn a_moving_sphere_no_longer_updated_stops_the_trajectory_as_one_of_unknown_motion() {
    let w = world(short_path());
    // Moving away from the path (which does not stop it), then its poses stop: after
    // ~obstacle_timeout_s it may be anywhere within ~max_obstacle_speed_m_s times its age.
    let from = along(&w, 0.9) + Vector3::new(0.0, 0.0, 0.15);
    let mut io = moving_sphere(w.sim(), from, Vector3::new(0.0, 0.0, 0.1), (0.2, 0.5), true);
    let (t, why) = stopped_at(&w, &mut io);
    assert!(why.contains("its motion is unknown"), "{why}");
    let timeout_s = GuardConfig::default().obstacle_timeout_s;
    assert!(t > 0.5 + timeout_s && t < 0.5 + timeout_s + 0.2, "stopped at {t:.3} s");
}

#[test]
fn a_trajectory_into_a_known_sphere_is_not_sent() {
    let w = world(short_path());
    let mut io = w.sim();
    io.live = Some(sphere_update(along(&w, 0.5), 0.01));
    let stop = w.trajectory().run(&mut io, no_spheres()).unwrap_err();
    let PathStop::Collision(why) = &stop else { panic!("{stop:?}") };
    assert!(why.contains("nothing sent"), "{why}");
    assert!(io.sent.is_empty() && io.stop_motions.is_empty());
}

// ---------------------------------------------------------------- position mode

#[test]
fn position_mode_awaits_every_point_and_reports_done() {
    let path: Vec<PathPoint> = short_path().into_iter().step_by(4).collect();
    let w = world(path);
    let mut io = w.sim();
    let done = w.position().run(&mut io, no_spheres()).unwrap();
    let PathDone::Position { points, total_s, planned_s } = done else { panic!("{done:?}") };
    assert_eq!(points, w.path.len());
    // The first point is where the arm is: not sent; every other one once, from the last.
    assert_eq!(io.sent.len(), w.path.len() - 1);
    for k in 1..io.sent.len() {
        assert_eq!(io.sent[k].1[0].q_rad, io.sent[k - 1].1[1].q_rad, "move {k} starts at the last point sent");
        assert_eq!(io.sent[k].1[1].qdot_rad_s, JointVector::zeros());
    }
    assert!(total_s >= planned_s, "{total_s} vs {planned_s}");
    assert!((w.path.last().unwrap().position_m - io.tool_m(&w.chain)).norm() < 1e-4);
    assert_eq!(io.last_status(), (StatusCode::Done, "goal reached (position mode)"));
    assert!(io.stop_motions.is_empty() && io.poses > 0);
}

#[test]
fn position_mode_stops_on_stale_state_and_on_a_signal_or_the_launchs_death() {
    let w = world(short_path());
    let mut io = w.sim().at(0.7, Event::Silence);
    let stop = w.position().run(&mut io, no_spheres()).unwrap_err();
    assert_eq!(stop.code(), StatusCode::StoppedStaleState);
    assert_eq!(io.stop_motions.len(), 1);
    stops_like_ctrl_c(|| Event::Signal, true);
    stops_like_ctrl_c(|| Event::ParentDies, true);
    stops_like_ctrl_c(|| Event::MasterGone, true);
}

#[test]
fn position_mode_times_out_on_a_point_not_reached() {
    let w = world(short_path());
    let mut io = w.sim();
    io.stuck = true;
    let stop = w.position().run(&mut io, no_spheres()).unwrap_err();
    let PathStop::PointTimeout { point, limit_s } = stop else { panic!("{stop:?}") };
    assert_eq!(point, 1, "the first move (point 0 is where the arm is)");
    assert!(limit_s > 2.0);
    assert_eq!(io.stop_motions.len(), 1);
    assert!(io.stop_motions[0] > limit_s && io.stop_motions[0] < limit_s + 0.05);
}

#[test]
fn position_mode_stops_on_a_refused_move_and_an_unreachable_point() {
    let w = world(short_path());
    let mut io = w.sim();
    io.refuse_next = Some(-2);
    let stop = w.position().run(&mut io, no_spheres()).unwrap_err();
    assert_eq!(stop, PathStop::Refused { sent: Sent::Point(1), code: -2 });
    assert_eq!(io.last_status(), (StatusCode::StoppedFault, "joint_path_command refused point 1 (code -2)"));
    let mut path = short_path();
    path[3].position_m = Vector3::new(2.0, 0.0, 0.0);
    let w = world(path);
    let mut io = w.sim();
    let stop = w.position().run(&mut io, no_spheres()).unwrap_err();
    assert!(matches!(stop, PathStop::IkFailed { point: 3, .. }), "{stop:?}");
    assert!(stop.to_string().starts_with("path point 3 (2.0000, 0.0000, 0.0000): IK failed: "), "{stop}");
    assert_eq!(io.sent.len(), 2, "points 1 and 2 ran");
}

#[test]
fn position_mode_does_not_send_a_move_into_a_sphere_and_stops_one_a_live_sphere_blocks() {
    let path: Vec<PathPoint> = short_path().into_iter().step_by(6).collect();
    let w = world(path);
    let mut io = w.sim();
    io.live = Some(sphere_update(w.path[1].position_m, 0.005));
    let stop = w.position().run(&mut io, no_spheres()).unwrap_err();
    let PathStop::Collision(why) = &stop else { panic!("{stop:?}") };
    assert!(why.starts_with("position mode: the move to path point 1 "), "{why}");
    assert_eq!(io.sent.len(), 0);
    // Dropped on the point while the move to it runs: stop_motion.
    let mut io = w.sim().at(0.05, Event::Live(sphere_update(w.path[1].position_m, 0.005)));
    let stop = w.position().run(&mut io, no_spheres()).unwrap_err();
    let PathStop::Collision(why) = &stop else { panic!("{stop:?}") };
    assert!(why.contains("a live sphere blocks the motion still to run"), "{why}");
    assert_eq!((io.sent.len(), io.stop_motions.len()), (1, 1));
}

#[test]
fn the_done_hold_reports_done_until_a_shutdown() {
    let w = world(short_path());
    let mut io = w.sim().at(1.0, Event::ParentDies);
    assert_eq!(hold_done(&mut io, PERIOD_S, "goal reached (trajectory mode)"), PathStop::Shutdown);
    let dones = io.statuses.iter().filter(|(_, c, _)| *c == StatusCode::Done).count();
    assert!((39..=41).contains(&dones), "{dones} DONE in 1 s");
    assert_eq!(io.last_status(), (StatusCode::StoppedShutdown, SHUTDOWN_MESSAGE));
    assert!(io.stop_motions.is_empty(), "nothing moves at the goal");
}
