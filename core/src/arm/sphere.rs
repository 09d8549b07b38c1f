//! The spherical obstacle, its one check and its distance from a segment.
//!
//! Every sphere the arm is kept from (the scene file's `obstacles`, the guard's scene and live
//! spheres) passes [`Sphere::check`]: each centre coordinate finite and within
//! [`MAX_COORDINATE_M`], the radius finite, > 0 and within it. The check says which number is
//! wrong and how ([`SphereFault`]); each caller words it for its input (a scene key, a marker
//! field). [`check_coordinate`] is the same rule for a lone position.

use nalgebra::Vector3;

/// A spherical obstacle: the smallest sphere enclosing the object (paper §III.B).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre p_obs in the planning frame (m).
    pub center_m: Vector3<f64>,
    /// r_obs (m), > 0.
    pub radius_m: f64,
}

/// Largest magnitude of a coordinate or radius (m): far beyond any tabletop arm, well inside
/// the range where the planners' arithmetic stays exact.
pub const MAX_COORDINATE_M: f64 = 10.0;

/// Why a number is not a coordinate (or a radius) of the arm's workspace.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unfit {
    /// NaN or infinite.
    NotFinite,
    /// A radius that is not > 0.
    NotPositive,
    /// Beyond [`MAX_COORDINATE_M`] in magnitude.
    Beyond,
}

/// Which number of a sphere is unfit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpherePart {
    /// The centre's coordinate 0 (x), 1 (y) or 2 (z).
    Center(usize),
    Radius,
}

/// The first unfit number of a sphere ([`Sphere::check`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereFault {
    pub part: SpherePart,
    /// Its value.
    pub value: f64,
    pub unfit: Unfit,
}

/// A finite coordinate within [`MAX_COORDINATE_M`].
pub fn check_coordinate(v: f64) -> Result<(), Unfit> {
    if !v.is_finite() {
        return Err(Unfit::NotFinite);
    }
    if v.abs() > MAX_COORDINATE_M {
        return Err(Unfit::Beyond);
    }
    Ok(())
}

impl Sphere {
    /// The checks of a sphere, in this order: the centre's x, y, z finite and within
    /// [`MAX_COORDINATE_M`], then the radius finite, > 0 and within it. The first unfit number.
    pub fn check(&self) -> Result<(), SphereFault> {
        for k in 0..3 {
            let value = self.center_m[k];
            check_coordinate(value).map_err(|unfit| SphereFault { part: SpherePart::Center(k), value, unfit })?;
        }
        let value = self.radius_m;
        let radius = |unfit| SphereFault { part: SpherePart::Radius, value, unfit };
        if !value.is_finite() {
            return Err(radius(Unfit::NotFinite));
        }
        if value <= 0.0 {
            return Err(radius(Unfit::NotPositive));
        }
        check_coordinate(value).map_err(radius)
    }
}

/// Minimum over the segment a -> b of the distance to the sphere's centre, minus its radius
/// and `r_thick` (eq. 9 along the segment).
#[inline]
pub fn segment_clearance(a: &Vector3<f64>, b: &Vector3<f64>, sphere: &Sphere, r_thick_m: f64) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 { ((sphere.center_m - a).dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (a + t * ab - sphere.center_m).norm() - sphere.radius_m - r_thick_m
}

/// The point of the segment a -> b nearest to a sphere: its fraction `t` of a -> b, the
/// clearance there (as [`segment_clearance`]) and the unit vector from the sphere's centre to
/// that point (the direction in which the clearance grows fastest; zero where the centre lies
/// on the segment). The planner's repulsion and the velocity dampers push along it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentNearest {
    pub t: f64,
    pub clearance_m: f64,
    pub away: Vector3<f64>,
}

/// [`SegmentNearest`] of the segment a -> b of thickness `r_thick_m` and `sphere`. No allocation.
#[inline]
pub fn segment_nearest(a: &Vector3<f64>, b: &Vector3<f64>, sphere: &Sphere, r_thick_m: f64) -> SegmentNearest {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 { ((sphere.center_m - a).dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let offset = a + t * ab - sphere.center_m;
    let dist = offset.norm();
    let away = if dist == 0.0 { Vector3::zeros() } else { offset / dist };
    SegmentNearest { t, clearance_m: dist - sphere.radius_m - r_thick_m, away }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(c: [f64; 3], r: f64) -> Sphere {
        Sphere { center_m: Vector3::from(c), radius_m: r }
    }

    #[test]
    fn the_first_unfit_number_is_named_centre_first() {
        assert_eq!(sphere([0.1, -0.2, 0.3], 0.02).check(), Ok(()));
        assert_eq!(sphere([-10.0, 10.0, 0.0], 10.0).check(), Ok(()));
        let fault = |c, r| sphere(c, r).check().unwrap_err();
        let f = fault([0.0, f64::NAN, 11.0], f64::NAN);
        assert_eq!((f.part, f.unfit), (SpherePart::Center(1), Unfit::NotFinite));
        let f = fault([0.0, 0.0, -11.0], f64::NAN);
        assert_eq!((f.part, f.value, f.unfit), (SpherePart::Center(2), -11.0, Unfit::Beyond));
        assert_eq!(fault([0.0; 3], f64::INFINITY).unfit, Unfit::NotFinite);
        assert_eq!(fault([0.0; 3], 0.0).unfit, Unfit::NotPositive);
        assert_eq!(fault([0.0; 3], -0.0).unfit, Unfit::NotPositive);
        assert_eq!(fault([0.0; 3], -1.0).unfit, Unfit::NotPositive);
        let f = fault([0.0; 3], 10.5);
        assert_eq!((f.part, f.value, f.unfit), (SpherePart::Radius, 10.5, Unfit::Beyond));
        assert_eq!(check_coordinate(f64::NEG_INFINITY), Err(Unfit::NotFinite));
        assert_eq!(check_coordinate(-10.0), Ok(()));
        assert_eq!(check_coordinate(10.000001), Err(Unfit::Beyond));
    }

    #[test]
    fn segment_clearance_is_the_nearest_point_of_the_segment() {
        let s = sphere([0.0, 0.1, 0.0], 0.03);
        let (a, b) = (Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0));
        assert!((segment_clearance(&a, &b, &s, 0.01) - 0.06).abs() < 1e-15);
        // Beyond an end the end is nearest; a point segment is that point.
        let (c, d) = (Vector3::new(0.3, 0.1, 0.0), Vector3::new(0.5, 0.1, 0.0));
        assert!((segment_clearance(&c, &d, &s, 0.0) - 0.27).abs() < 1e-15);
        assert!((segment_clearance(&c, &c, &s, 0.0) - 0.27).abs() < 1e-15);
    }
}
