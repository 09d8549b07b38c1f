//! Scenario tests of the whole simulated controller: every MotoROS rule with a bad command and
//! the state it must produce, good sequences followed, faults, and the plant's timing figures.

use super::codes::*;
use super::controller::*;
use super::streaming::StreamState;
use super::trajectory::{Trajectory, TrajectoryPoint};
use super::{paper_start_q, ReportKind, MOTOMINI_JOINT_NAMES};
use crate::kinematics::{Chain, JointVector};

fn config() -> DriverConfig {
    DriverConfig::motomini(&Chain::motomini().unwrap())
}

fn q0() -> JointVector {
    JointVector::new(0.1, 0.2, -0.1, 0.0, 0.3, 0.0)
}

fn controller() -> Controller {
    let mut c = Controller::new(config(), q0(), 0.0).unwrap();
    assert!(c.enable(0.0).0);
    c
}

fn point(q: &JointVector, qd: &JointVector, t: f64) -> TrajectoryPoint {
    TrajectoryPoint { positions: q.as_slice().to_vec(), velocities: qd.as_slice().to_vec(), time_from_start_s: t }
}

fn one(q: &JointVector, qd: &JointVector, t: f64) -> Trajectory {
    Trajectory { joint_names: MOTOMINI_JOINT_NAMES.map(String::from).to_vec(), points: vec![point(q, qd, t)] }
}

fn zero() -> JointVector {
    JointVector::zeros()
}

/// Start streaming at the current position; returns the start report.
fn start(c: &mut Controller, now: f64) -> Report {
    let here = c.plant().q();
    c.joint_command(now, &one(&here, &zero(), 0.0))
}

/// A smooth joint-space sine move of joint 1 (rad) and its velocity at time t (s).
fn sine(t: f64) -> (JointVector, JointVector) {
    let (a, w) = (0.2, 2.0);
    let mut q = q0();
    let mut qd = zero();
    q[0] += a * (w * t).sin();
    qd[0] = a * w * (w * t).cos();
    (q, qd)
}

#[test]
fn streamed_sequence_is_accepted_and_followed_with_the_latency() {
    let mut c = controller();
    assert!(start(&mut c, 0.0).is_accepted());
    assert_eq!(c.stream_state(), StreamState::Streaming);
    let dt = 0.02;
    let mut worst_lag_error = 0.0f64;
    for k in 1..=150 {
        let t = k as f64 * dt;
        let (q, qd) = sine(t);
        let r = c.joint_command(t, &one(&q, &qd, t));
        assert!(r.is_accepted(), "{r}");
        assert!(!c.status(t).in_error);
        // The robot follows the command delayed by latency + one point period + servo lag:
        // compare with the command of 0.22 s earlier.
        if t > 0.5 {
            let (q_then, _) = sine(t - 0.18 - dt - 0.02);
            worst_lag_error = worst_lag_error.max((c.plant().q() - q_then).amax());
        }
    }
    assert!(worst_lag_error < 5e-3, "delayed tracking error {worst_lag_error} rad");
    c.advance_to(3.0 + 1.0);
    let (q_end, _) = sine(3.0);
    assert!((c.plant().q() - q_end).amax() < 1e-6, "final position off");
    assert!(!c.status(4.0).in_motion);
}

#[test]
fn command_to_motion_latency_is_the_configured_one() {
    for latency in [0.15, 0.18, 0.25] {
        let mut cfg = config();
        cfg.plant.transport_latency_s = latency;
        let mut c = Controller::new(cfg, q0(), 0.0).unwrap();
        c.enable(0.0);
        assert!(start(&mut c, 0.0).is_accepted());
        let mut target = q0();
        target[0] += 0.05;
        assert!(c.joint_command(0.0, &one(&target, &zero(), 0.5)).is_accepted());
        let mut t = 0.0;
        while c.plant().q()[0] == q0()[0] {
            t += 0.001;
            c.advance_to(t);
        }
        assert!((t - latency).abs() <= 0.005, "motion began after {t} s, latency {latency} s");
    }
}

#[test]
fn motion_only_while_enabled() {
    let mut c = Controller::new(config(), q0(), 0.0).unwrap();
    let s = c.status(0.0);
    assert!(!s.drives_powered && !s.motion_possible && s.auto_mode);
    let r = start(&mut c, 0.0);
    assert_eq!(r.kind, ReportKind::Rejected);
    assert!(r.message.contains("robot_enable"), "{r}");
    assert_eq!(c.stream_state(), StreamState::Idle);
    let (ok, msg) = c.enable(0.1);
    assert!(ok, "{msg}");
    let s = c.status(0.1);
    assert!(s.drives_powered && s.motion_possible);
    assert!(start(&mut c, 0.1).is_accepted());
}

#[test]
fn disable_stops_motion_and_turns_servos_off() {
    let mut c = controller();
    start(&mut c, 0.0);
    let (q, qd) = sine(0.5);
    c.joint_command(0.0, &one(&q, &qd, 0.5));
    c.advance_to(0.4);
    assert!(c.status(0.4).in_motion);
    assert!(c.disable(0.4).0);
    c.advance_to(1.0);
    let s = c.status(1.0);
    assert!(!s.drives_powered && !s.in_motion && !s.motion_possible);
    assert_eq!(c.stream_state(), StreamState::Idle);
}

#[test]
fn stop_motion_halts_and_keeps_servos_on() {
    let mut c = controller();
    start(&mut c, 0.0);
    let mut far = q0();
    far[0] += 0.5;
    c.joint_command(0.0, &one(&far, &zero(), 1.0));
    c.advance_to(0.6);
    let r = c.stop_motion(0.6);
    assert!(r.is_accepted());
    c.advance_to(1.5);
    let s = c.status(1.5);
    assert!(s.drives_powered && !s.in_motion);
    assert!(c.plant().q()[0] < far[0] - 0.1, "kept moving after stop_motion");
    assert_eq!(c.stream_state(), StreamState::Idle);
}

#[test]
fn start_off_the_current_position_raises_3011_until_enable() {
    let mut c = controller();
    let mut off = q0();
    off[2] += 1e-3;
    let r = c.joint_command(0.0, &one(&off, &zero(), 0.0));
    assert_eq!(r.code, START_POSITION_MISMATCH, "{r}");
    assert!(r.message.contains("Trajectory start position doesn't match current robot position"));
    let s = c.status(0.0);
    assert!(s.in_error && s.error_code == 3011 && !s.motion_possible);
    assert_eq!(c.stream_state(), StreamState::Idle);
    // Still in error: even a good start is refused until robot_enable resets it.
    assert_eq!(start(&mut c, 0.1).kind, ReportKind::Rejected);
    assert!(c.enable(0.2).0);
    assert!(!c.status(0.2).in_error);
    assert!(start(&mut c, 0.2).is_accepted());
}

#[test]
fn start_tolerance_is_30_pulses_per_axis() {
    let tol = config().stream_start_tolerance_rad;
    for j in 0..6 {
        assert!(tol[j] > 1e-5 && tol[j] < 3e-5, "axis {j}: {}", tol[j]);
        for (delta, accept) in [(0.9 * tol[j], true), (1.1 * tol[j], false)] {
            let mut c = controller();
            let mut q = q0();
            q[j] += delta;
            let r = c.joint_command(0.0, &one(&q, &zero(), 0.0));
            assert_eq!(r.is_accepted(), accept, "axis {j} delta {delta}: {r}");
        }
    }
}

#[test]
fn start_with_velocity_is_refused_without_error() {
    let mut c = controller();
    let mut qd = zero();
    qd[4] = 1e-3;
    let r = c.joint_command(0.0, &one(&q0(), &qd, 0.0));
    assert_eq!(r.kind, ReportKind::Rejected);
    assert_eq!(r.message, "Starting joint point must contain zero velocity");
    assert!(!c.status(0.0).in_error);
    assert_eq!(c.stream_state(), StreamState::Idle);
    qd[4] = 0.9e-5;
    assert!(c.joint_command(0.0, &one(&q0(), &qd, 0.0)).is_accepted());
}

#[test]
fn time_not_strictly_increasing_stops_streaming() {
    let mut c = controller();
    start(&mut c, 0.0);
    let (q, qd) = sine(0.1);
    assert!(c.joint_command(0.1, &one(&q, &qd, 0.1)).is_accepted());
    c.advance_to(0.25);
    assert!(c.status(0.25).in_motion);
    let r = c.joint_command(0.2, &one(&q, &qd, 0.1));
    assert_eq!(r.kind, ReportKind::Stopped, "{r}");
    assert!(r.message.contains("not greater"));
    assert_eq!(c.stream_state(), StreamState::Idle);
    assert!(!c.status(0.3).in_error);
}

#[test]
fn missing_fields_raise_3015() {
    for field in ["positions", "velocities"] {
        let mut c = controller();
        start(&mut c, 0.0);
        let mut t = one(&q0(), &zero(), 0.1);
        if field == "positions" {
            t.points[0].positions.truncate(3);
        } else {
            t.points[0].velocities.clear();
        }
        let r = c.joint_command(0.05, &t);
        assert_eq!(r.code, MISSING_FIELDS, "{field}: {r}");
        let s = c.status(0.05);
        assert!(s.in_error && s.error_code == 3015);
        assert_eq!(c.stream_state(), StreamState::Idle);
    }
}

#[test]
fn velocity_above_max_speed_raises_3013() {
    let mut c = controller();
    start(&mut c, 0.0);
    let mut qd = zero();
    qd[2] = 7.4; // U axis max 7.3304 rad/s
    let r = c.joint_command(0.05, &one(&q0(), &qd, 0.1));
    assert_eq!(r.code, VELOCITY_LIMIT, "{r}");
    assert_eq!(c.status(0.05).error_code, 3013);
}

#[test]
fn time_of_four_hours_raises_3016() {
    let mut c = controller();
    start(&mut c, 0.0);
    let r = c.joint_command(0.05, &one(&q0(), &zero(), 14400.0));
    assert_eq!(r.code, INVALID_TIME, "{r}");
    assert_eq!(c.status(0.05).error_code, 3016);
}

#[test]
fn queue_overflow_stops_streaming() {
    let mut cfg = config();
    cfg.firmware_queue_size = 5;
    let mut c = Controller::new(cfg, q0(), 0.0).unwrap();
    c.enable(0.0);
    start(&mut c, 0.0);
    // Points 0.5 s apart sent all at once: the firmware takes 5, the driver queues 20.
    let mut last = None;
    for k in 1..=26 {
        let mut q = q0();
        q[0] += 0.001 * k as f64;
        let r = c.joint_command(0.0, &one(&q, &zero(), 0.5 * k as f64));
        if !r.is_accepted() {
            last = Some((k, r));
            break;
        }
    }
    let (k, r) = last.expect("the queue never overflowed");
    assert_eq!(k, 26, "5 in the firmware + 20 queued, the 26th overflows");
    assert_eq!(r.kind, ReportKind::Stopped);
    assert!(r.message.contains("Point streaming queue has reached max allowed elements"));
    assert_eq!(c.stream_state(), StreamState::Idle);
}

#[test]
fn streaming_faster_than_real_time_with_default_queues_overflows_eventually() {
    let mut c = controller();
    start(&mut c, 0.0);
    // 0.1 s points at 1 kHz: ten times faster than the controller consumes them.
    let mut overflow_at = None;
    for k in 1..=400 {
        let now = k as f64 * 0.001;
        let mut q = q0();
        q[0] += 1e-4 * k as f64;
        let r = c.joint_command(now, &one(&q, &zero(), 0.1 * k as f64));
        if r.kind == ReportKind::Stopped {
            overflow_at = Some(k);
            break;
        }
    }
    assert_eq!(overflow_at, Some(221), "200 in the firmware + 20 in the driver queue");
}

#[test]
fn three_seconds_without_points_returns_to_idle() {
    let mut c = controller();
    start(&mut c, 0.0);
    let (q, qd) = sine(0.1);
    c.joint_command(0.1, &one(&q, &qd, 0.1));
    c.advance_to(3.05);
    assert_eq!(c.stream_state(), StreamState::Streaming, "timed out before 3.0 s");
    c.advance_to(3.1);
    assert_eq!(c.stream_state(), StreamState::Idle);
    // The next message must again be a start point: a moving point is refused.
    let (q, qd) = sine(0.2);
    let r = c.joint_command(3.2, &one(&q, &qd, 0.2));
    assert_eq!(r.message, "Starting joint point must contain zero velocity");
    assert!(start(&mut c, 3.3).is_accepted());
}

#[test]
fn empty_joint_command_stops_streaming() {
    let mut c = controller();
    start(&mut c, 0.0);
    let mut far = q0();
    far[0] += 0.3;
    c.joint_command(0.0, &one(&far, &zero(), 1.0));
    c.advance_to(0.5);
    let empty = Trajectory { joint_names: MOTOMINI_JOINT_NAMES.map(String::from).to_vec(), points: vec![] };
    let r = c.joint_command(0.5, &empty);
    assert!(r.is_accepted() && r.message.contains("stopped"), "{r}");
    assert_eq!(c.stream_state(), StreamState::Idle);
    c.advance_to(1.5);
    assert!(c.plant().q()[0] < far[0] - 0.05);
    assert!(!c.status(1.5).in_motion);
}

#[test]
fn joint_command_needs_exactly_one_point_and_known_names() {
    let mut c = controller();
    let mut t = one(&q0(), &zero(), 0.0);
    t.points.push(t.points[0].clone());
    assert!(c.joint_command(0.0, &t).message.contains("exactly one point"));
    let mut t = one(&q0(), &zero(), 0.0);
    t.joint_names[0] = "s".into();
    assert!(c.joint_command(0.0, &t).message.contains("joint_1_s"));
    assert_eq!(c.stream_state(), StreamState::Idle);
}

fn path(points: &[(JointVector, JointVector, f64)]) -> Trajectory {
    Trajectory {
        joint_names: MOTOMINI_JOINT_NAMES.map(String::from).to_vec(),
        points: points.iter().map(|(q, qd, t)| point(q, qd, *t)).collect(),
    }
}

#[test]
fn path_command_is_validated_and_executed_after_the_start_overhead() {
    let mut c = controller();
    let mut goal = q0();
    goal[1] += 0.2;
    let traj = path(&[(q0(), zero(), 0.0), (goal, zero(), 1.0)]);
    assert!(c.joint_path_command(0.0, &traj).is_accepted());
    c.advance_to(0.49);
    assert_eq!(c.plant().q(), q0(), "moved before the start overhead");
    c.advance_to(1.8);
    assert!((c.plant().q() - goal).amax() < 1e-6);

    // Rules (from rest at the goal).
    let mut c2 = controller();
    let bad_start = path(&[(goal, zero(), 0.0), (q0(), zero(), 1.0)]);
    let r = c2.joint_path_command(0.0, &bad_start);
    assert_eq!(r.message, "Validation failed: Trajectory doesn't start at current position.");
    let mut no_vel = path(&[(q0(), zero(), 0.0), (goal, zero(), 1.0)]);
    no_vel.points[1].velocities.clear();
    assert!(c2.joint_path_command(0.0, &no_vel).message.contains("Missing velocity data for trajectory pt 1"));
    let mut fast = goal;
    fast[5] = 0.0;
    let too_fast = path(&[(q0(), zero(), 0.0), (goal, JointVector::repeat(6.0), 1.0)]);
    assert!(c2.joint_path_command(0.0, &too_fast).message.contains("Max velocity exceeded"));
    let no_time = path(&[(q0(), zero(), 0.0), (goal, zero(), 0.0)]);
    assert!(c2.joint_path_command(0.0, &no_time).message.contains("Missing valid timestamp data"));
    assert!(!c2.status(0.0).in_error, "driver-side rejections raise no controller error");
}

#[test]
fn a_second_trajectory_while_moving_is_not_spliced() {
    let mut c = controller();
    let mut goal = q0();
    goal[0] += 0.3;
    c.joint_path_command(0.0, &path(&[(q0(), zero(), 0.0), (goal, zero(), 2.0)]));
    c.advance_to(1.0);
    let here = c.plant().q();
    let r = c.joint_path_command(1.0, &path(&[(here, zero(), 0.0), (q0(), zero(), 1.0)]));
    assert_eq!(r.kind, ReportKind::Stopped);
    assert_eq!(r.message, "Trajectory splicing not yet implemented, stopping current motion.");
    c.advance_to(2.0);
    assert!(!c.status(2.0).in_motion);
    // Streaming into a running trajectory is splicing too.
    let mut c = controller();
    c.joint_path_command(0.0, &path(&[(q0(), zero(), 0.0), (goal, zero(), 2.0)]));
    c.advance_to(1.0);
    assert_eq!(start(&mut c, 1.0).kind, ReportKind::Stopped);
    // And a trajectory into streaming.
    let mut c = controller();
    start(&mut c, 0.0);
    let r = c.joint_path_command(0.1, &path(&[(q0(), zero(), 0.0), (goal, zero(), 2.0)]));
    assert_eq!(r.kind, ReportKind::Stopped);
    assert_eq!(c.stream_state(), StreamState::Idle);
}

#[test]
fn empty_path_command_cancels_the_trajectory() {
    let mut c = controller();
    let mut goal = q0();
    goal[0] += 0.3;
    c.joint_path_command(0.0, &path(&[(q0(), zero(), 0.0), (goal, zero(), 2.0)]));
    c.advance_to(1.0);
    let r = c.joint_path_command(1.0, &path(&[]));
    assert!(r.is_accepted() && r.message.contains("canceling"), "{r}");
    c.advance_to(2.0);
    assert!(!c.status(2.0).in_motion && c.plant().q()[0] < goal[0] - 0.05);
}

#[test]
fn e_stop_stops_and_blocks_enable_until_released() {
    let mut c = controller();
    start(&mut c, 0.0);
    let mut far = q0();
    far[0] += 0.3;
    c.joint_command(0.0, &one(&far, &zero(), 1.0));
    c.advance_to(0.5);
    c.set_estop(0.5, true);
    let s = c.status(0.5);
    assert!(s.e_stopped && !s.drives_powered && !s.motion_possible);
    let (ok, msg) = c.enable(0.6);
    assert!(!ok && msg.contains("E-stop"));
    assert_eq!(start(&mut c, 0.6).kind, ReportKind::Rejected);
    c.set_estop(0.7, false);
    assert!(!c.status(0.7).drives_powered, "servos stay off after release");
    assert!(c.enable(0.8).0);
    c.advance_to(1.5);
    assert!(start(&mut c, 1.5).is_accepted());
}

#[test]
fn alarm_is_reported_and_reset_by_enable() {
    let mut c = controller();
    c.raise_alarm(0.0, 4107);
    let s = c.status(0.0);
    assert!(s.in_error && s.error_code == 4107 && !s.drives_powered && !s.motion_possible);
    assert!(c.enable(0.1).1.contains("4107"));
    let s = c.status(0.1);
    assert!(!s.in_error && s.error_code == 0 && s.drives_powered);
}

#[test]
fn stale_state_publishes_nothing_and_blocks_path_commands() {
    let mut c = controller();
    c.inject_stale_state(0.0, 2.0);
    assert!(c.state(0.5).is_none());
    let mut goal = q0();
    goal[0] += 0.1;
    let traj = path(&[(q0(), zero(), 0.0), (goal, zero(), 1.0)]);
    assert!(c.joint_path_command(1.5, &traj).message.contains("old"));
    assert!(c.state(2.0).is_some());
    assert!(c.joint_path_command(2.1, &traj).is_accepted());
}

#[test]
fn dropped_commands_are_lost() {
    let mut c = controller();
    c.set_drop_commands(true);
    assert_eq!(start(&mut c, 0.0).kind, ReportKind::Dropped);
    assert_eq!(c.stream_state(), StreamState::Idle);
    c.set_drop_commands(false);
    c.set_drop_every_nth(2);
    // Command counter is now 1; the next (2nd) is dropped, the 3rd goes through.
    assert_eq!(start(&mut c, 0.1).kind, ReportKind::Dropped);
    assert!(start(&mut c, 0.2).is_accepted());
}

#[test]
fn noise_appears_in_the_published_state_only() {
    let mut cfg = config();
    cfg.plant.position_noise_rad = 1e-3;
    let mut c = Controller::new(cfg, q0(), 0.0).unwrap();
    let s = c.state(0.1).unwrap();
    assert!((s.q - q0()).amax() > 0.0 && (s.q - q0()).amax() < 6e-3);
    assert_eq!(c.plant().q(), q0());
}

#[test]
fn bad_configuration_is_named() {
    let mut cfg = config();
    cfg.path_start_overhead_s = -1.0;
    assert!(Controller::new(cfg, q0(), 0.0).unwrap_err().contains("path_start_overhead_s"));
    let mut q = q0();
    q[1] = 2.0;
    assert!(Controller::new(config(), q, 0.0).unwrap_err().contains("initial_positions"));
}

/// Paper Fig. 13: 133 points, 14.2 s of motion, each point sent as its own joint_path_command
/// and awaited (a node polling robot_status at 40 Hz until in_motion is false): ~100 s, with
/// 0.6-1 s between points.
#[test]
fn awaited_point_by_point_path_commands_reproduce_fig_13() {
    let mut c = Controller::new(config(), paper_start_q(), 0.0).unwrap();
    c.enable(0.0);
    let n = 133;
    let dt = 14.2 / n as f64;
    let mut now = 0.0;
    let mut gaps = Vec::new();
    for k in 0..n {
        let here = c.plant().q();
        let mut next = here;
        next[0] += if k % 2 == 0 { 0.01 } else { -0.01 };
        let sent = now;
        let r = c.joint_path_command(now, &path(&[(here, zero(), 0.0), (next, zero(), dt)]));
        assert!(r.is_accepted(), "point {k}: {r}");
        // Await: poll at 40 Hz until the status says in_motion, then until it says not.
        let mut seen_motion = false;
        loop {
            now += 0.025;
            let s = c.status(now);
            if s.in_motion {
                seen_motion = true;
            } else if seen_motion {
                break;
            }
        }
        gaps.push(now - sent);
    }
    let total = now;
    let (lo, hi) = gaps.iter().fold((f64::MAX, 0.0f64), |(lo, hi), g| (lo.min(*g), hi.max(*g)));
    println!("Fig. 13 replay: {n} awaited trajectories, {total:.1} s in all, {lo:.3}-{hi:.3} s per point");
    assert!((95.0..=105.0).contains(&total), "total {total} s for 14.2 s of motion");
    for (k, g) in gaps.iter().enumerate() {
        assert!((0.6..=1.0).contains(g), "point {k}: {g} s");
    }
}

/// The default `~initial_positions` (library constant and config/mock_driver.yaml) put tool0 at
/// the paper's start (0.207, 0.1, 0.015) m in `base`, tool pointing straight down, in limits.
#[test]
fn paper_start_pose_is_the_default_initial_position() {
    use crate::kinematics::{orientation_error, tool_down_rotation};
    let chain = Chain::motomini().unwrap();
    let yaml: serde_yaml::Value = serde_yaml::from_str(include_str!("../../config/mock_driver.yaml")).unwrap();
    let from_yaml: Vec<f64> = serde_yaml::from_value(yaml["initial_positions"].clone()).unwrap();
    assert_eq!(from_yaml.as_slice(), &super::PAPER_START_Q_RAD[..], "yaml and library default differ");
    let q = paper_start_q();
    assert!(chain.within_limits(&q));
    let pose = chain.forward(&q);
    let p = pose.translation.vector;
    assert!((p - nalgebra::Vector3::new(0.207, 0.1, 0.015)).norm() < 1e-9, "tool0 at {p:?}");
    let z = pose.rotation.matrix().column(2).into_owned();
    assert!((z - nalgebra::Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-9, "tool z axis {z:?}");
    assert!(orientation_error(&tool_down_rotation(), &pose.rotation).norm() < 1e-9);
}

/// config/mock_driver.yaml documents the built-in defaults: they must agree.
#[test]
fn config_file_holds_the_built_in_defaults() {
    let y: serde_yaml::Value = serde_yaml::from_str(include_str!("../../config/mock_driver.yaml")).unwrap();
    let f = |k: &str| y[k].as_f64().unwrap_or_else(|| panic!("{k} missing or not a number"));
    let c = config();
    assert_eq!(f("state_period"), 0.025);
    assert_eq!(f("interpolation_period_s"), c.plant.interpolation_period_s);
    assert_eq!(f("transport_latency_s"), c.plant.transport_latency_s);
    assert_eq!(f("servo_time_constant_s"), c.plant.servo_time_constant_s);
    assert_eq!(f("path_start_overhead_s"), c.path_start_overhead_s);
    assert_eq!(f("position_noise_rad"), c.plant.position_noise_rad);
    assert_eq!(f("velocity_noise_rad_s"), c.plant.velocity_noise_rad_s);
    assert_eq!(f("firmware_queue_size") as usize, c.firmware_queue_size);
    assert_eq!(f("stream_queue_size") as usize, c.stream_queue_size);
    assert_eq!(f("stream_timeout_s"), c.stream_timeout_s);
    assert_eq!(f("path_start_tolerance_rad"), c.path_start_tolerance_rad);
    assert_eq!(f("max_state_age_s"), c.max_state_age_s);
    assert_eq!(y["auto_mode"].as_bool(), Some(c.auto_mode));
    let tol: Vec<f64> = serde_yaml::from_value(y["stream_start_tolerance_rad"].clone()).unwrap();
    for j in 0..6 {
        let rel = (tol[j] - c.stream_start_tolerance_rad[j]).abs() / c.stream_start_tolerance_rad[j];
        assert!(rel < 1e-4, "stream_start_tolerance_rad[{j}]: file {} vs {}", tol[j], c.stream_start_tolerance_rad[j]);
    }
}

/// A node that waits for in_motion to clear after a stop and starts streaming at the position it
/// last read never gets 3011 from the servo still settling.
#[test]
fn start_after_in_motion_clears_is_accepted() {
    let mut c = controller();
    start(&mut c, 0.0);
    let mut far = q0();
    far[0] += 0.5;
    c.joint_command(0.0, &one(&far, &zero(), 0.5));
    c.advance_to(0.45); // full speed
    c.stop_motion(0.45);
    let mut now = 0.45;
    let mut last_published = c.state(now).unwrap().q;
    while c.status(now).in_motion {
        last_published = c.state(now).unwrap().q;
        now += 0.025;
    }
    // The status cleared at `now`; the position the node holds is at most one period old.
    let r = c.joint_command(now, &one(&last_published, &zero(), 0.0));
    assert!(r.is_accepted(), "{r}");
}
