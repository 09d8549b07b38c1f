//! Re-timing along the path for the joint speed limits: where the data file's `dt` ask for
//! more than the joint speed limits allow, the reference is slowed along its own geometry
//! instead of being cut short by the loop's velocity scaling (which lets the reference clock
//! run on, so the tool would chase it across the corners).
//!
//! [`follow_joint_speeds`]: the path points' moves are stretched, each by the largest joint
//! speed ratio `max_j |Δq_j| / (v_max_j period)` of the sample intervals on it (a small reserve
//! above), the reference rebuilt ([`Reference::from_path`], which keeps every path point
//! within [`crate::reference::CHORD_TOLERANCE_M`] of its samples) and checked again
//! ([`feasibility::check`]: IK, joint limits, continuity, singularities), until every interval
//! is within the limits. The arrival delay is exact: the new duration less the data file's Σ dt.
//! A path that does not settle within [`MAX_ROUNDS`] rounds is refused naming the line.

use nalgebra::{UnitQuaternion, Vector3};
use thiserror::Error;

use crate::arm::feasibility::{self, ArmSetup, Feasibility, FeasibilityOptions, Infeasible};
use crate::datafile::PathPoint;
use crate::kinematics::{JointVector, DOF};
use crate::reference::{Reference, ReferenceError};

/// Rounds of stretching before a path is refused.
pub const MAX_ROUNDS: usize = 8;
/// Each stretched move is made this much slower than its ratio asks (a reserve for the
/// re-sampling, which moves the samples along the path).
pub const STRETCH_RESERVE: f64 = 1.02;

/// A reference within the joint speed limits.
#[derive(Clone, Debug)]
pub struct Retimed {
    pub reference: Reference,
    /// The feasibility pass on it (every interval within the speed limits).
    pub feasibility: Feasibility,
    /// The data file's planned time Σ dt (s).
    pub planned_s: f64,
    /// Stretching rounds used (0: the path was within the limits as planned).
    pub rounds: usize,
}

impl Retimed {
    /// How much later than the data file's plan the reference arrives (s), exactly: geometry
    /// ([`Reference::from_path`]) and joint speeds together.
    pub fn delay_s(&self) -> f64 {
        self.reference.duration_s() - self.planned_s
    }
}

/// Why no reference within the speed limits was found.
#[derive(Debug, Error)]
pub enum RetimeError {
    #[error("{0}")]
    Reference(#[from] ReferenceError),
    #[error("{0}")]
    Infeasible(Box<Infeasible>),
    #[error("line {line}: re-timed {rounds} times for the joint speed limits, joint `{joint}` still needs {ratio:.3} times its limit: refused")]
    NotSettled { line: usize, joint: String, ratio: f64, rounds: usize },
}

/// The path points of a reference message: positions (m), planned times of the points (s from
/// the start, increasing from 0) and, with an orientation track, the points' rotations. The
/// last point's `dt` (which times no move) is `period_s`.
pub fn path_points_from(
    positions_m: &[Vector3<f64>],
    times_s: &[f64],
    rotations: Option<&[UnitQuaternion<f64>]>,
    period_s: f64,
) -> Vec<PathPoint> {
    positions_m
        .iter()
        .enumerate()
        .map(|(i, p)| PathPoint {
            position_m: *p,
            rpy_rad: rotations.and_then(|r| r.get(i)).map(|q| {
                let (r, p, y) = q.euler_angles();
                Vector3::new(r, p, y)
            }),
            dt_s: match (times_s.get(i), times_s.get(i + 1)) {
                (Some(a), Some(b)) => b - a,
                _ => period_s,
            },
        })
        .collect()
}

/// Joint speed ratio of each sample interval k-1 -> k (index k, 0 for k = 0) of the joint path
/// `q_rad` (one configuration a sample `period_s` apart) against `vmax_rad_s`: (ratio, joint).
fn interval_ratios(q_rad: &[JointVector], vmax_rad_s: &JointVector, period_s: f64) -> Vec<(f64, usize)> {
    let mut out = vec![(0.0, 0); q_rad.len()];
    for k in 1..q_rad.len() {
        let dq = q_rad[k] - q_rad[k - 1];
        out[k] = (0..DOF).map(|j| (dq[j].abs() / (vmax_rad_s[j] * period_s), j)).fold((0.0, 0), |best, c| {
            if c.0 > best.0 {
                c
            } else {
                best
            }
        });
    }
    out
}

/// The reference of `points` (data-file `lines`, sampled every `period_s`) re-timed along the
/// path until the feasibility pass on `arm` from `q_arm_rad` finds every sample interval
/// within the joint speed limits of the arm's limiter (module doc).
pub fn follow_joint_speeds(
    arm: &ArmSetup,
    points: &[PathPoint],
    lines: &[usize],
    period_s: f64,
    q_arm_rad: &JointVector,
    options: &FeasibilityOptions,
) -> Result<Retimed, RetimeError> {
    let planned_s: f64 = points[..points.len().saturating_sub(1)].iter().map(|p| p.dt_s).sum();
    let vmax = *arm.limiter.velocity_limits_rad_s();
    let mut pts = points.to_vec();
    let build = |pts: &[PathPoint]| -> Result<Reference, ReferenceError> {
        let r = Reference::from_path(pts, period_s)?;
        if lines.is_empty() {
            Ok(r)
        } else {
            r.with_source_lines(lines)
        }
    };
    let mut reference = build(&pts)?;
    let mut worst = (0.0, 0, 0usize);
    for rounds in 0..=MAX_ROUNDS {
        let f = feasibility::check(arm, &reference, q_arm_rad, options)
            .map_err(|e| RetimeError::Infeasible(Box::new(e)))?;
        if f.worst_speed_ratio <= 1.0 {
            return Ok(Retimed { reference, feasibility: f, planned_s, rounds });
        }
        if rounds == MAX_ROUNDS {
            break;
        }
        // Stretch each move by the worst ratio of the intervals that overlap it.
        let times = reference.path_times_s().to_vec();
        let moves = pts.len().saturating_sub(1);
        let segment_of = |t: f64| times.partition_point(|&x| x <= t).saturating_sub(1).min(moves.saturating_sub(1));
        let mut factor = vec![1.0f64; moves];
        let samples = reference.samples();
        worst = (0.0, 0, 0);
        for (k, &(ratio, joint)) in interval_ratios(&f.q_rad, &vmax, period_s).iter().enumerate() {
            if ratio <= 1.0 {
                continue;
            }
            if ratio > worst.0 {
                worst = (ratio, joint, k);
            }
            let (a, b) = (segment_of(samples[k - 1].time_s), segment_of(samples[k].time_s - 1e-12));
            for fi in &mut factor[a..=b.max(a)] {
                *fi = fi.max(ratio * STRETCH_RESERVE);
            }
        }
        for (p, fi) in pts.iter_mut().zip(&factor) {
            p.dt_s *= fi;
        }
        reference = build(&pts)?;
    }
    let line = reference.source_of(reference.samples()[worst.2.min(reference.samples().len() - 1)].time_s);
    Err(RetimeError::NotSettled {
        line: line.map(|s| s.to_line).unwrap_or(0),
        joint: arm.chain.joint_names()[worst.1].to_string(),
        ratio: worst.0,
        rounds: MAX_ROUNDS,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::tracker_fixture::{pt, setup};

    #[test]
    fn a_path_too_fast_for_the_joints_is_slowed_along_itself_with_the_exact_delay() {
        let (chain, limiter, rd, q) = setup();
        // The paper's start to a point 0.3 m away, then back part way, in 0.1 s each.
        let points = [pt(0.207, 0.1, 0.015, 0.1), pt(0.1, -0.15, 0.015, 0.1), pt(0.15, -0.1, 0.05, 0.1)];
        let plain = feasibility::check(
            &ArmSetup::new(&chain, &rd, &limiter),
            &Reference::from_path(&points, 0.025).unwrap(),
            &q,
            &FeasibilityOptions::default(),
        )
        .unwrap();
        assert!(plain.worst_speed_ratio > 2.0, "{}", plain.worst_speed_ratio);
        let r = follow_joint_speeds(
            &ArmSetup::new(&chain, &rd, &limiter),
            &points,
            &[1, 2, 3],
            0.025,
            &q,
            &FeasibilityOptions::default(),
        )
        .unwrap();
        assert!(r.rounds >= 1);
        assert!(r.feasibility.worst_speed_ratio <= 1.0, "{}", r.feasibility.worst_speed_ratio);
        assert!((r.planned_s - 0.2).abs() < 1e-12);
        assert!((r.delay_s() - (r.reference.duration_s() - 0.2)).abs() < 1e-12 && r.delay_s() > 0.2);
        // Along the path: every path point is still a sample of (or within the tolerance of)
        // the reference, the corner included.
        let corner = points[1].position_m;
        let nearest =
            r.reference.samples().iter().map(|s| (s.position_m - corner).norm()).fold(f64::INFINITY, f64::min);
        assert!(nearest < 0.0105, "{nearest}");
        assert!(r.reference.chord_deviation(&points).max_m <= crate::reference::CHORD_TOLERANCE_M);
    }

    #[test]
    fn a_path_within_the_limits_is_not_changed() {
        let (chain, limiter, rd, q) = setup();
        let points = [pt(0.207, 0.1, 0.015, 2.0), pt(0.2, 0.05, 0.015, 1.0)];
        let r = follow_joint_speeds(
            &ArmSetup::new(&chain, &rd, &limiter),
            &points,
            &[],
            0.025,
            &q,
            &FeasibilityOptions::default(),
        )
        .unwrap();
        assert_eq!(r.rounds, 0);
        assert_eq!(r.delay_s(), 0.0);
        assert_eq!(r.reference, Reference::from_path(&points, 0.025).unwrap());
    }

    #[test]
    fn message_path_points_round_trip() {
        let q = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        let pts = path_points_from(
            &[Vector3::new(0.1, 0.0, 0.0), Vector3::new(0.2, 0.0, 0.0)],
            &[0.0, 0.5],
            Some(&[q, q]),
            0.025,
        );
        assert_eq!(pts[0].dt_s, 0.5);
        assert_eq!(pts[1].dt_s, 0.025);
        let rpy = pts[0].rpy_rad.unwrap();
        assert!((UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z).angle_to(&q)) < 1e-12);
    }
}
