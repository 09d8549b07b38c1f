//! Degenerate paths end (issue 12, row 3): a one-point data file or a path of 0.1 mm used to
//! leave the streaming tracker holding forever with `latency_compensation: auto` (the reference
//! clock waited for a motion onset that never came). The tracker now leaves Track on the
//! command timeline too, and Hold's timeout runs on it, so every run reaches Done or a fault.
//! (The node ends such a path at once, before robot_enable, when the arm is already there:
//! test/e2e_refuse_degenerate.test.)

mod common;

use common::{auto_config, q_at, simulate_path};
use motomini_dik::datafile::PathPoint;
use motomini_dik::dik::{LatencyMode, TrackerConfig};
use nalgebra::Vector3;

fn pt(p: Vector3<f64>, dt_s: f64) -> PathPoint {
    PathPoint { position_m: p, rpy_rad: None, dt_s }
}

const START: Vector3<f64> = Vector3::new(0.207, 0.1, 0.015);

#[test]
fn a_one_point_path_at_the_arm_ends_with_auto_latency() {
    let r = simulate_path(&[pt(START, 0.5)], auto_config(), q_at(&START), 0.2, 0.02, 0.0, 20.0);
    assert!(r.done, "the run never ended");
    assert!(r.final_error_m < 0.0002, "{}", r.final_error_m);
}

#[test]
fn a_path_of_a_tenth_of_a_millimetre_ends_with_auto_latency() {
    let path = [pt(START, 0.5), pt(START + Vector3::new(0.0001, 0.0, 0.0), 0.5)];
    let r = simulate_path(&path, auto_config(), q_at(&START), 0.2, 0.02, 0.0, 20.0);
    assert!(r.done, "the run never ended");
    assert!(r.final_error_m < 0.0002, "{}", r.final_error_m);
}

#[test]
fn a_one_point_path_away_from_the_arm_is_approached_and_ends() {
    let q0 = q_at(&(START + Vector3::new(0.0, 0.005, 0.0)));
    for latency in [LatencyMode::Auto { prior_s: 0.2 }, LatencyMode::Off] {
        let r = simulate_path(
            &[pt(START, 0.5)],
            TrackerConfig { latency, ..TrackerConfig::default() },
            q0,
            0.2,
            0.02,
            0.0,
            20.0,
        );
        assert!(r.done, "{latency:?}: the run never ended");
        assert!(r.final_error_m < 0.0002, "{latency:?}: {}", r.final_error_m);
    }
}
