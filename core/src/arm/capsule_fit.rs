//! Capsules bounding a link's collision geometry, in the geometry's own frame: the URDF
//! primitives (sphere, cylinder, capsule, box) and point sets (a mesh's vertices).
//!
//! - sphere of radius r: the point segment at its centre, radius r (exact);
//! - cylinder (radius r, length l along z): the segment z in [-l/2, l/2], radius r (the
//!   cylinder's end discs are inside the capsule's caps);
//! - box: the segment along its longest axis over the box's full length, radius the
//!   half-diagonal of its cross-section (every point of the box is within that radius of the
//!   axis and its projection lies on the segment);
//! - points: the principal axis of their covariance through their mean; radius the largest
//!   distance from the axis, and the shortest segment on the axis that keeps every point within
//!   that radius (a point at axial t and radial ρ is covered from any segment point within
//!   `sqrt(r² - ρ²)` of t).

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// A capsule: the segment `a_m`-`b_m` and a radius (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capsule {
    pub a_m: Vector3<f64>,
    pub b_m: Vector3<f64>,
    pub radius_m: f64,
}

impl Capsule {
    /// Distance (m) from `x` to the capsule's axis segment.
    pub fn axis_distance_m(&self, x: &Vector3<f64>) -> f64 {
        let d = self.b_m - self.a_m;
        let len2 = d.norm_squared();
        let t = if len2 > 0.0 { ((x - self.a_m).dot(&d) / len2).clamp(0.0, 1.0) } else { 0.0 };
        (x - (self.a_m + t * d)).norm()
    }
}

/// The sphere of radius `radius_m` at the origin.
pub fn sphere(radius_m: f64) -> Capsule {
    Capsule { a_m: Vector3::zeros(), b_m: Vector3::zeros(), radius_m }
}

/// The cylinder of `radius_m` and `length_m` along z, centred at the origin.
pub fn cylinder(radius_m: f64, length_m: f64) -> Capsule {
    let h = Vector3::new(0.0, 0.0, 0.5 * length_m);
    Capsule { a_m: -h, b_m: h, radius_m }
}

/// The box of edge lengths `size_m`, centred at the origin, axes along the frame's.
pub fn cuboid(size_m: [f64; 3]) -> Capsule {
    let long = (0..3).max_by(|&i, &j| size_m[i].total_cmp(&size_m[j])).unwrap_or(0);
    let half: [f64; 3] = std::array::from_fn(|i| 0.5 * size_m[i]);
    let radius_m = (0..3).filter(|&i| i != long).map(|i| half[i] * half[i]).sum::<f64>().sqrt();
    let mut h = Vector3::zeros();
    h[long] = half[long];
    Capsule { a_m: -h, b_m: h, radius_m }
}

/// A capsule containing every point of `points_m` (`None` without points).
pub fn points(points_m: &[Vector3<f64>]) -> Option<Capsule> {
    let n = points_m.len();
    if n == 0 {
        return None;
    }
    let mean = points_m.iter().sum::<Vector3<f64>>() / n as f64;
    let covariance = points_m.iter().fold(Matrix3::zeros(), |acc, p| acc + (p - mean) * (p - mean).transpose());
    let eigen = SymmetricEigen::new(covariance);
    let largest = eigen.eigenvalues.imax();
    let axis = eigen.eigenvectors.column(largest).into_owned();
    let axis = if axis.norm() > 0.0 { axis.normalize() } else { Vector3::z() };
    let axial = |p: &Vector3<f64>| (p - mean).dot(&axis);
    let radial = |p: &Vector3<f64>| ((p - mean) - axial(p) * axis).norm();
    let radius_m = points_m.iter().map(radial).fold(0.0, f64::max);
    // Shortest [lo, hi] on the axis keeping every point within radius_m of it.
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in points_m {
        let w = (radius_m * radius_m - radial(p).powi(2)).max(0.0).sqrt();
        lo = lo.min(axial(p) + w);
        hi = hi.max(axial(p) - w);
    }
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (0.5 * (lo + hi), 0.5 * (lo + hi)) };
    Some(Capsule { a_m: mean + lo * axis, b_m: mean + hi * axis, radius_m })
}

#[cfg(test)]
mod tests {
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    use super::*;

    /// Tolerance of the containment tests (m): rounding in the fit.
    const TOL_M: f64 = 1e-12;

    fn box_corners(size: [f64; 3]) -> Vec<Vector3<f64>> {
        (0..8).map(|k| Vector3::from_fn(|i, _| if k >> i & 1 == 1 { 0.5 * size[i] } else { -0.5 * size[i] })).collect()
    }

    #[test]
    fn a_box_is_inside_its_capsule_and_the_capsule_runs_along_its_length() {
        let size = [0.04, 0.02, 0.08];
        let c = cuboid(size);
        for p in box_corners(size) {
            assert!(c.axis_distance_m(&p) <= c.radius_m + TOL_M, "{p:?} {c:?}");
        }
        assert!((c.b_m - Vector3::new(0.0, 0.0, 0.04)).norm() < TOL_M, "{c:?}");
        assert!((c.radius_m - (0.02f64.powi(2) + 0.01f64.powi(2)).sqrt()).abs() < TOL_M);
    }

    #[test]
    fn a_cylinder_is_inside_its_capsule() {
        let c = cylinder(0.03, 0.1);
        for k in 0..32 {
            let a = k as f64 * std::f64::consts::TAU / 32.0;
            for z in [-0.05, 0.0, 0.05] {
                let p = Vector3::new(0.03 * a.cos(), 0.03 * a.sin(), z);
                assert!(c.axis_distance_m(&p) <= c.radius_m + TOL_M);
            }
        }
    }

    #[test]
    fn every_point_is_inside_the_fitted_capsule_and_the_fit_is_tight_on_a_rod() {
        let mut rng = StdRng::seed_from_u64(11);
        // A rod 0.2 m long and 0.01 m thick, tilted: the fit follows it.
        let axis = Vector3::new(1.0, 2.0, -0.5).normalize();
        let side = axis.cross(&Vector3::z()).normalize();
        let up = axis.cross(&side);
        let rod: Vec<Vector3<f64>> = (0..2000)
            .map(|_| {
                let (t, a): (f64, f64) = (rng.gen_range(-0.1..0.1), rng.gen_range(0.0..std::f64::consts::TAU));
                Vector3::new(0.3, -0.1, 0.2) + t * axis + 0.01 * (a.cos() * side + a.sin() * up)
            })
            .collect();
        let c = points(&rod).unwrap();
        for p in &rod {
            assert!(c.axis_distance_m(p) <= c.radius_m + TOL_M, "{p:?} outside {c:?}");
        }
        assert!(c.radius_m < 0.011, "{c:?}"); // 10 mm, off by the sampled axis only
        assert!((c.b_m - c.a_m).norm() < 0.2, "{c:?}");
        // Random clouds of every shape.
        for _ in 0..50 {
            let scale = Vector3::new(rng.gen_range(0.001..0.2), rng.gen_range(0.001..0.2), rng.gen_range(0.001..0.2));
            let cloud: Vec<Vector3<f64>> =
                (0..200).map(|_| Vector3::from_fn(|i, _| rng.gen_range(-1.0..1.0) * scale[i])).collect();
            let c = points(&cloud).unwrap();
            for p in &cloud {
                assert!(c.axis_distance_m(p) <= c.radius_m + TOL_M, "{p:?} outside {c:?}");
            }
        }
        assert!(points(&[]).is_none());
        let one = points(&[Vector3::new(1.0, 2.0, 3.0)]).unwrap();
        assert!(one.radius_m == 0.0 && (one.a_m - Vector3::new(1.0, 2.0, 3.0)).norm() < TOL_M);
    }
}
