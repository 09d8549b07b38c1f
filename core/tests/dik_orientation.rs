//! Full-pose tracking (issue 11, item 3): a data file with roll/pitch/yaw columns is tracked
//! point by point, its orientation interpolated on SO(3) like the position
//! (`motomini_dik::reference`), by the streaming loop on the simulated plant, by the
//! feasibility pass and by the trajectory computed ahead.

mod common;

use std::f64::consts::PI;

use common::*;
use motomini_dik::arm::feasibility::{check, preflight, ArmSetup, FeasibilityOptions, Preflight};
use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::datafile::{self, PathPoint};
use motomini_dik::dik::modes::ahead::joint_trajectory;
use motomini_dik::dik::TrackerConfig;
use motomini_dik::kinematics::{orientation_error, tool_down_rotation, Chain};
use motomini_dik::reference::Reference;
use nalgebra::{UnitQuaternion, Vector3};

use alloc::allocations;
use motomini_dik_test_support::alloc;

const PERIOD_S: f64 = 0.025;

/// From the paper's start, tool down, 6 cm sideways and 2.5 cm up in 5 s (51 points, smooth
/// start and stop), the tool tilting by ~26° (roll -0.35 rad, pitch +0.3 rad) and turning
/// 0.4 rad of yaw: the kind of path the whole-arm planner writes with rpy columns.
fn tilting_path() -> Vec<PathPoint> {
    let start = Vector3::new(0.207, 0.1, 0.015);
    let end = Vector3::new(0.207, 0.04, 0.04);
    let (rpy0, rpy1) = (Vector3::new(PI, 0.0, 0.0), Vector3::new(PI - 0.35, 0.3, 0.4));
    let n = 51;
    (0..n)
        .map(|i| {
            let u = i as f64 / (n - 1) as f64;
            let s = u * u * (3.0 - 2.0 * u);
            PathPoint { position_m: start + (end - start) * s, rpy_rad: Some(rpy0 + (rpy1 - rpy0) * s), dt_s: 0.1 }
        })
        .collect()
}

fn rotation(p: &PathPoint) -> UnitQuaternion<f64> {
    let a = p.rpy_rad.unwrap();
    UnitQuaternion::from_euler_angles(a.x, a.y, a.z)
}

/// Angle between the tool's z axis at the start and at the end (the tilt).
fn tilt_rad(path: &[PathPoint]) -> f64 {
    let z = |q: UnitQuaternion<f64>| q * Vector3::z();
    z(rotation(&path[0])).angle(&z(rotation(path.last().unwrap())))
}

#[test]
fn the_streaming_loop_tracks_a_turning_orientation_on_the_delayed_plant() {
    let path = tilting_path();
    let tilt = tilt_rad(&path);
    let turn = rotation(&path[0]).angle_to(&rotation(path.last().unwrap()));
    assert!((20f64.to_radians()..30f64.to_radians()).contains(&tilt), "tilt {tilt}");
    let q0 = q_at_pose(&path[0].position_m, &rotation(&path[0]));
    // Like the mock: 0.18 s transport + 20 ms servo lag (+ the 50 ms stream lead).
    let r = simulate_path(&path, auto_config(), q0, 0.18, 0.02, 0.0, 30.0);
    println!(
        "tilting path (tilt {:.1} deg, turn {:.1} deg in 5 s): max position error {:.3} mm, max orientation error {:.5} rad, final {:.4} mm / {:.6} rad, arrival {:?} s, latency {:?}",
        tilt.to_degrees(),
        turn.to_degrees(),
        r.max_error_during_motion_m * 1e3,
        r.max_orientation_error_rad,
        r.final_error_m * 1e3,
        r.final_orientation_error_rad,
        r.arrival_delay_s,
        r.latency_estimate_s
    );
    assert!(r.done, "the run ends by itself");
    assert!(r.max_orientation_error_rad < 0.01, "max orientation error {} rad", r.max_orientation_error_rad);
    assert!(r.max_error_during_motion_m < 0.002, "max position error {} m", r.max_error_during_motion_m);
    assert!(
        r.final_error_m < 0.0002 && r.final_orientation_error_rad < 0.002,
        "final {} m, {} rad",
        r.final_error_m,
        r.final_orientation_error_rad
    );
    // The path slows to a stop (smooth step), so the tool is within 0.5 mm of the goal before T.
    assert!(r.arrival_delay_s.unwrap().abs() < 0.5, "arrival {:?}", r.arrival_delay_s);

    // Today's behaviour on the same positions (no rpy columns, the tool held down): the
    // position error of full-pose tracking is no worse.
    let held: Vec<PathPoint> = path.iter().map(|p| PathPoint { rpy_rad: None, ..p.clone() }).collect();
    let h = simulate_path(&held, auto_config(), q_at(&held[0].position_m), 0.18, 0.02, 0.0, 30.0);
    println!(
        "same positions, tool held down: max position error {:.3} mm, final {:.4} mm",
        h.max_error_during_motion_m * 1e3,
        h.final_error_m * 1e3
    );
    assert!(h.done);
    assert!(
        r.max_error_during_motion_m < 1.5 * h.max_error_during_motion_m.max(0.001),
        "{} m vs {} m held",
        r.max_error_during_motion_m,
        h.max_error_during_motion_m
    );
}

#[test]
fn a_far_start_is_approached_in_orientation_too() {
    // The arm starts tool down; the path starts tilted 0.3 rad: the approach closes both.
    let mut path = tilting_path();
    for p in &mut path {
        p.rpy_rad = p.rpy_rad.map(|a| a + Vector3::new(-0.3, 0.0, 0.0));
    }
    let r = simulate_path(&path, auto_config(), q_at(&path[0].position_m), 0.18, 0.02, 0.0, 40.0);
    println!(
        "far start: max position error {:.3} mm, max orientation error {:.5} rad, final {:.6} rad",
        r.max_error_during_motion_m * 1e3,
        r.max_orientation_error_rad,
        r.final_orientation_error_rad
    );
    assert!(r.done);
    assert!(r.max_orientation_error_rad < 0.01 && r.max_error_during_motion_m < 0.002);
}

fn setup() -> (Chain, JointLimiter) {
    let chain = Chain::motomini().unwrap();
    (chain.clone(), JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap())
}

#[test]
fn feasibility_checks_every_samples_orientation_and_names_the_line() {
    let (chain, limiter) = setup();
    let rd = *tool_down_rotation().matrix();
    let path = tilting_path();
    let q0 = q_at_pose(&path[0].position_m, &rotation(&path[0]));
    let text = datafile::format(&path, &["tilting".into()]);
    let n = datafile::parse_numbered(&text, "tilting.txt").unwrap();
    let r = Reference::from_path(&n.points, PERIOD_S).unwrap().with_source_lines(&n.lines).unwrap();
    let f = check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q0, &FeasibilityOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    // Each solution has the sample's own orientation.
    let worst = f
        .q_rad
        .iter()
        .zip(r.orientations())
        .map(|(q, o)| orientation_error(&o.rotation, &chain.forward(q).rotation).norm())
        .fold(0.0, f64::max);
    assert!(worst < 1e-5, "IK orientation residual {worst} rad");

    // Line 6 of the file (point 5) asks for the tool pointing up: unreachable there.
    let mut bad = path.clone();
    bad[5].rpy_rad = Some(Vector3::zeros());
    let text = datafile::format(&bad, &["tool up at point 5".into()]);
    let n = datafile::parse_numbered(&text, "tool_up.txt").unwrap();
    assert_eq!(n.lines[5], 7, "one header line");
    let r = Reference::from_path(&n.points, PERIOD_S).unwrap().with_source_lines(&n.lines).unwrap();
    let e = check(&ArmSetup::new(&chain, &rd, &limiter), &r, &q0, &FeasibilityOptions::default()).unwrap_err();
    let message = e.to_string();
    println!("{message}");
    assert_eq!(e.line(), Some(7), "{message}");
    assert!(message.starts_with("line 7 (on the move from line 6), reference sample"), "{message}");
    assert!(message.contains("orientation rpy [") && message.contains("(the data file's)"), "{message}");
    assert!(e.rpy_rad.is_some());
    // The positions alone (tool held down) are fine: it is the orientation that is refused.
    let held: Vec<PathPoint> = bad.iter().map(|p| PathPoint { rpy_rad: None, ..p.clone() }).collect();
    check(
        &ArmSetup::new(&chain, &rd, &limiter),
        &Reference::from_path(&held, PERIOD_S).unwrap(),
        &q_at(&held[0].position_m),
        &FeasibilityOptions::default(),
    )
    .unwrap();
}

#[test]
fn a_turn_in_place_is_a_motion_not_a_degenerate_path() {
    let (chain, limiter) = setup();
    let rd = *tool_down_rotation().matrix();
    let p = Vector3::new(0.207, 0.1, 0.015);
    let turn = [
        PathPoint { position_m: p, rpy_rad: Some(Vector3::new(PI, 0.0, 0.0)), dt_s: 2.0 },
        PathPoint { position_m: p, rpy_rad: Some(Vector3::new(PI, 0.0, 0.5)), dt_s: 0.1 },
    ];
    let r = Reference::from_path(&turn, PERIOD_S).unwrap();
    assert_eq!(r.path_length_m(), 0.0);
    let q0 = q_at(&p);
    match preflight(&ArmSetup::new(&chain, &rd, &limiter), &r, &q0, 0.001, 0.01, &FeasibilityOptions::default()) {
        Preflight::Go(f) => assert_eq!(f.q_rad.len(), r.samples().len()),
        other => panic!("{other:?}"),
    }
    // A single point with its orientation: degenerate, judged against that orientation.
    let one = [PathPoint { position_m: p, rpy_rad: Some(Vector3::new(PI, 0.0, 0.5)), dt_s: 0.1 }];
    let r = Reference::from_path(&one, PERIOD_S).unwrap();
    match preflight(&ArmSetup::new(&chain, &rd, &limiter), &r, &q0, 0.001, 0.01, &FeasibilityOptions::default()) {
        Preflight::DegenerateElsewhere { angle_rad, .. } => assert!((angle_rad - 0.5).abs() < 1e-6, "{angle_rad}"),
        other => panic!("{other:?}"),
    }
    let q_turned = q_at_pose(&p, &rotation(&one[0]));
    assert!(matches!(
        preflight(&ArmSetup::new(&chain, &rd, &limiter), &r, &q_turned, 0.001, 0.01, &FeasibilityOptions::default()),
        Preflight::AlreadyAtGoal { .. }
    ));
}

#[test]
fn the_trajectory_computed_ahead_follows_the_orientation() {
    let (chain, limiter) = setup();
    let path = tilting_path();
    let reference = Reference::from_path(&path, PERIOD_S).unwrap();
    let q0 = q_at_pose(&path[0].position_m, &rotation(&path[0]));
    let t = joint_trajectory(
        &ArmSetup::new(&chain, tool_down_rotation().matrix(), &limiter),
        &reference,
        &TrackerConfig::default(),
        &q0,
        PERIOD_S,
    )
    .unwrap();
    let (mut max_p, mut max_o) = (0.0f64, 0.0f64);
    for s in &t.samples {
        let pose = chain.forward(&s.q_rad);
        let d = reference.sample_at(t.reference_time_s(s.time_s));
        max_p = max_p.max((pose.translation.vector - d.position_m).norm());
        max_o = max_o.max(orientation_error(&d.orientation.unwrap().rotation, &pose.rotation).norm());
    }
    let last = chain.forward(&t.samples.last().unwrap().q_rad);
    let goal_o = orientation_error(&reference.goal_rotation().unwrap(), &last.rotation).norm();
    println!(
        "ahead: {} points over {:.3} s, max {:.4} mm / {:.6} rad from the reference, goal {:.6} rad",
        t.samples.len(),
        t.duration_s(),
        max_p * 1e3,
        max_o,
        goal_o
    );
    assert!(max_p < 1e-3, "{max_p} m");
    assert!(max_o < 2e-3, "{max_o} rad");
    assert!(goal_o < TrackerConfig::default().goal_tolerance.1, "{goal_o} rad");
    assert!((t.duration_s() - reference.duration_s()).abs() < 0.2, "duration {}", t.duration_s());
}

#[test]
fn sample_at_with_an_orientation_track_does_not_allocate() {
    let reference = Reference::from_path(&tilting_path(), PERIOD_S).unwrap();
    let before = allocations();
    let mut sum = 0.0;
    for k in 0..2000 {
        let d = reference.sample_at(k as f64 * 0.00317 - 0.5);
        sum += d.position_m.x + d.rotation_or(tool_down_rotation().matrix())[(0, 0)] + d.angular_velocity_rad_s().z;
    }
    std::hint::black_box(sum);
    assert_eq!(allocations() - before, 0);
}
