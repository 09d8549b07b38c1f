//! The tracking loop's own cost per control cycle (Tracker::step: delay estimate every 4th
//! cycle, Smith prediction, FK + Jacobian, sigma_min, refined DLS, limits), on the paper's
//! modified-APF path against the simulated delayed plant, and its parts.
//!
//! Run: `motomini_cargo bench --bench dik` (after `source scripts/env.sh`).
//! The node's own measurement on the live mock (wall time per cycle, period jitter) is logged
//! at the end of every run and quoted in the README.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use motomini_dik::datafile;
use motomini_dik::dik::latency::{DelayEstimator, EstimatorConfig};
use motomini_dik::dik::law::dls_refined;
use motomini_dik::dik::sim::DelayedPlant;
use motomini_dik::dik::singularity::smallest_singular_value;
use motomini_dik::dik::stream::PointClock;
use motomini_dik::dik::{JointLimiter, Phase, Tracker, TrackerConfig};
use motomini_dik::kinematics::{ik, tool_down_pose, tool_down_rotation, Chain, IkOptions, JointVector};
use motomini_dik::reference::Reference;
use nalgebra::Vector6;

fn tracker_and_plant() -> (Tracker, DelayedPlant, PointClock) {
    let chain = Chain::motomini().unwrap();
    let path = datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_path_modified.txt")).unwrap();
    let q0 = ik(&chain, &tool_down_pose(&path[0].position_m), &JointVector::new(0.4, 0.3, -0.3, 0.0, -0.3, 0.4), &IkOptions::default()).unwrap().q_rad;
    let reference = Reference::from_path(&path, 0.025).unwrap();
    let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
    let mut tracker = Tracker::new(chain, reference, *tool_down_rotation().matrix(), limiter, TrackerConfig::default()).unwrap();
    let mut plant = DelayedPlant::new(q0, 0.18);
    plant.servo_lag_s = 0.02;
    let mut clock = PointClock::new(0.05, 0.5).unwrap();
    tracker.on_measurement(0.0, &q0);
    plant.command(0.0, clock.start(0.0), &tracker.begin(0.0).unwrap());
    (tracker, plant, clock)
}

fn bench(c: &mut Criterion) {
    // One whole cycle, on the move: the bench runs the path in a loop (restarting at the goal).
    c.bench_function("tracker_step_paper_path", |b| {
        let (mut tracker, mut plant, mut clock) = tracker_and_plant();
        let mut t = 0.0;
        b.iter(|| {
            t += 0.025;
            plant.advance(t);
            tracker.on_measurement(t - 0.003, &plant.measure());
            let (tfs, dt) = clock.next(t).unwrap();
            let cycle = black_box(tracker.step(t, dt).unwrap());
            plant.command(t, tfs, &cycle.q_rad);
            if tracker.phase() == Phase::Done {
                (tracker, plant, clock) = tracker_and_plant();
                t = 0.0;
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
