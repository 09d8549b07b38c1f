//! Damped least-squares inverse of the Jacobian (the paper's eq. 19).

use nalgebra::{Matrix6, Vector6};
use thiserror::Error;

use crate::kinematics::{Jacobian, JointVector};

/// Why a damped least-squares step could not be computed.
#[derive(Debug, Error, PartialEq)]
pub enum DlsError {
    #[error("damping {0} must be finite and >= 0")]
    BadDamping(f64),
    #[error("J J^T + k^2 I is not positive definite (singular Jacobian with zero damping)")]
    Singular,
    #[error("non-finite value in the Jacobian or the task velocity")]
    NonFinite,
}

/// Joint velocity `q_dot = J^T (J J^T + k^2 I)^-1 v` (eq. 19 applied to eq. 21/23).
///
/// `twist` is the task-space velocity `[v (m/s); ω (rad/s)]`, `damping` is k. With k > 0 the
/// matrix is symmetric positive definite at every configuration, so the step is bounded near
/// singularities: `|q_dot| <= |v| / (2k)`. No heap allocation.
pub fn damped_least_squares(
    jacobian: &Jacobian,
    damping: f64,
    twist: &Vector6<f64>,
) -> Result<JointVector, DlsError> {
    if !(damping.is_finite() && damping >= 0.0) {
        return Err(DlsError::BadDamping(damping));
    }
    if !jacobian.iter().chain(twist.iter()).all(|v| v.is_finite()) {
        return Err(DlsError::NonFinite);
    }
    let jjt = jacobian * jacobian.transpose() + Matrix6::identity() * (damping * damping);
    let cholesky = jjt.cholesky().ok_or(DlsError::Singular)?;
    Ok(jacobian.transpose() * cholesky.solve(twist))
}
