//! The tracker fixture the feasibility pass's and the re-timing's tests share (unit tests in
//! `core/src/dik` include this file through `arm::tracker_fixture`, integration tests with
//! `#[path]`): the MotoMINI, the trajectory node's joint limiter (speed scale 0.9, margin
//! 0.01 rad, acceleration 10 rad/s²), the tool held down, and the mock's start configuration
//! (the paper's start, tool down: [`motomini_dik::robot::paper_start_q`]).
#![allow(dead_code)]

use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::datafile::PathPoint;
use motomini_dik::kinematics::{tool_down_rotation, Chain, JointVector};
use nalgebra::{Matrix3, Vector3};

/// (chain, limiter, held tool orientation, start configuration).
pub fn setup() -> (Chain, JointLimiter, Matrix3<f64>, JointVector) {
    let chain = Chain::motomini().unwrap();
    let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
    (chain, limiter, *tool_down_rotation().matrix(), motomini_dik::robot::paper_start_q())
}

/// A data-file point at (x, y, z) m without rpy columns, `dt_s` to the next.
pub fn pt(x: f64, y: f64, z: f64, dt_s: f64) -> PathPoint {
    PathPoint { position_m: Vector3::new(x, y, z), rpy_rad: None, dt_s }
}
