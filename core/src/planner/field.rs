//! The potential fields of paper §III: forces on the end-effector point p.
//!
//! All functions are pure, allocation-free and take the position in the planning frame (m).
//! Forces are the negative gradients of the potentials; eq. (12) turns a force into a step
//! `λ F` (m), so a force reads as the end-effector's speed (m/s) during that step.

use nalgebra::Vector3;

use crate::arm::sphere::Sphere;

/// Distance (9) from p to the surface of `sphere`, thickened by `r_thick`, and its
/// gradient (10): `(||p - p_obs|| - r_obs - r_thick, (p - p_obs) / ||p - p_obs||)`.
///
/// At the centre itself the gradient is undefined; +z is returned so callers never see NaN.
#[inline]
pub fn surface_distance(p: &Vector3<f64>, sphere: &Sphere, r_thick_m: f64) -> (f64, Vector3<f64>) {
    let offset = p - sphere.center_m;
    let norm = offset.norm();
    let gradient = if norm > 0.0 { offset / norm } else { Vector3::z() };
    (norm - sphere.radius_m - r_thick_m, gradient)
}

/// Traditional attraction, eq. (3) first line with eqs. (4), (5): `-k_att d ∇d = -k_att (p - p_goal)`.
#[inline]
pub fn traditional_attraction(p: &Vector3<f64>, goal: &Vector3<f64>, k_att: f64) -> Vector3<f64> {
    -k_att * (p - goal)
}

/// Modified (exponential) attraction, eq. (3) second line:
/// `-k_att α e^{α d} ∇d`, a force of magnitude `k_att α e^{α d}` that stays finite near the goal.
/// Zero exactly at the goal.
#[inline]
pub fn modified_attraction(p: &Vector3<f64>, goal: &Vector3<f64>, k_att: f64, alpha: f64) -> Vector3<f64> {
    let offset = p - goal;
    let d = offset.norm();
    if d == 0.0 {
        return Vector3::zeros();
    }
    -(k_att * alpha * (alpha * d).exp() / d) * offset
}

/// Traditional repulsion of one obstacle, eq. (8) first line (from eq. 6) with the distance
/// `d` of eq. (9) and its gradient (10): `k_rep (1/d - 1/d0) ∇d / d²` for `0 < d < d0`, else 0.
/// `d <= 0` is a collision: the field is singular there and 0 is returned (the planner stops).
#[inline]
pub fn traditional_repulsion(d: f64, gradient: &Vector3<f64>, k_rep: f64, d0: f64) -> Vector3<f64> {
    if d <= 0.0 || d >= d0 {
        return Vector3::zeros();
    }
    (k_rep * (1.0 / d - 1.0 / d0) / (d * d)) * gradient
}

/// Modified (Gaussian) repulsion of one obstacle, eq. (8) second line (from eq. 7):
/// `k_rep d / d0² exp(-d² / (2 d0²)) ∇d`. Largest at d = d0 (`k_rep e^{-1/2} / d0`), smooth
/// everywhere, nearly 0 beyond a few d0. `d <= 0` (collision) gives 0.
#[inline]
pub fn modified_repulsion(d: f64, gradient: &Vector3<f64>, k_rep: f64, d0: f64) -> Vector3<f64> {
    if d <= 0.0 {
        return Vector3::zeros();
    }
    (k_rep * d / (d0 * d0) * (-(d * d) / (2.0 * d0 * d0)).exp()) * gradient
}

/// Traditional attractive potential, eq. (1).
pub fn traditional_attractive_potential(d_goal: f64, k_att: f64) -> f64 {
    0.5 * k_att * d_goal * d_goal
}

/// Modified attractive potential, eq. (2).
pub fn modified_attractive_potential(d_goal: f64, k_att: f64, alpha: f64) -> f64 {
    k_att * (alpha * d_goal).exp()
}

/// Traditional repulsive potential, eq. (6).
pub fn traditional_repulsive_potential(d: f64, k_rep: f64, d0: f64) -> f64 {
    if d >= d0 {
        0.0
    } else {
        0.5 * k_rep * (1.0 / d - 1.0 / d0).powi(2)
    }
}

/// Modified repulsive potential, eq. (7).
pub fn modified_repulsive_potential(d: f64, k_rep: f64, d0: f64) -> f64 {
    k_rep * (-(d * d) / (2.0 * d0 * d0)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numeric_gradient(f: impl Fn(&Vector3<f64>) -> f64, p: &Vector3<f64>) -> Vector3<f64> {
        let h = 1e-7;
        Vector3::from_fn(|i, _| {
            let mut a = *p;
            let mut b = *p;
            a[i] += h;
            b[i] -= h;
            (f(&a) - f(&b)) / (2.0 * h)
        })
    }

    const SPHERE: Sphere = Sphere { center_m: Vector3::new(0.1, 0.0, 0.0), radius_m: 0.03 };

    #[test]
    fn forces_are_negative_gradients_of_their_potentials() {
        let goal = Vector3::new(0.0, 0.2, -0.1);
        let p = Vector3::new(0.1, 0.0, 0.0375);
        let f = traditional_attraction(&p, &goal, 0.07);
        let g = numeric_gradient(|x| traditional_attractive_potential((x - goal).norm(), 0.07), &p);
        assert!((f + g).norm() < 1e-8, "{f} vs {g}");
        let f = modified_attraction(&p, &goal, 0.08, 0.55);
        let g = numeric_gradient(|x| modified_attractive_potential((x - goal).norm(), 0.08, 0.55), &p);
        assert!((f + g).norm() < 1e-8);
        let (d, grad) = surface_distance(&p, &SPHERE, 0.0005);
        assert!(d > 0.0 && d < 0.01);
        let f = traditional_repulsion(d, &grad, 1e-7, 0.01);
        let g = numeric_gradient(
            |x| traditional_repulsive_potential(surface_distance(x, &SPHERE, 0.0005).0, 1e-7, 0.01),
            &p,
        );
        assert!((f + g).norm() < 1e-6 * f.norm(), "{f} vs {g}");
        let f = modified_repulsion(d, &grad, 1e-3, 0.01);
        let g =
            numeric_gradient(|x| modified_repulsive_potential(surface_distance(x, &SPHERE, 0.0005).0, 1e-3, 0.01), &p);
        assert!((f + g).norm() < 1e-6 * f.norm());
    }

    #[test]
    fn traditional_repulsion_vanishes_beyond_d0_and_pushes_outward() {
        let grad = Vector3::x();
        assert_eq!(traditional_repulsion(0.011, &grad, 1e-7, 0.01), Vector3::zeros());
        assert!(traditional_repulsion(0.005, &grad, 1e-7, 0.01).x > 0.0);
    }

    #[test]
    fn modified_repulsion_peaks_at_d0() {
        let grad = Vector3::x();
        let peak = modified_repulsion(0.01, &grad, 1e-3, 0.01).x;
        assert!((peak - 1e-3 / 0.01 * (-0.5f64).exp()).abs() < 1e-12);
        for d in [0.002, 0.008, 0.012, 0.03] {
            assert!(modified_repulsion(d, &grad, 1e-3, 0.01).x < peak);
        }
    }

    #[test]
    fn modified_attraction_keeps_its_magnitude_near_the_goal() {
        let goal = Vector3::zeros();
        let near = modified_attraction(&Vector3::new(1e-4, 0.0, 0.0), &goal, 0.08, 0.55).norm();
        assert!((near - 0.08 * 0.55).abs() < 1e-5);
        assert!(traditional_attraction(&Vector3::new(1e-4, 0.0, 0.0), &goal, 0.07).norm() < 1e-5);
    }
}
