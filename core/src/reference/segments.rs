//! The path points' own motion: the one-sided segment velocities and angular velocities, the
//! orientations of their roll, pitch, yaw, and the rotation vector and slerp of the module doc.

use nalgebra::{UnitQuaternion, Vector3};

use super::ReferenceError;
use crate::datafile::PathPoint;

/// Rotation vector (unit axis * angle, angle in [0, π], rad) of the rotation `q`: the shortest
/// of the two rotations a quaternion pair ±q stands for (the `log` of the module doc). At
/// exactly π either direction is correct. No allocation.
#[inline]
pub fn rotation_vector_of(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, v) = if q.w < 0.0 { (-q.w, -q.imag()) } else { (q.w, q.imag()) };
    let s = v.norm();
    if s < 1e-12 {
        // angle = 2 atan2(s, w) ≈ 2 s / w
        return v * (2.0 / w);
    }
    v * (2.0 * s.atan2(w) / s)
}

/// `exp([t w]x) a`, t in [0, 1], with `w = log(b a^T)`: the slerp from `a` to `b` by `t` along
/// the shortest rotation. No allocation.
#[inline]
pub fn slerp_shortest(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, t: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(rotation_vector_of(&(b * a.inverse())) * t) * a
}

/// One-sided segment velocities `v_i = (p_{i+1} - p_i) / Δt_i` (m/s), one per move (n - 1).
pub fn segment_velocities(points: &[PathPoint]) -> Vec<Vector3<f64>> {
    points.windows(2).map(|w| (w[1].position_m - w[0].position_m) / w[0].dt_s).collect()
}

/// The path points' orientations `R_i` (from their roll, pitch, yaw), or None when no point
/// has one; an error when some have and others have not (the first point that differs from
/// point 0), or an angle is not finite.
pub fn path_rotations(points: &[PathPoint]) -> Result<Option<Vec<UnitQuaternion<f64>>>, ReferenceError> {
    let Some(first) = points.first() else { return Ok(None) };
    let has_rpy = first.rpy_rad.is_some();
    if let Some(index) = points.iter().position(|p| p.rpy_rad.is_some() != has_rpy) {
        return Err(ReferenceError::MixedOrientation { index, has_rpy: !has_rpy });
    }
    if !has_rpy {
        return Ok(None);
    }
    let mut rotations = Vec::with_capacity(points.len());
    for (index, p) in points.iter().enumerate() {
        let rpy = p.rpy_rad.expect("checked above");
        if !rpy.iter().all(|a| a.is_finite()) {
            return Err(ReferenceError::NonFiniteRpy { index });
        }
        rotations.push(UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z));
    }
    Ok(Some(rotations))
}

/// One-sided segment angular velocities `ω_i = log(R_{i+1} R_i^T) / Δt_i` (rad/s, base frame),
/// one per move (n - 1), for the path's orientations `rotations` (module doc).
pub fn segment_angular_velocities(points: &[PathPoint], rotations: &[UnitQuaternion<f64>]) -> Vec<Vector3<f64>> {
    points
        .windows(2)
        .zip(rotations.windows(2))
        .map(|(p, r)| rotation_vector_of(&(r[1] * r[0].inverse())) / p[0].dt_s)
        .collect()
}
