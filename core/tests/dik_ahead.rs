//! The trajectory computed ahead (`dik::modes::ahead`, `~mode: trajectory`) on the project's paper
//! path (config/paper_path_modified.txt) from the mock's start pose: its forward kinematics
//! follows the reference, within the velocity limits, from rest to rest, on the planned time;
//! the controller's cubic between the points follows it too; no allocation per step.

mod common;

use common::*;
use motomini_dik::arm::feasibility::ArmSetup;
use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::dik::law::tracker::ONSET_RAD;
use motomini_dik::dik::modes::ahead::{joint_trajectory, AheadError, AheadTrajectory};
use motomini_dik::dik::{TrackerConfig, TrackerError};
use motomini_dik::kinematics::{tool_down_rotation, Chain, JointVector};
use motomini_dik::motoros::emulator::hermite::hermite;
use motomini_dik::reference::Reference;
use motomini_dik::robot::paper_start_q;

use alloc::allocations;
use motomini_dik_test_support::alloc;

const PERIOD_S: f64 = 0.025;

fn paper(q0: &JointVector) -> (Chain, Reference, Result<AheadTrajectory, AheadError>) {
    let chain = Chain::motomini().unwrap();
    let reference = Reference::from_path(&paper_path(), PERIOD_S).unwrap();
    let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
    let t = joint_trajectory(
        &ArmSetup::new(&chain, tool_down_rotation().matrix(), &limiter),
        &reference,
        &TrackerConfig::default(),
        q0,
        PERIOD_S,
    );
    (chain, reference, t)
}

/// Largest |p_d - FK(q)| (m) over the points and over the controller's cubic between them
/// (sampled every 1 ms), after the reference clock started.
fn max_fk_errors(chain: &Chain, reference: &Reference, t: &AheadTrajectory) -> (f64, f64) {
    let (mut at_points, mut between) = (0.0f64, 0.0f64);
    for w in t.samples.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        for i in 0..25 {
            let tau = i as f64 * 0.001;
            let (q, _) = hermite(&a.q_rad, &a.qdot_rad_s, &b.q_rad, &b.qdot_rad_s, b.time_s - a.time_s, tau);
            let time = a.time_s + tau;
            if time < t.reference_start_s {
                continue;
            }
            let pd = reference.sample_at(t.reference_time_s(time)).position_m;
            let e = (chain.forward(&q).translation.vector - pd).norm();
            if i == 0 {
                at_points = at_points.max(e);
            }
            between = between.max(e);
        }
    }
    let last = t.samples.last().unwrap();
    let pd = reference.sample_at(t.reference_time_s(last.time_s)).position_m;
    (at_points.max((chain.forward(&last.q_rad).translation.vector - pd).norm()), between)
}

#[test]
fn the_paper_path_from_the_mocks_start() {
    let q0 = paper_start_q();
    let (chain, reference, t) = paper(&q0);
    let t = t.unwrap();
    let vmax = chain.velocity_limits_rad_s();
    let (fk_points, fk_between) = max_fk_errors(&chain, &reference, &t);
    let fraction = t.max_velocity_fraction(&vmax);
    let last = t.samples.last().unwrap();
    let goal_m = (chain.forward(&last.q_rad).translation.vector - reference.goal_m()).norm();
    println!(
        "paper path ahead: {} points, duration {:.3} s (reference {:.3} s, clock starts at {:.3} s), max FK error {:.4} mm at the points, {:.4} mm on the cubic between them, max velocity {:.4} of the URDF limit, goal {:.4} mm",
        t.samples.len(),
        t.duration_s(),
        reference.duration_s(),
        t.reference_start_s,
        fk_points * 1e3,
        fk_between * 1e3,
        fraction,
        goal_m * 1e3
    );
    assert!((reference.duration_s() - 8.787).abs() < 5e-4, "the paper path's planned time {}", reference.duration_s());
    // From rest at the start...
    let first = &t.samples[0];
    assert_eq!(first.time_s, 0.0);
    assert_eq!(first.q_rad, q0);
    assert_eq!(first.qdot_rad_s, JointVector::zeros());
    // ... every 25 ms ...
    for (k, s) in t.samples.iter().enumerate() {
        assert!((s.time_s - k as f64 * PERIOD_S).abs() < 1e-9, "point {k} at {} s", s.time_s);
        assert!(chain.within_limits(&s.q_rad), "point {k} outside the joint limits");
    }
    // ... to rest at the goal, on the planned time.
    assert_eq!(last.qdot_rad_s, JointVector::zeros());
    assert!(goal_m < TrackerConfig::default().goal_tolerance.0, "last point {goal_m} m from the goal");
    assert!(
        (t.duration_s() - reference.duration_s()).abs() < 0.1,
        "duration {} s vs {} s",
        t.duration_s(),
        reference.duration_s()
    );
    assert!(fk_points < 1e-3, "FK error at the points {} mm", fk_points * 1e3);
    assert!(fk_between < 1e-3, "FK error between the points {} mm", fk_between * 1e3);
    assert!(fraction <= 0.9 + 1e-9, "velocity {fraction} of the limit");
    // The measured onset maps back to the reference clock: shortly after the clock starts.
    let onset = t.onset_s(ONSET_RAD).unwrap();
    assert!(onset >= t.reference_start_s && onset < t.reference_start_s + 0.2, "onset {onset} s");
}

#[test]
fn a_start_away_from_the_path_is_approached_first() {
    // 0.05 rad off on every joint: the tracker's approach phase, then the path.
    let q0 = paper_start_q() + JointVector::repeat(0.05);
    let (chain, reference, t) = paper(&q0);
    let t = t.unwrap();
    let vmax = chain.velocity_limits_rad_s();
    println!(
        "far start: clock starts at {:.3} s, duration {:.3} s, max velocity {:.4} of the limit",
        t.reference_start_s,
        t.duration_s(),
        t.max_velocity_fraction(&vmax)
    );
    assert!(t.reference_start_s > 0.2, "the approach takes time: {}", t.reference_start_s);
    assert!((t.duration_s() - t.reference_start_s - reference.duration_s()).abs() < 0.1);
    assert_eq!(t.samples[0].q_rad, q0);
    assert_eq!(t.samples[0].qdot_rad_s, JointVector::zeros());
    assert_eq!(t.samples.last().unwrap().qdot_rad_s, JointVector::zeros());
    assert!(t.max_velocity_fraction(&vmax) <= 0.9 + 1e-9);
    let (fk_points, _) = max_fk_errors(&chain, &reference, &t);
    assert!(fk_points < 1e-3, "after the approach: {} mm", fk_points * 1e3);
}

#[test]
fn an_unreachable_goal_is_an_error_not_a_trajectory() {
    let chain = Chain::motomini().unwrap();
    let mut path = paper_path();
    path.last_mut().unwrap().position_m.x += 2.0; // 2 m out: beyond the MotoMINI's reach
    let reference = Reference::from_path(&path, PERIOD_S).unwrap();
    let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
    let config = TrackerConfig { goal_timeout_s: 2.0, ..TrackerConfig::default() };
    let e = joint_trajectory(
        &ArmSetup::new(&chain, tool_down_rotation().matrix(), &limiter),
        &reference,
        &config,
        &paper_start_q(),
        PERIOD_S,
    )
    .unwrap_err();
    println!("{e}");
    // The tracker's goal timeout at a step, or the sample bound.
    assert!(
        matches!(e, AheadError::Step { source: TrackerError::Fault(_), .. } | AheadError::NotSettled { .. }),
        "{e:?}"
    );
    let text = e.to_string();
    assert!(text.contains("goal not reached") || text.contains("goal tolerance"), "{e}");
}

#[test]
fn allocations_do_not_grow_with_the_steps() {
    let q0 = paper_start_q();
    let before = allocations();
    let (_, _, t) = paper(&q0);
    let count = allocations() - before;
    let steps = t.unwrap().samples.len();
    println!("{count} allocations for {steps} points (chain, reference, limiter and output)");
    // Loading the path file and the URDF allocate; the loop must not add one per step.
    let before = allocations();
    let chain = Chain::motomini().unwrap();
    let reference = Reference::from_path(&paper_path(), PERIOD_S).unwrap();
    let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
    let config = TrackerConfig::default();
    let setup = allocations() - before;
    let before = allocations();
    let t = joint_trajectory(
        &ArmSetup::new(&chain, tool_down_rotation().matrix(), &limiter),
        &reference,
        &config,
        &q0,
        PERIOD_S,
    )
    .unwrap();
    let ahead = allocations() - before;
    println!("setup {setup} allocations; joint_trajectory {ahead} allocations for {} points", t.samples.len());
    assert!(t.samples.len() > 300);
    assert!(ahead < 32, "{ahead} allocations for {} points", t.samples.len());
}
