//! The tracking loop's own cost per control cycle (the node's streaming session,
//! `StreamingSession::cycle`: the stop rules, then Tracker::step: delay estimate every 4th
//! cycle, Smith prediction, FK + Jacobian, sigma_min, refined DLS, limits; the point streamed
//! and the run's figures recorded), on the paper's modified-APF path against the simulated
//! driver with the delayed plant, and its parts.
//!
//! Run: `motomini_cargo bench --bench dik` (after `source scripts/env.sh`).
//! The node's own measurement on the live mock (wall time per cycle, period jitter) is logged
//! at the end of every run and quoted in the README.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::arm::singularity::smallest_singular_value;
use motomini_dik::datafile;
use motomini_dik::dik::law::latency::{DelayEstimator, EstimatorConfig};
use motomini_dik::dik::law::task::dls_refined;
use motomini_dik::dik::modes::session::{SessionConfig, SessionStep, StreamingSession};
use motomini_dik::dik::{Tracker, TrackerConfig};
use motomini_dik::kinematics::{ik, tool_down_pose, tool_down_rotation, Chain, IkOptions, JointVector};
use motomini_dik::reference::Reference;
use motomini_dik::sim::{DelayedPlant, SimDriver};
use nalgebra::Vector6;

/// A session on the paper path with its first cycle done (the stream open at the arm's
/// position), and the simulated driver.
fn session_and_driver() -> (StreamingSession, SimDriver<DelayedPlant>) {
    let chain = Chain::motomini().unwrap();
    let path = datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_path_modified.txt")).unwrap();
    let q0 = ik(
        &chain,
        &tool_down_pose(&path[0].position_m),
        &JointVector::new(0.4, 0.3, -0.3, 0.0, -0.3, 0.4),
        &IkOptions::default(),
    )
    .unwrap()
    .q_rad;
    let reference = Reference::from_path(&path, 0.025).unwrap();
    let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
    let tracker =
        Tracker::new(chain, reference, *tool_down_rotation().matrix(), limiter, TrackerConfig::default()).unwrap();
    let mut session =
        StreamingSession::new(tracker, SessionConfig { exit_when_done: true, ..SessionConfig::default() }).unwrap();
    let mut plant = DelayedPlant::new(q0, 0.18);
    plant.servo_lag_s = 0.02;
    let mut driver = SimDriver::new(plant);
    driver.keep_log = false;
    driver.tick(0.0);
    assert!(matches!(session.cycle(0.0, &mut driver), SessionStep::Continue(_)) && driver.is_streaming());
    (session, driver)
}

fn bench(c: &mut Criterion) {
    // One whole cycle, on the move: the bench runs the path in a loop (restarting at the goal).
    c.bench_function("tracker_step_paper_path", |b| {
        let (mut session, mut driver) = session_and_driver();
        let mut t = 0.0;
        b.iter(|| {
            t += 0.025;
            driver.tick(t);
            match black_box(session.cycle(t, &mut driver)) {
                SessionStep::Continue(_) => {}
                SessionStep::Done(_) => {
                    (session, driver) = session_and_driver();
                    t = 0.0;
                }
                SessionStep::Stopped(stop) => panic!("{}", stop.why),
            }
        })
    });

    let chain = Chain::motomini().unwrap();
    let q = JointVector::new(0.45, 0.46, -0.13, 0.0, 0.6, -0.45);
    let j = chain.jacobian(&q);
    let v = Vector6::new(0.05, -0.02, 0.01, 0.0, 0.0, 0.0);
    c.bench_function("smallest_singular_value", |b| b.iter(|| black_box(smallest_singular_value(black_box(&j)))));
    c.bench_function("dls_refined_2", |b| b.iter(|| black_box(dls_refined(black_box(&j), 0.05, &v, 2).unwrap())));

    // The delay estimate alone (121 candidate delays over a 2 s window), on a full history.
    let mut est = DelayEstimator::new(EstimatorConfig::default());
    for k in 0..400 {
        let t = k as f64 * 0.025;
        est.record_command(t, &JointVector::repeat((0.5 * t).sin()));
        est.record_measurement(t, &JointVector::repeat((0.5 * (t - 0.2)).sin()));
    }
    c.bench_function("delay_estimate_update", |b| b.iter(|| black_box(est.update())));
}

criterion_group!(benches, bench);
criterion_main!(benches);
