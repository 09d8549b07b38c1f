//! Numeric inverse kinematics: a pose target to joint positions inside the joint limits.
//!
//! Damped least-squares (Levenberg-Marquardt) iterations on the task error
//! `e = [p_d - p; orientation_error(R_d, R)]` (m, rad; base frame), using
//! [`Chain::forward_and_jacobian`] and [`super::dls::damped_least_squares`] (paper eq. 19):
//! `q <- clamp(q + J^T (J J^T + k^2 I)^-1 e)`. Every iterate is projected into the joint
//! limits, and a joint held at a limit by the projection is taken out of the next solve (its
//! Jacobian column zeroed) so the other joints make up for it. A step that does not reduce
//! `|e|` is rejected and the damping raised; an accepted one lowers it back towards
//! [`IkOptions::damping`]. If the seed leads nowhere, the search restarts from deterministic
//! spread-out configurations inside the limits ([`IkOptions::restarts`]).
//!
//! Fixed-size types only: no heap allocation per iteration (nor per call).

use nalgebra::{Vector3, Vector6};
use thiserror::Error;

use super::dls::{damped_least_squares, DlsError};
use super::{orientation_error, Chain, JointVector, Pose, DOF};

/// Settings of [`ik`]. `IkOptions::default()` suits the MotoMINI.
#[derive(Clone, Debug, PartialEq)]
pub struct IkOptions {
    /// Iterations allowed from each start (seed, then each restart).
    pub max_iterations: usize,
    /// Converged when `|p_d - p| <= position_tolerance_m` (m) ...
    pub position_tolerance_m: f64,
    /// ... and `|orientation_error| <= orientation_tolerance_rad` (rad).
    pub orientation_tolerance_rad: f64,
    /// Smallest damping k of the DLS step (eq. 19); raised automatically when a step fails.
    pub damping: f64,
    /// Largest change of any joint in one iteration (rad): keeps far-off targets from
    /// throwing the arm around the limits.
    pub max_step_rad: f64,
    /// Further starts, spread over the joint limits, tried when the seed does not converge.
    pub restarts: usize,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            max_iterations: 100,
            position_tolerance_m: 1e-6,
            orientation_tolerance_rad: 1e-6,
            damping: 1e-4,
            max_step_rad: 0.5,
            restarts: 30,
        }
    }
}

/// A converged IK solution.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    /// Joint positions (rad), chain order, inside the joint limits.
    pub q_rad: JointVector,
    /// Final `|p_d - p|` (m).
    pub position_error_m: f64,
    /// Final `|orientation_error|` (rad).
    pub orientation_error_rad: f64,
    /// Iterations used, all starts together.
    pub iterations: usize,
    /// 0 when found from the seed, otherwise the restart that found it.
    pub restart: usize,
}

/// Why [`ik`] found no solution.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum IkError {
    #[error("IK option `{field}`: {message}")]
    BadOption { field: &'static str, message: &'static str },

    #[error("IK {what} has a non-finite value")]
    NonFinite { what: &'static str },

    #[error(
        "IK target unreachable: position {target_m:?} m is {distance_m:.4} m from the first joint, \
         beyond the arm's reach of {reach_m:.4} m"
    )]
    Unreachable { target_m: [f64; 3], distance_m: f64, reach_m: f64 },

    #[error(
        "IK did not converge within the joint limits after {iterations} iterations ({starts} starts): \
         best residuals {position_error_m:.3e} m (tolerance {position_tolerance_m:.1e}) and \
         {orientation_error_rad:.3e} rad (tolerance {orientation_tolerance_rad:.1e}) at q = {best_q_rad:?} rad; \
         the target is out of the workspace for this orientation or needs joints outside their limits"
    )]
    NotConverged {
        iterations: usize,
        starts: usize,
        position_error_m: f64,
        orientation_error_rad: f64,
        position_tolerance_m: f64,
        orientation_tolerance_rad: f64,
        best_q_rad: [f64; DOF],
    },

    #[error("IK step: {0}")]
    Dls(#[from] DlsError),
}

fn check_options(o: &IkOptions) -> Result<(), IkError> {
    let bad = |field, message| Err(IkError::BadOption { field, message });
    if o.max_iterations == 0 {
        return bad("max_iterations", "must be at least 1");
    }
    if !(o.position_tolerance_m.is_finite() && o.position_tolerance_m > 0.0) {
        return bad("position_tolerance_m", "must be a finite length > 0 (m)");
    }
    if !(o.orientation_tolerance_rad.is_finite() && o.orientation_tolerance_rad > 0.0) {
        return bad("orientation_tolerance_rad", "must be a finite angle > 0 (rad)");
    }
    if !(o.damping.is_finite() && o.damping > 0.0) {
        return bad("damping", "must be finite and > 0");
    }
    if !(o.max_step_rad.is_finite() && o.max_step_rad > 0.0) {
        return bad("max_step_rad", "must be a finite angle > 0 (rad)");
    }
    Ok(())
}

/// Task error `[p_d - p; orientation_error(R_d, R)]` (m, rad; base frame).
#[inline]
fn task_error(target: &Pose, pose: &Pose) -> Vector6<f64> {
    let ep: Vector3<f64> = target.translation.vector - pose.translation.vector;
    let eo = orientation_error(&target.rotation, &pose.rotation);
    Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z)
}

#[inline]
fn norms(e: &Vector6<f64>) -> (f64, f64) {
    (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm())
}

#[inline]
fn clamp_to_limits(chain: &Chain, q: &mut JointVector) {
    for (qi, l) in q.iter_mut().zip(chain.limits().iter()) {
        *qi = qi.clamp(l.lower_rad, l.upper_rad);
    }
}

/// Deterministic, spread-out start `k` (k >= 1) inside the limits: a low-discrepancy
/// (additive recurrence) sequence over the joint box, pulled 5 % in from each limit.
fn restart_seed(chain: &Chain, k: usize) -> JointVector {
    // Fractional parts of k * alpha_i with alpha_i irrational (R6 sequence, Roberts 2018).
    const ALPHA: [f64; DOF] = [
        0.906_069_615_045_470_9,
        0.820_962_215_201_072_4,
        0.743_851_550_601_476_7,
        0.673_984_698_001_456_7,
        0.610_680_066_736_718_3,
        0.553_321_098_622_566_1,
    ];
    JointVector::from_fn(|i, _| {
        let l = &chain.limits()[i];
        let u = (0.5 + k as f64 * ALPHA[i]).fract();
        let span = l.upper_rad - l.lower_rad;
        l.lower_rad + span * (0.05 + 0.9 * u)
    })
}

/// Result of one start.
struct Attempt {
    q: JointVector,
    error: Vector6<f64>,
    iterations: usize,
    converged: bool,
}

fn solve_from(chain: &Chain, target: &Pose, seed: &JointVector, o: &IkOptions) -> Result<Attempt, IkError> {
    let mut q = *seed;
    clamp_to_limits(chain, &mut q);
    let limits = chain.limits();
    let (pose, mut jacobian) = chain.forward_and_jacobian(&q);
    let mut error = task_error(target, &pose);
    let mut cost = error.norm_squared();
    let mut damping = o.damping;
    let max_damping = 1e3;
    let converged = |e: &Vector6<f64>| {
        let (ep, eo) = norms(e);
        ep <= o.position_tolerance_m && eo <= o.orientation_tolerance_rad
    };
    for iteration in 0..o.max_iterations {
        if converged(&error) {
            return Ok(Attempt { q, error, iterations: iteration, converged: true });
        }
        // Joints held at a limit that the unconstrained step would push further out are left
        // out of the solve (column zeroed), so the others make up for them.
        let mut active = jacobian;
        let mut step = damped_least_squares(&active, damping, &error)?;
        let mut held = false;
        for i in 0..DOF {
            let l = &limits[i];
            if (q[i] <= l.lower_rad && step[i] < 0.0) || (q[i] >= l.upper_rad && step[i] > 0.0) {
                active.column_mut(i).fill(0.0);
                held = true;
            }
        }
        if held {
            step = damped_least_squares(&active, damping, &error)?;
        }
        let largest = step.amax();
        if largest > o.max_step_rad {
            step *= o.max_step_rad / largest;
        }
        let mut candidate = q + step;
        clamp_to_limits(chain, &mut candidate);
        let (candidate_pose, candidate_jacobian) = chain.forward_and_jacobian(&candidate);
        let candidate_error = task_error(target, &candidate_pose);
        let candidate_cost = candidate_error.norm_squared();
        if candidate_cost < cost {
            q = candidate;
            jacobian = candidate_jacobian;
            error = candidate_error;
            cost = candidate_cost;
            damping = (damping * 0.3).max(o.damping);
        } else {
            damping *= 10.0;
            if damping > max_damping {
                // No step of any length reduces the error: a local minimum (often at a limit).
                return Ok(Attempt { q, error, iterations: iteration + 1, converged: false });
            }
        }
    }
    let done = converged(&error);
    Ok(Attempt { q, error, iterations: o.max_iterations, converged: done })
}

/// Inverse kinematics: joint positions (rad, chain order, inside the joint limits) that put
/// the chain's tip at `target` (pose of the tip in the chain's base frame), searched from
/// `seed` (clamped into the limits first), then from [`IkOptions::restarts`] further starts.
///
/// Near the seed the answer is the solution the seed leads to (the same arm configuration
/// branch), which is what a trajectory start or a tracking reference wants.
///
/// Errors: bad options or non-finite input; [`IkError::Unreachable`] when the target position
/// is beyond the arm's reach ([`Chain::reach_bound`]); [`IkError::NotConverged`] with the best
/// residuals and configuration found otherwise.
pub fn ik(chain: &Chain, target: &Pose, seed: &JointVector, options: &IkOptions) -> Result<IkSolution, IkError> {
    check_options(options)?;
    if !seed.iter().all(|v| v.is_finite()) {
        return Err(IkError::NonFinite { what: "seed" });
    }
    if !(target.translation.vector.iter().all(|v| v.is_finite())
        && target.rotation.matrix().iter().all(|v| v.is_finite()))
    {
        return Err(IkError::NonFinite { what: "target pose" });
    }
    let (centre, reach) = chain.reach_bound();
    let distance = (target.translation.vector - centre).norm();
    if distance > reach + options.position_tolerance_m {
        let t = target.translation.vector;
        return Err(IkError::Unreachable { target_m: [t.x, t.y, t.z], distance_m: distance, reach_m: reach });
    }
    let mut iterations = 0;
    let mut best: Option<Attempt> = None;
    for start in 0..=options.restarts {
        let start_q = if start == 0 { *seed } else { restart_seed(chain, start) };
        let attempt = solve_from(chain, target, &start_q, options)?;
        iterations += attempt.iterations;
        if attempt.converged {
            let (ep, eo) = norms(&attempt.error);
            return Ok(IkSolution {
                q_rad: attempt.q,
                position_error_m: ep,
                orientation_error_rad: eo,
                iterations,
                restart: start,
            });
        }
        if best.as_ref().map_or(true, |b| attempt.error.norm_squared() < b.error.norm_squared()) {
            best = Some(attempt);
        }
    }
    let best = best.expect("at least one start");
    let (ep, eo) = norms(&best.error);
    Err(IkError::NotConverged {
        iterations,
        starts: options.restarts + 1,
        position_error_m: ep,
        orientation_error_rad: eo,
        position_tolerance_m: options.position_tolerance_m,
        orientation_tolerance_rad: options.orientation_tolerance_rad,
        best_q_rad: best.q.into(),
    })
}
