//! Damped least-squares inverse of the Jacobian (the paper's eq. 19).

use nalgebra::{Matrix6, Vector6};
use thiserror::Error;

use super::{Jacobian, JointVector};

/// Why a damped least-squares step could not be computed.
#[derive(Clone, Debug, Error, PartialEq)]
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
///
/// Solved with an L D L^T (square-root-free Cholesky) factorisation of the lower triangle of
/// `J J^T + k^2 I`, written out for the fixed 6x6 size (the hot path of every control cycle).
pub fn damped_least_squares(jacobian: &Jacobian, damping: f64, twist: &Vector6<f64>) -> Result<JointVector, DlsError> {
    if !(damping.is_finite() && damping >= 0.0) {
        return Err(DlsError::BadDamping(damping));
    }
    const N: usize = 6;
    // Rows of J are the columns of J^T: contiguous in nalgebra's column-major storage.
    let jt: Matrix6<f64> = jacobian.transpose();
    let row = |r: usize| -> [f64; N] { std::array::from_fn(|c| jt[(c, r)]) };
    let rows: [[f64; N]; N] = std::array::from_fn(row);
    let dot = |a: &[f64; N], b: &[f64; N]| -> f64 {
        (a[0] * b[0] + a[1] * b[1]) + (a[2] * b[2] + a[3] * b[3]) + (a[4] * b[4] + a[5] * b[5])
    };
    let k2 = damping * damping;
    // L D L^T = J J^T + k^2 I (L unit lower triangular): no square roots on the critical
    // path. `ld[i][k]` holds L_ik * D_k for the updates, `inv_d` holds 1 / D_j.
    let mut l = [[0.0f64; N]; N];
    let mut ld = [[0.0f64; N]; N];
    let mut inv_d = [0.0f64; N];
    for j in 0..N {
        let mut d = dot(&rows[j], &rows[j]) + k2;
        for k in 0..j {
            d -= l[j][k] * ld[j][k];
        }
        if !(d > 0.0) {
            // NaN lands here too.
            return Err(classify(jacobian, twist));
        }
        inv_d[j] = 1.0 / d;
        for i in (j + 1)..N {
            let mut a = dot(&rows[i], &rows[j]);
            for k in 0..j {
                a -= ld[i][k] * l[j][k];
            }
            ld[i][j] = a;
            l[i][j] = a * inv_d[j];
        }
    }
    // L z = v, y = D^-1 z, then L^T x = y.
    let mut x = [0.0f64; N];
    for i in 0..N {
        let mut a = twist[i];
        for k in 0..i {
            a -= l[i][k] * x[k];
        }
        x[i] = a;
    }
    for i in (0..N).rev() {
        let mut a = x[i] * inv_d[i];
        for k in (i + 1)..N {
            a -= l[k][i] * x[k];
        }
        x[i] = a;
    }
    // q_dot = J^T x.
    let q_dot = jt * Vector6::from(x);
    if !q_dot.iter().all(|v| v.is_finite()) {
        return Err(classify(jacobian, twist));
    }
    Ok(q_dot)
}

/// Why the solve failed: non-finite input, or a matrix that is not positive definite.
#[cold]
fn classify(jacobian: &Jacobian, twist: &Vector6<f64>) -> DlsError {
    if jacobian.iter().chain(twist.iter()).all(|v| v.is_finite()) {
        DlsError::Singular
    } else {
        DlsError::NonFinite
    }
}
