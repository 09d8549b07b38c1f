//! Cubic Hermite interpolation between two points given by position, velocity and time: how
//! the firmware fills the motion between streamed points (it interpolates from exactly these
//! three fields of each point).

use crate::kinematics::JointVector;

/// Position and velocity at `tau_s` in `[0, duration_s]` of the cubic Hermite segment from
/// (`q0`, `qd0`) to (`q1`, `qd1`) of length `duration_s` (> 0). `tau_s` is clamped to the segment.
///
/// With s = tau/T: q(s) = h00 q0 + h10 T qd0 + h01 q1 + h11 T qd1, the standard basis
/// h00 = 2s³-3s²+1, h10 = s³-2s²+s, h01 = -2s³+3s², h11 = s³-s².
pub fn hermite(
    q0: &JointVector,
    qd0: &JointVector,
    q1: &JointVector,
    qd1: &JointVector,
    duration_s: f64,
    tau_s: f64,
) -> (JointVector, JointVector) {
    let t = duration_s;
    let s = (tau_s / t).clamp(0.0, 1.0);
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    let q = q0 * h00 + qd0 * (h10 * t) + q1 * h01 + qd1 * (h11 * t);
    // d/dtau = (d/ds) / T
    let dh00 = 6.0 * s2 - 6.0 * s;
    let dh10 = 3.0 * s2 - 4.0 * s + 1.0;
    let dh01 = -6.0 * s2 + 6.0 * s;
    let dh11 = 3.0 * s2 - 2.0 * s;
    let qd = q0 * (dh00 / t) + qd0 * dh10 + q1 * (dh01 / t) + qd1 * dh11;
    (q, qd)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64) -> JointVector {
        JointVector::repeat(x)
    }

    #[test]
    fn matches_end_points_and_velocities() {
        let (q0, qd0, q1, qd1) = (v(0.1), v(-0.3), v(0.5), v(0.7));
        let (q, qd) = hermite(&q0, &qd0, &q1, &qd1, 0.2, 0.0);
        assert!((q - q0).norm() < 1e-12 && (qd - qd0).norm() < 1e-12);
        let (q, qd) = hermite(&q0, &qd0, &q1, &qd1, 0.2, 0.2);
        assert!((q - q1).norm() < 1e-12 && (qd - qd1).norm() < 1e-12);
    }

    #[test]
    fn constant_velocity_is_linear() {
        let (q, qd) = hermite(&v(0.0), &v(2.0), &v(1.0), &v(2.0), 0.5, 0.125);
        assert!((q - v(0.25)).norm() < 1e-12);
        assert!((qd - v(2.0)).norm() < 1e-12);
    }

    #[test]
    fn velocity_is_derivative_of_position() {
        let (q0, qd0, q1, qd1) = (v(0.3), v(1.0), v(-0.2), v(0.0));
        let h = 1e-6;
        for tau in [0.01, 0.05, 0.09] {
            let (qa, _) = hermite(&q0, &qd0, &q1, &qd1, 0.1, tau - h);
            let (qb, _) = hermite(&q0, &qd0, &q1, &qd1, 0.1, tau + h);
            let (_, qd) = hermite(&q0, &qd0, &q1, &qd1, 0.1, tau);
            assert!(((qb - qa) / (2.0 * h) - qd).norm() < 1e-6);
        }
    }
}
