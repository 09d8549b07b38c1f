//! The closed-loop differential inverse kinematics law (paper section IV.D).
//!
//! Task error `e = [p_d - p; e_o]` (eq. 22, with the orientation error `e_o` of
//! [`crate::kinematics::orientation_error`]), task velocity `v = f v_d + K e` with `f` the
//! feedforward switch (the paper's eq. 23 is `f = 0`: `q_dot = J* K e`), joint velocity
//! `q_dot = J*(q) v` with the damped least-squares inverse `J* = J^T (J J^T + k^2 I)^-1`
//! (eq. 19, [`crate::kinematics::damped_least_squares`]), and the step `q_{k+1} = q_k + q_dot Δt`
//! (eqs. 20, 21). All fixed-size, no allocation.

use nalgebra::{Matrix3, Vector3, Vector6};
use thiserror::Error;

use crate::kinematics::{damped_least_squares, DlsError};
use crate::kinematics::{Jacobian, JointVector, Pose};

/// Gain K (1/s, the same on all six task axes), damping k, and the feedforward switch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// K of eq. 23 (1/s): rate at which the task error converges.
    pub gain: f64,
    /// k of eq. 19 (the damping away from singularities; grows near one, see `singularity`).
    pub damping: f64,
    /// Add the reference velocity v_d to K e (true), or use the paper's eq. 23 as printed (false).
    pub feedforward: bool,
}

/// The paper's two tuning cases (section V.C).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// K = 2.0, k = 0.05 (Fig. 14).
    Slow,
    /// K = 3.25, k = 0.05 (Fig. 15).
    Fast,
}

/// A bad gain, damping or preset name.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum GainsError {
    #[error("gain {0} must be finite and > 0 (1/s)")]
    Gain(f64),
    #[error("damping {0} must be finite and >= 0")]
    Damping(f64),
    #[error("unknown preset `{0}`: expected `slow`, `fast` or `custom`")]
    Preset(String),
}

impl Preset {
    /// `slow` or `fast`; `custom` (or any other name) is not a preset.
    pub fn from_name(name: &str) -> Result<Preset, GainsError> {
        match name {
            "slow" => Ok(Preset::Slow),
            "fast" => Ok(Preset::Fast),
            other => Err(GainsError::Preset(other.to_string())),
        }
    }

    /// The preset's gains, with feedforward on (this project's default).
    pub fn gains(self) -> Gains {
        match self {
            Preset::Slow => Gains { gain: 2.0, damping: 0.05, feedforward: true },
            Preset::Fast => Gains { gain: 3.25, damping: 0.05, feedforward: true },
        }
    }
}

impl Gains {
    /// Checks K > 0 and k >= 0, both finite.
    pub fn validate(&self) -> Result<(), GainsError> {
        if !(self.gain.is_finite() && self.gain > 0.0) {
            return Err(GainsError::Gain(self.gain));
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err(GainsError::Damping(self.damping));
        }
        Ok(())
    }
}

/// Task error `e = [p_d - p; e_o]` (m; rad), base frame (eq. 22 plus orientation).
#[inline]
pub fn task_error(position_desired_m: &Vector3<f64>, rotation_desired: &Matrix3<f64>, pose: &Pose) -> Vector6<f64> {
    let ep = position_desired_m - pose.translation.vector;
    let eo = crate::kinematics::orientation_error(rotation_desired, &pose.rotation);
    Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z)
}

/// Task velocity `f v_d + K e`, with the feedback part `K e` capped to `max_correction`
/// (m/s on the linear part, rad/s on the angular part: a far start or a large disturbance is
/// closed at a bounded speed instead of a jump).
#[inline]
pub fn task_velocity(
    gains: &Gains,
    velocity_desired: &Vector6<f64>,
    error: &Vector6<f64>,
    max_correction: (f64, f64),
) -> Vector6<f64> {
    let mut feedback = error * gains.gain;
    cap_norm(&mut feedback, 0, max_correction.0);
    cap_norm(&mut feedback, 3, max_correction.1);
    if gains.feedforward {
        feedback + velocity_desired
    } else {
        feedback
    }
}

/// Damped least squares (eq. 19) with `refinement` steps of iterative refinement:
/// `q_dot <- q_dot + J* (v - J q_dot)`. Each step shrinks the damping's bias on a direction of
/// singular value σ by the factor `k^2 / (σ^2 + k^2)` (with k = 0.05 and σ = 0.09, a typical
/// MotoMINI value, plain DLS delivers only 76 % of the commanded speed; one step 94 %, two
/// 99 %), while `|q_dot| <= (refinement + 1) |v| / 2k` stays bounded. Where σ is close to k the
/// bias remains large: at σ = 0.03 (near the MotoMINI's wrist singularity) two steps deliver
/// 60 %, four 79 %. The loop refines with `TrackerConfig::dls_refinement` steps everywhere; near
/// singularities the rule's growing damping bounds the step.
pub fn dls_refined(
    jacobian: &Jacobian,
    damping: f64,
    twist: &Vector6<f64>,
    refinement: usize,
) -> Result<JointVector, DlsError> {
    let mut qdot = damped_least_squares(jacobian, damping, twist)?;
    for _ in 0..refinement {
        let residual = twist - jacobian * qdot;
        qdot += damped_least_squares(jacobian, damping, &residual)?;
    }
    Ok(qdot)
}

fn cap_norm(v: &mut Vector6<f64>, start: usize, max: f64) {
    let n = v.fixed_rows::<3>(start).norm();
    if n > max && n > 0.0 {
        v.fixed_rows_mut::<3>(start).scale_mut(max / n);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Chain;

    #[test]
    fn refinement_removes_the_damping_bias_away_from_singularities() {
        let chain = Chain::motomini().unwrap();
        let j = chain.jacobian(&JointVector::new(0.2, 0.3, 0.1, 0.4, 1.0, 0.2));
        let v = Vector6::new(0.05, -0.03, 0.02, 0.0, 0.0, 0.0);
        let miss = |n| (j * dls_refined(&j, 0.05, &v, n).unwrap() - v).norm() / v.norm();
        assert!(miss(0) > 0.05, "plain DLS misses by {}", miss(0));
        assert!(miss(1) < miss(0) * 0.5);
        assert!(miss(2) < 0.03 && miss(2) < miss(1) * 0.5, "two steps miss by {}", miss(2));
        // At a wrist singularity the step stays bounded by (n + 1) |v| / 2k.
        let js = chain.jacobian(&JointVector::new(0.0, 0.2, 0.1, 0.3, std::f64::consts::FRAC_PI_2, 0.0));
        let w = Vector6::new(0.0, 0.0, 0.0, 0.3, 0.2, 0.1);
        assert!(dls_refined(&js, 0.05, &w, 2).unwrap().norm() <= 3.0 * w.norm() / 0.1 + 1e-9);
    }

    #[test]
    fn presets_are_the_papers() {
        assert_eq!(Preset::from_name("slow").unwrap().gains(), Gains { gain: 2.0, damping: 0.05, feedforward: true });
        assert_eq!(Preset::from_name("fast").unwrap().gains().gain, 3.25);
        assert_eq!(Preset::from_name("quick"), Err(GainsError::Preset("quick".into())));
        assert_eq!(Gains { gain: 0.0, damping: 0.05, feedforward: true }.validate(), Err(GainsError::Gain(0.0)));
        assert_eq!(Gains { gain: 1.0, damping: -1.0, feedforward: true }.validate(), Err(GainsError::Damping(-1.0)));
    }

    #[test]
    fn feedforward_switch_and_cap() {
        let g = Gains { gain: 2.0, damping: 0.05, feedforward: false };
        let vd = Vector6::new(0.1, 0.0, 0.0, 0.0, 0.0, 0.0);
        let e = Vector6::new(0.0, 0.01, 0.0, 0.0, 0.0, 0.1);
        let v = task_velocity(&g, &vd, &e, (1.0, 1.0));
        assert!((v - Vector6::new(0.0, 0.02, 0.0, 0.0, 0.0, 0.2)).norm() < 1e-12);
        let v = task_velocity(&Gains { feedforward: true, ..g }, &vd, &e, (1.0, 1.0));
        assert!((v - Vector6::new(0.1, 0.02, 0.0, 0.0, 0.0, 0.2)).norm() < 1e-12);
        let v = task_velocity(&g, &vd, &Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0), (0.05, 1.0));
        assert!((v.x - 0.05).abs() < 1e-12);
    }

    /// Eq. 21/23 iterated on the model converges to a reachable pose (position and orientation).
    #[test]
    fn closed_loop_iteration_converges_to_a_reachable_pose() {
        let chain = Chain::motomini().unwrap();
        let q_goal = JointVector::new(0.3, 0.2, 0.1, 0.2, 1.2, -0.4);
        let goal = chain.forward(&q_goal);
        let r_d = *goal.rotation.matrix();
        let g = Preset::Fast.gains();
        let mut q = JointVector::new(0.0, 0.0, 0.0, 0.0, 0.3, 0.0);
        let dt = 0.025;
        let first = task_error(&goal.translation.vector, &r_d, &chain.forward(&q)).norm();
        for _ in 0..1200 {
            let (pose, j) = chain.forward_and_jacobian(&q);
            let e = task_error(&goal.translation.vector, &r_d, &pose);
            let v = task_velocity(&g, &Vector6::zeros(), &e, (1.0, 3.0));
            q += damped_least_squares(&j, g.damping, &v).unwrap() * dt;
        }
        let e = task_error(&goal.translation.vector, &r_d, &chain.forward(&q));
        assert!(first > 0.1, "start error {first}");
        assert!(e.fixed_rows::<3>(0).norm() < 1e-5 && e.fixed_rows::<3>(3).norm() < 1e-4, "error {e}");
    }
}
