//! The whole-arm plan as written: the certified path resampled, its orientations unwrapped,
//! and every written segment checked again as the tracker moves it.

use nalgebra::{Rotation3, Vector3};

use crate::arm::validity::Invalid;
use crate::kinematics::JointVector;

use super::{Problem, WholeArmError, WholeArmPlan, WholeArmStats};

/// Samples of the output: every vertex of the certified path, and the segments between
/// subdivided evenly to at most `output_step_m` of tool motion (and `joint_step_max_rad`).
fn resample(problem: &Problem, path: &[JointVector]) -> Vec<JointVector> {
    let step = problem.options.output_step_m;
    let joint_step = problem.options.joint_step_max_rad;
    let mut out = Vec::with_capacity(path.len() * 2);
    let Some(first) = path.first() else { return out };
    out.push(*first);
    let mut p_prev = problem.tool_point(first);
    for w in path.windows(2) {
        let p_next = problem.tool_point(&w[1]);
        let dq = w[1] - w[0];
        let pieces = ((p_next - p_prev).norm() / step).max(dq.amax() / joint_step).ceil().max(1.0) as usize;
        for k in 1..=pieces {
            let s = k as f64 / pieces as f64;
            out.push(if k == pieces { w[1] } else { w[0] + s * dq });
        }
        p_prev = p_next;
    }
    // Drop repeated configurations (zero-length moves).
    out.dedup_by(|b, a| (*b - *a).amax() < 1e-12);
    out
}

/// fixed-axis roll, pitch, yaw of `r`, each within π of `previous` (continuous columns).
fn unwrapped_rpy(r: &Rotation3<f64>, previous: Option<&Vector3<f64>>) -> Vector3<f64> {
    let (roll, pitch, yaw) = r.euler_angles();
    let mut rpy = Vector3::new(roll, pitch, yaw);
    if let Some(prev) = previous {
        for i in [0, 2] {
            let tau = std::f64::consts::TAU;
            rpy[i] += tau * ((prev[i] - rpy[i]) / tau).round();
        }
    }
    rpy
}

pub(super) fn output(
    problem: &Problem,
    path: &[JointVector],
    stats: WholeArmStats,
) -> Result<WholeArmPlan, WholeArmError> {
    let scene = problem.scene;
    let samples = resample(problem, path);
    // Every written segment as the tracker moves it (the tool line from one point to the next);
    // one that fails is split on the joint line (the tool line then follows it closer).
    let mut q_rad = Vec::with_capacity(samples.len() + 8);
    let mut segment_clearance_m = Vec::with_capacity(samples.len());
    let mut stats = stats;
    q_rad.push(samples[0]);
    for (segment, w) in samples.windows(2).enumerate() {
        let before = q_rad.len();
        certify_written(problem, &w[0], &w[1], REPAIR_SPLITS, &mut q_rad, &mut segment_clearance_m)
            .map_err(|why| WholeArmError::Uncertified { segment, reason: problem.validity.explain(&why) })?;
        if q_rad.len() > before + 1 {
            stats.repaired_segments += 1;
        }
    }
    let chain = problem.chain();
    let mut positions_m = Vec::with_capacity(q_rad.len());
    let mut rpy_rad: Vec<Vector3<f64>> = Vec::with_capacity(q_rad.len());
    let mut max_tilt_rad: f64 = 0.0;
    let mut max_change: f64 = 0.0;
    let mut rotations = Vec::with_capacity(q_rad.len());
    for q in &q_rad {
        let pose = chain.forward(q);
        positions_m.push(pose.translation.vector);
        let rpy = unwrapped_rpy(&pose.rotation, rpy_rad.last());
        rpy_rad.push(rpy);
        max_tilt_rad = max_tilt_rad.max(problem.constraint.tilt_rad(&pose.rotation));
        max_change = max_change.max(pose.rotation.angle_to(&problem.constraint.nominal));
        rotations.push(pose.rotation);
    }
    // Δt: the move to the next sample at the modified attraction's speed (eq. 3), or at
    // `tool_angular_speed_rad_s` where the orientation turns faster.
    let m = &scene.modified;
    let mut dt_s = Vec::with_capacity(q_rad.len());
    for i in 0..q_rad.len().saturating_sub(1) {
        let d_goal = (positions_m[i] - scene.goal_m).norm();
        let speed = m.k_att * m.alpha * (m.alpha * d_goal).exp();
        let linear = (positions_m[i + 1] - positions_m[i]).norm() / speed;
        let angular = rotations[i + 1].angle_to(&rotations[i]) / problem.options.tool_angular_speed_rad_s;
        dt_s.push(linear.max(angular).max(MIN_DT_S));
    }
    let last = dt_s.last().copied().unwrap_or(MIN_DT_S);
    dt_s.push(last);
    Ok(WholeArmPlan {
        q_rad,
        positions_m,
        rpy_rad,
        dt_s,
        segment_clearance_m,
        max_tilt_rad,
        max_orientation_change_rad: max_change,
        stats,
    })
}

/// Smallest Δt of a sample (s).
pub const MIN_DT_S: f64 = 1e-3;
/// Halvings of a written segment whose tool line fails the check before the plan is refused.
pub const REPAIR_SPLITS: usize = 3;

/// Checks the written segment a -> b as the tracker moves it ([`Validity::check_segment`]) and
/// pushes b (and the split points before it, if it had to be split) onto `out`.
///
/// [`Validity::check_segment`]: crate::arm::validity::Validity::check_segment
fn certify_written(
    problem: &Problem,
    a: &JointVector,
    b: &JointVector,
    splits: usize,
    out: &mut Vec<JointVector>,
    clearance: &mut Vec<f64>,
) -> Result<(), Invalid> {
    match problem.validity.check_segment(a, b) {
        Ok(r) => {
            out.push(*b);
            clearance.push(r.clearance_m);
            Ok(())
        }
        Err(e) if splits == 0 => Err(e),
        Err(_) => {
            let mid = a + 0.5 * (b - a);
            problem.check(a, &mid)?;
            certify_written(problem, a, &mid, splits - 1, out, clearance)?;
            certify_written(problem, &mid, b, splits - 1, out, clearance)
        }
    }
}
