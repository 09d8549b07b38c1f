//! The tool-orientation constraint of whole-arm planning and the projection onto it.
//!
//! Admissible orientations: the tool axis (`tool0`'s z) within `tilt_max` of the nominal
//! orientation's axis (`arm.tool_rpy`, default tool down) and, unless the yaw is free, no
//! twist about the tool axis relative to the nominal orientation carried along by the tilt
//! (R = S(z0 -> z) R0, with S the smallest rotation taking the nominal axis z0 to the axis z).
//! With the yaw free, any twist R = S(z0 -> z) R0 Rz(ψ) is admissible.
//!
//! Joint configurations are brought onto the constraint (the manifold of admissible
//! orientations in the joint space) by Newton steps on the orientation error alone, with the
//! damped least-squares inverse of the angular Jacobian (paper eq. 19, 3 rows): the
//! projection operator of projection-based constrained planning (OMPL's ProjectedStateSpace).

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use crate::arm::validity::JointRules;
use crate::kinematics::{orientation_error, Chain, JointVector, Pose};

/// Orientation residual (rad) below which a configuration is on the constraint.
pub const PROJECTION_TOLERANCE_RAD: f64 = 1e-9;
/// Newton iterations allowed by [`ToolConstraint::project`].
const PROJECTION_ITERATIONS: usize = 30;
/// Damping of the projection's least-squares step.
const PROJECTION_DAMPING: f64 = 1e-6;

/// Which tool orientations are admissible.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToolConstraint {
    /// Nominal orientation R0 (`arm.tool_rpy`).
    pub nominal: Rotation3<f64>,
    /// Largest angle between the tool axis and R0's axis (rad), in [0, π/2].
    pub tilt_max_rad: f64,
    /// Any twist about the tool axis is admissible.
    pub yaw_free: bool,
}

/// The tool axis (`tool0`'s z) of an orientation.
#[inline]
pub fn tool_axis(r: &Rotation3<f64>) -> Vector3<f64> {
    r * Vector3::z()
}

/// Angle (rad) between two unit vectors, robust near 0 and π.
#[inline]
pub fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

impl ToolConstraint {
    /// The nominal tool axis z0.
    pub fn nominal_axis(&self) -> Vector3<f64> {
        tool_axis(&self.nominal)
    }

    /// Tilt (rad) of `r`: the angle between its tool axis and the nominal one.
    pub fn tilt_rad(&self, r: &Rotation3<f64>) -> f64 {
        angle_between(&tool_axis(r), &self.nominal_axis())
    }

    /// The smallest rotation taking the nominal axis to `axis` (unit).
    fn swing(&self, axis: &Vector3<f64>) -> Rotation3<f64> {
        let z0 = self.nominal_axis();
        Rotation3::rotation_between(&z0, axis).unwrap_or_else(|| {
            // Opposite axes (tilt π, outside every admissible range): any half turn.
            Rotation3::from_axis_angle(&Unit::new_normalize(self.nominal * Vector3::x()), std::f64::consts::PI)
        })
    }

    /// The admissible orientation with tool axis `axis` (unit) and twist `twist_rad` (the
    /// twist is ignored, taken as 0, unless the yaw is free).
    pub fn orientation(&self, axis: &Vector3<f64>, twist_rad: f64) -> Rotation3<f64> {
        let base = self.swing(axis) * self.nominal;
        if self.yaw_free {
            base * Rotation3::from_axis_angle(&Vector3::z_axis(), twist_rad)
        } else {
            base
        }
    }

    /// Twist (rad) of `r` about its tool axis relative to S(z0 -> z) R0.
    pub fn twist_rad(&self, r: &Rotation3<f64>) -> f64 {
        let m: Matrix3<f64> = (self.swing(&tool_axis(r)) * self.nominal).inverse().matrix() * r.matrix();
        m[(1, 0)].atan2(m[(0, 0)])
    }

    /// The tool axis of `r` pulled into the tilt cone (unchanged inside it).
    pub fn clamp_axis(&self, r: &Rotation3<f64>) -> Vector3<f64> {
        let z = tool_axis(r);
        let z0 = self.nominal_axis();
        let tilt = angle_between(&z, &z0);
        if tilt <= self.tilt_max_rad {
            return z;
        }
        let n = z0.cross(&z);
        let n = if n.norm() > 1e-12 { n.normalize() } else { self.nominal * Vector3::x() };
        Rotation3::from_axis_angle(&Unit::new_unchecked(n), self.tilt_max_rad) * z0
    }

    /// The admissible orientation the projection moves `r` to: its axis clamped into the
    /// cone, its twist kept when the yaw is free (zeroed otherwise).
    pub fn nearest(&self, r: &Rotation3<f64>) -> Rotation3<f64> {
        if self.tilt_max_rad == 0.0 && !self.yaw_free {
            return self.nominal;
        }
        let axis = if self.tilt_max_rad == 0.0 { self.nominal_axis() } else { self.clamp_axis(r) };
        if self.yaw_free {
            // Turn r's axis onto the clamped one: the smallest rotation keeps the twist.
            let z = tool_axis(r);
            Rotation3::rotation_between(&z, &axis).unwrap_or_else(Rotation3::identity) * r
        } else {
            self.orientation(&axis, 0.0)
        }
    }

    /// Orientation error (rad, base frame) from `r` to [`ToolConstraint::nearest`]: 0 when admissible.
    pub fn error(&self, r: &Rotation3<f64>) -> Vector3<f64> {
        orientation_error(&self.nearest(r), r)
    }

    /// True when `r` is admissible within `tolerance_rad`.
    pub fn admits(&self, r: &Rotation3<f64>, tolerance_rad: f64) -> bool {
        self.error(r).norm() <= tolerance_rad
    }

    /// Newton projection of `q` onto the constraint (the joint ranges of `rules` kept by clamping):
    /// `q <- clamp(q + J_ω^T (J_ω J_ω^T + k² I)^-1 e)`, e the orientation error. `None` when it
    /// does not converge to [`PROJECTION_TOLERANCE_RAD`].
    pub fn project(&self, chain: &Chain, rules: &JointRules, q: &JointVector) -> Option<JointVector> {
        let mut q = rules.clamp(q);
        for _ in 0..PROJECTION_ITERATIONS {
            let (pose, jacobian) = chain.forward_and_jacobian(&q);
            let e = self.error(&pose.rotation);
            if e.norm() <= PROJECTION_TOLERANCE_RAD {
                return Some(q);
            }
            let j_w = jacobian.fixed_view::<3, 6>(3, 0).into_owned();
            let a = j_w * j_w.transpose() + Matrix3::identity() * (PROJECTION_DAMPING * PROJECTION_DAMPING);
            let y = a.cholesky()?.solve(&e);
            q = rules.clamp(&(q + j_w.transpose() * y));
        }
        let e = self.error(&chain.forward(&q).rotation);
        (e.norm() <= PROJECTION_TOLERANCE_RAD).then_some(q)
    }

    /// The target pose at position `p` with axis `axis` and twist `twist_rad`.
    pub fn pose(&self, p: &Vector3<f64>, axis: &Vector3<f64>, twist_rad: f64) -> Pose {
        Pose::from_parts(nalgebra::Translation3::from(*p), self.orientation(axis, twist_rad))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::tool_down_rotation;

    fn constraint(tilt_deg: f64, yaw_free: bool) -> ToolConstraint {
        ToolConstraint { nominal: tool_down_rotation(), tilt_max_rad: tilt_deg.to_radians(), yaw_free }
    }

    #[test]
    fn tool_down_admits_only_tool_down() {
        let c = constraint(0.0, false);
        assert!(c.admits(&tool_down_rotation(), 1e-12));
        let yawed = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3) * tool_down_rotation();
        assert!((c.error(&yawed).norm() - 0.3).abs() < 1e-12);
        assert!(constraint(0.0, true).admits(&yawed, 1e-12));
        let tilted = Rotation3::from_axis_angle(&Vector3::x_axis(), 0.2) * tool_down_rotation();
        assert!((constraint(0.0, true).error(&tilted).norm() - 0.2).abs() < 1e-12);
        assert!((constraint(10.0, true).error(&tilted).norm() - (0.2 - 10f64.to_radians())).abs() < 1e-12);
        assert!(constraint(20.0, false).admits(&tilted, 1e-12));
        assert!((constraint(20.0, false).tilt_rad(&tilted) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn twist_and_orientation_round_trip() {
        let c = constraint(30.0, true);
        let axis = (Rotation3::from_axis_angle(&Vector3::y_axis(), 0.3) * c.nominal_axis()).normalize();
        let r = c.orientation(&axis, 0.7);
        assert!((c.twist_rad(&r) - 0.7).abs() < 1e-12);
        assert!((tool_axis(&r) - axis).norm() < 1e-12);
        assert!(c.admits(&r, 1e-12));
    }

    #[test]
    fn projection_lands_on_the_constraint() {
        let chain = Chain::motomini().unwrap();
        let c = constraint(0.0, false);
        let q = JointVector::new(0.3, 0.4, -0.3, 0.2, -0.6, 0.1);
        let p = c.project(&chain, &JointRules::urdf(&chain), &q).unwrap();
        assert!(c.admits(&chain.forward(&p).rotation, 1e-9));
        assert!((p - q).norm() < 1.0);
    }
}
