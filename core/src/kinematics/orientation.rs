//! Orientation error as a rotation vector, and the tool-down orientation of the MotoMINI.

use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::Pose;

/// Anything that is a 3x3 rotation: [`Matrix3`], [`Rotation3`] (as in `pose.rotation`) or a
/// [`UnitQuaternion`]. Lets [`orientation_error`] take whichever the caller has.
pub trait AsRotationMatrix {
    /// The rotation as a 3x3 matrix.
    fn rotation_matrix(&self) -> Matrix3<f64>;
}

impl AsRotationMatrix for Matrix3<f64> {
    #[inline(always)]
    fn rotation_matrix(&self) -> Matrix3<f64> {
        *self
    }
}

impl AsRotationMatrix for Rotation3<f64> {
    #[inline(always)]
    fn rotation_matrix(&self) -> Matrix3<f64> {
        *self.matrix()
    }
}

impl AsRotationMatrix for UnitQuaternion<f64> {
    #[inline(always)]
    fn rotation_matrix(&self) -> Matrix3<f64> {
        *self.to_rotation_matrix().matrix()
    }
}

/// Orientation error `e_o` (rad, base frame): the rotation vector (unit axis * angle, angle in
/// [0, pi]) of `R_desired * R_actual^T`, i.e. the rotation that, applied in the base frame to
/// the actual orientation, gives the desired one: `exp([e_o]x) R_actual = R_desired`.
///
/// This is the orientation half of the DIK task error `e = [p_d - p; e_o]` (paper eq. 21/23,
/// with the angle-axis error instead of Euler-angle differences). For a small error it is
/// `≈ ω dt` of the angular velocity that closes it.
///
/// Robust over the whole range: near 0 it uses the skew part with a series for
/// `angle / sin(angle)`; for angles above pi/2 it takes the axis from the symmetric part
/// (well conditioned up to and at pi) and only its sign from the skew part. At exactly pi
/// either sign is a correct answer. No allocation.
pub fn orientation_error<D, A>(desired: &D, actual: &A) -> Vector3<f64>
where
    D: AsRotationMatrix + ?Sized,
    A: AsRotationMatrix + ?Sized,
{
    let r = desired.rotation_matrix() * actual.rotation_matrix().transpose();
    rotation_vector(&r)
}

/// Rotation vector (axis * angle, angle in [0, pi]) of the rotation matrix `r`.
pub fn rotation_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    // Skew part: sin(angle) * axis.
    let s = 0.5 * Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
    let sin_angle = s.norm();
    let cos_angle = (0.5 * (r.trace() - 1.0)).clamp(-1.0, 1.0);
    let angle = sin_angle.atan2(cos_angle);
    if cos_angle > 0.0 {
        // angle < pi/2: the skew part is well conditioned.
        let scale = if angle < 1e-4 {
            // angle / sin(angle) = 1 + angle^2 / 6 + O(angle^4)
            1.0 + angle * angle / 6.0
        } else {
            angle / sin_angle
        };
        return s * scale;
    }
    // angle >= pi/2: (R + R^T)/2 - cos(angle) I = (1 - cos(angle)) a a^T, with 1 - cos >= 1.
    let b = 0.5 * (r + r.transpose()) - Matrix3::identity() * cos_angle;
    let k = (0..3).max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)])).unwrap_or(0);
    let column: Vector3<f64> = b.column(k).into_owned();
    let mut axis = column / column.norm();
    if axis.dot(&s) < 0.0 {
        axis = -axis;
    }
    axis * angle
}

/// Orientation of `tool0` in `base` with the tool pointing straight down: its z axis along
/// -z of `base`, its x axis along +x of `base`. This is `diag(1, -1, -1)`, the MotoMINI's
/// tool orientation at q = 0 (see `shared/motomini.md`), and the one the paper uses for its
/// start and goal.
pub fn tool_down_rotation() -> Rotation3<f64> {
    Rotation3::from_matrix_unchecked(Matrix3::new(
        1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0, //
        0.0, 0.0, -1.0,
    ))
}

/// A tool-down pose (see [`tool_down_rotation`]) at `position_m` (m, base frame).
pub fn tool_down_pose(position_m: &Vector3<f64>) -> Pose {
    Pose::from_parts(Translation3::from(*position_m), tool_down_rotation())
}

/// A tool-down pose at `position_m` (m, base frame), turned by `yaw_rad` about the vertical
/// (`Rz(yaw) * diag(1, -1, -1)`): the tool still points straight down.
pub fn tool_down_pose_with_yaw(position_m: &Vector3<f64>, yaw_rad: f64) -> Pose {
    Pose::from_parts(
        Translation3::from(*position_m),
        Rotation3::from_axis_angle(&Vector3::z_axis(), yaw_rad) * tool_down_rotation(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{rngs::StdRng, Rng, SeedableRng};
    use std::f64::consts::PI;

    fn random_rotation(rng: &mut StdRng) -> Rotation3<f64> {
        let axis = Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0));
        Rotation3::new(axis.normalize() * rng.gen_range(0.0..PI))
    }

    /// exp([e]x) * actual must give desired back.
    fn assert_recovers(desired: &Rotation3<f64>, actual: &Rotation3<f64>, tol: f64) {
        let e = orientation_error(desired, actual);
        assert!(e.norm() <= PI + 1e-12, "angle {} > pi", e.norm());
        let back = Rotation3::new(e) * actual;
        let diff = (back.matrix() - desired.matrix()).abs().max();
        assert!(diff < tol, "e = {e:?}: exp(e) R_a differs from R_d by {diff}");
    }

    #[test]
    fn identity_gives_zero() {
        let r = tool_down_rotation();
        assert_eq!(orientation_error(&r, &r), Vector3::zeros());
        let m = Matrix3::identity();
        assert_eq!(orientation_error(&m, &m), Vector3::zeros());
    }

    #[test]
    fn known_rotation_is_its_rotation_vector() {
        for angle in [1e-12, 1e-8, 1e-5, 1e-3, 0.3, 1.0, PI / 2.0, 2.0, 3.0, PI - 1e-3, PI - 1e-7] {
            let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
            let desired = Rotation3::new(axis * angle);
            let e = orientation_error(&desired, &Rotation3::identity());
            let expect = axis * angle;
            assert!((e - expect).norm() < 1e-12 * angle.max(1.0) + 1e-15, "angle {angle}: {e:?} vs {expect:?}");
        }
    }

    #[test]
    fn is_in_base_frame() {
        // A small rotation about base z applied on the left of a non-trivial actual
        // orientation gives an error along base z, whatever the actual orientation.
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..100 {
            let actual = random_rotation(&mut rng);
            let desired = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.01) * actual;
            let e = orientation_error(&desired, &actual);
            assert!((e - Vector3::new(0.0, 0.0, 0.01)).norm() < 1e-12, "{e:?}");
        }
    }

    #[test]
    fn random_pairs_round_trip() {
        let mut rng = StdRng::seed_from_u64(1);
        for _ in 0..10_000 {
            let d = random_rotation(&mut rng);
            let a = random_rotation(&mut rng);
            assert_recovers(&d, &a, 1e-9);
        }
    }

    #[test]
    fn robust_at_and_near_pi() {
        let mut rng = StdRng::seed_from_u64(2);
        for k in 0..2000 {
            let actual = random_rotation(&mut rng);
            let axis = random_rotation(&mut rng) * Vector3::x();
            let angle = PI - [0.0, 1e-15, 1e-10, 1e-6, 1e-3][k % 5];
            let desired = Rotation3::new(axis * angle) * actual;
            let e = orientation_error(&desired, &actual);
            assert!((e.norm() - angle).abs() < 1e-7, "angle {} vs {angle}", e.norm());
            // Axis equal up to sign (sign is free at exactly pi).
            assert!(e.normalize().dot(&axis).abs() > 1.0 - 1e-9);
            assert_recovers(&desired, &actual, 1e-7);
        }
        // Exactly pi about each base axis.
        for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
            let r = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), PI);
            let e = orientation_error(&r, &Rotation3::identity());
            assert!((e.norm() - PI).abs() < 1e-12 && e.normalize().dot(&axis).abs() > 1.0 - 1e-12);
        }
    }

    #[test]
    fn robust_near_zero() {
        let mut rng = StdRng::seed_from_u64(3);
        for _ in 0..2000 {
            let actual = random_rotation(&mut rng);
            let axis = random_rotation(&mut rng) * Vector3::x();
            let angle = 10f64.powf(rng.gen_range(-12.0..-2.0));
            let desired = Rotation3::new(axis * angle) * actual;
            let e = orientation_error(&desired, &actual);
            assert!((e - axis * angle).norm() < 1e-14 + 1e-9 * angle, "{e:?} vs {:?}", axis * angle);
        }
    }

    #[test]
    fn accepts_matrices_and_quaternions() {
        let mut rng = StdRng::seed_from_u64(4);
        let d = random_rotation(&mut rng);
        let a = random_rotation(&mut rng);
        let from_rotation = orientation_error(&d, &a);
        let from_matrix = orientation_error(d.matrix(), a.matrix());
        let from_quaternion =
            orientation_error(&UnitQuaternion::from_rotation_matrix(&d), &UnitQuaternion::from_rotation_matrix(&a));
        assert_eq!(from_rotation, from_matrix);
        assert!((from_rotation - from_quaternion).norm() < 1e-12);
    }

    #[test]
    fn tool_down_points_down() {
        let pose = tool_down_pose(&Vector3::new(0.207, 0.1, 0.015));
        assert_eq!(pose.translation.vector, Vector3::new(0.207, 0.1, 0.015));
        let z = pose.rotation * Vector3::z();
        assert_eq!(z, -Vector3::z());
        assert_eq!(pose.rotation * Vector3::x(), Vector3::x());
        let yawed = tool_down_pose_with_yaw(&Vector3::zeros(), 0.7);
        assert!((yawed.rotation * Vector3::z() + Vector3::z()).norm() < 1e-15);
        let e = orientation_error(&yawed.rotation, &pose.rotation);
        assert!((e - Vector3::new(0.0, 0.0, 0.7)).norm() < 1e-12);
    }
}
