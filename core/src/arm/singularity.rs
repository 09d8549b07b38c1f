//! Singularity handling on the smallest singular value σ of the 6x6 Jacobian.
//!
//! The rule (stated once, used by the loop and the tests):
//! - σ >= `warn`: the configured damping k (eq. 19), no slow-down.
//! - σ < `warn`: variable damping (Nakamura & Hanafusa / Chiaverini),
//!   `k^2 = k0^2 + (1 - (σ / warn)^2) k_max^2`: it grows smoothly from k0 at `warn` to
//!   `sqrt(k0^2 + k_max^2)` at σ = 0, so the joint velocity stays bounded (`|q_dot| <= |v| / 2k`)
//!   and the motion slows; status DECELERATE_FOR_APPROACHING_SINGULARITY.
//! - σ < `halt` and the step would lower σ further (σ at `q + q_dot Δt` below σ now): the joint
//!   velocity is zeroed, status HALT_FOR_SINGULARITY. A step that raises σ (leaving the
//!   singularity) is always allowed, so a start pose at a singularity is never a dead end.
//!
//! σ mixes units (the linear rows are in m, the angular ones in rad), like MoveIt Servo's
//! condition number on the same Jacobian; the thresholds are for the MotoMINI's size.

use nalgebra::SymmetricEigen;

use crate::kinematics::Jacobian;

/// Thresholds of the singularity rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingularityRule {
    /// σ below which damping grows (MotoMINI: 0.02, about 1/4 of σ over the paper's path).
    pub warn: f64,
    /// σ below which a step towards the singularity is refused.
    pub halt: f64,
    /// k_max: extra damping reached at σ = 0.
    pub max_extra_damping: f64,
}

/// A singularity rule [`SingularityRule::validate`] refuses.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SingularityRuleError {
    /// Not `0 <= halt < warn` (both finite).
    #[error("need 0 <= singularity_halt ({halt}) < singularity_warn ({warn})")]
    Thresholds { halt: f64, warn: f64 },
    /// `max_extra_damping` negative or not finite.
    #[error("singularity_max_extra_damping {max_extra_damping} must be finite and >= 0")]
    ExtraDamping { max_extra_damping: f64 },
}

impl Default for SingularityRule {
    fn default() -> Self {
        SingularityRule { warn: 0.02, halt: 0.004, max_extra_damping: 0.08 }
    }
}

impl SingularityRule {
    /// Checks 0 <= halt < warn and k_max >= 0, all finite.
    pub fn validate(&self) -> Result<(), SingularityRuleError> {
        if !(self.halt.is_finite() && self.warn.is_finite() && self.halt >= 0.0 && self.halt < self.warn) {
            return Err(SingularityRuleError::Thresholds { halt: self.halt, warn: self.warn });
        }
        if !(self.max_extra_damping.is_finite() && self.max_extra_damping >= 0.0) {
            return Err(SingularityRuleError::ExtraDamping { max_extra_damping: self.max_extra_damping });
        }
        Ok(())
    }

    /// Damping k for smallest singular value `sigma`, base damping `k0`.
    pub fn damping(&self, sigma: f64, k0: f64) -> f64 {
        if sigma >= self.warn {
            k0
        } else {
            let r = (sigma / self.warn).max(0.0);
            (k0 * k0 + (1.0 - r * r) * self.max_extra_damping * self.max_extra_damping).sqrt()
        }
    }
}

/// Smallest singular value of the Jacobian: sqrt of the smallest eigenvalue of `J J^T`
/// (symmetric 6x6, fixed size, no allocation).
pub fn smallest_singular_value(jacobian: &Jacobian) -> f64 {
    let jjt = jacobian * jacobian.transpose();
    let eig = SymmetricEigen::new(jjt);
    eig.eigenvalues.min().max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{Chain, JointVector};

    #[test]
    fn sigma_matches_svd() {
        let chain = Chain::motomini().unwrap();
        let q = JointVector::new(0.2, 0.3, 0.1, 0.5, 1.0, 0.3);
        let j = chain.jacobian(&q);
        let svd = j.svd(false, false);
        assert!((smallest_singular_value(&j) - svd.singular_values.min()).abs() < 1e-9);
    }

    #[test]
    fn wrist_singularity_has_zero_sigma() {
        // Joint 5 (B) at pi/2 lines up the R and T axes: a wrist singularity; at 0 (tool down
        // with the forearm level) the arm is well conditioned.
        let chain = Chain::motomini().unwrap();
        let q = JointVector::new(0.0, 0.2, 0.1, 0.3, std::f64::consts::FRAC_PI_2, 0.0);
        assert!(smallest_singular_value(&chain.jacobian(&q)) < 1e-7);
        let q = JointVector::new(0.0, 0.2, 0.1, 0.3, 0.0, 0.0);
        assert!(smallest_singular_value(&chain.jacobian(&q)) > 0.05);
        // Elbow stretched (U at its upper limit, pi/2): nearly singular.
        let q = JointVector::new(0.0, 0.2, std::f64::consts::FRAC_PI_2 - 1e-4, 0.3, 1.0, 0.0);
        assert!(smallest_singular_value(&chain.jacobian(&q)) < 0.001);
    }

    #[test]
    fn damping_grows_continuously_below_warn() {
        let rule = SingularityRule::default();
        assert_eq!(rule.damping(0.5, 0.05), 0.05);
        assert!((rule.damping(rule.warn, 0.05) - 0.05).abs() < 1e-12);
        let at_zero = rule.damping(0.0, 0.05);
        assert!((at_zero - (0.05f64.powi(2) + 0.08f64.powi(2)).sqrt()).abs() < 1e-12);
        let mut last = 0.05;
        for i in (0..20).rev() {
            let k = rule.damping(rule.warn * i as f64 / 20.0, 0.05);
            assert!(k >= last);
            last = k;
        }
        let e = SingularityRule { warn: 0.01, halt: 0.02, max_extra_damping: 0.1 }.validate().unwrap_err();
        assert_eq!(e, SingularityRuleError::Thresholds { halt: 0.02, warn: 0.01 });
        assert_eq!(e.to_string(), "need 0 <= singularity_halt (0.02) < singularity_warn (0.01)");
        let e = SingularityRule { warn: 0.02, halt: 0.004, max_extra_damping: -1.0 }.validate();
        assert_eq!(e, Err(SingularityRuleError::ExtraDamping { max_extra_damping: -1.0 }));
    }
}
