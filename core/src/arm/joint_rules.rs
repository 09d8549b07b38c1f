//! The joint ranges and singularity threshold the tracker enforces, as one value the validity
//! test, the feasibility pass and the planners check against.

use nalgebra::Matrix6;

use super::explain::Invalid;
use super::limits::JointLimiter;
use super::singularity::smallest_singular_value;
use crate::kinematics::{Chain, Jacobian, JointVector, DOF};

/// Pad (rad) a plan keeps inside the tracker's usable joint range, for the difference between
/// the planner's joint line and the tracker's tool line between written points.
pub const INTERPOLATION_PAD_RAD: f64 = 1e-3;
/// Rounding (rad) a joint may be past its bound and still count as inside.
pub const RANGE_TOLERANCE_RAD: f64 = 1e-9;

/// The joint ranges and singularity threshold in force (no scene): what the feasibility pass
/// checks at every reference sample.
#[derive(Clone, Debug, PartialEq)]
pub struct JointRules {
    pub lower_rad: JointVector,
    pub upper_rad: JointVector,
    /// Smallest σ allowed (0: not checked).
    pub sigma_min: f64,
}

impl JointRules {
    /// Exactly what the tracker enforces: the limiter's usable range, the loop's halt threshold.
    pub fn tracker(limiter: &JointLimiter, singularity_halt: f64) -> JointRules {
        let (lower_rad, upper_rad) = limiter.usable_range_rad();
        JointRules { lower_rad, upper_rad, sigma_min: singularity_halt }
    }

    /// The URDF limits alone, no σ threshold (kinematics without the tracker's rules).
    pub fn urdf(chain: &Chain) -> JointRules {
        let l = chain.limits();
        JointRules {
            lower_rad: JointVector::from_fn(|i, _| l[i].lower_rad),
            upper_rad: JointVector::from_fn(|i, _| l[i].upper_rad),
            sigma_min: 0.0,
        }
    }

    /// The rules a plan keeps: the range less [`INTERPOLATION_PAD_RAD`]. σ keeps the halt
    /// threshold itself (start and goal poses the tracker holds stay plannable): a plan checks it
    /// at every tool-line step of [`Validity::check_segment`], det J's sign catches a crossing
    /// between checks, and the feasibility pass then checks every 25 ms sample.
    pub fn padded(&self) -> JointRules {
        JointRules {
            lower_rad: self.lower_rad.add_scalar(INTERPOLATION_PAD_RAD),
            upper_rad: self.upper_rad.add_scalar(-INTERPOLATION_PAD_RAD),
            sigma_min: self.sigma_min,
        }
    }

    /// The first joint outside the range.
    #[inline]
    pub fn check_range(&self, q: &JointVector) -> Result<(), Invalid> {
        for i in 0..DOF {
            if !q[i].is_finite() {
                return Err(Invalid::NonFinite);
            }
            if q[i] < self.lower_rad[i] - RANGE_TOLERANCE_RAD {
                return Err(Invalid::JointRange { joint: i, limit_rad: self.lower_rad[i], upper: false, q_rad: *q });
            }
            if q[i] > self.upper_rad[i] + RANGE_TOLERANCE_RAD {
                return Err(Invalid::JointRange { joint: i, limit_rad: self.upper_rad[i], upper: true, q_rad: *q });
            }
        }
        Ok(())
    }

    /// `q` clamped into the range.
    #[inline]
    pub fn clamp(&self, q: &JointVector) -> JointVector {
        JointVector::from_fn(|i, _| q[i].clamp(self.lower_rad[i], self.upper_rad[i]))
    }

    /// Range, then σ >= `sigma_min` and, with `side` (the sign of det J of the motion's first
    /// configuration), det J of that sign. Returns det J. σ >= σ_min is decided by a Cholesky
    /// factorisation of `J Jᵀ - σ_min² I` (it exists iff every eigenvalue of `J Jᵀ`, σ², is
    /// above σ_min²); σ itself is computed only for the error.
    pub fn check_kinematics(&self, chain: &Chain, q: &JointVector, side: Option<f64>) -> Result<f64, Invalid> {
        self.check_range(q)?;
        self.check_kinematics_with(q, &chain.jacobian(q), side)
    }

    /// [`JointRules::check_kinematics`] with the Jacobian at `q` already computed (by a solve).
    pub fn check_kinematics_with(
        &self,
        q: &JointVector,
        jacobian: &Jacobian,
        side: Option<f64>,
    ) -> Result<f64, Invalid> {
        self.check_range(q)?;
        let det = jacobian.determinant();
        if let Some(s) = side {
            if det * s <= 0.0 {
                return Err(Invalid::SingularityCrossing { q_rad: *q });
            }
        }
        if self.sigma_min > 0.0 {
            let shifted = jacobian * jacobian.transpose() - Matrix6::identity() * (self.sigma_min * self.sigma_min);
            if shifted.cholesky().is_none() {
                let sigma = smallest_singular_value(jacobian);
                if sigma < self.sigma_min {
                    return Err(Invalid::Singular { sigma, threshold: self.sigma_min, q_rad: *q });
                }
            }
        }
        Ok(det)
    }
}
