//! Obstacle shapes beyond spheres and the one clearance of a link capsule to any of them.
//!
//! An [`Obstacle`] is a [`Shape`] with a name ([`ShapeId`], the scene's `shapes[i].id`): a
//! sphere, a box ([`Cuboid`], any pose), a [`Cylinder`] (any pose) or a half-space
//! ([`Plane`], the table: solid on the side opposite its normal). [`Obstacle::capsule_clearance`]
//! is the distance from a capsule (axis segment a -> b, radius r) to the shape, less r:
//! negative inside (the signed distance of the axis, so a capsule of radius 0 through a box is
//! below a margin of 0).
//!
//! **How it is computed.** Every shape has an exact signed distance field φ (1-Lipschitz,
//! convex: the shapes are convex), so along the segment f(t) = φ(a + t (b - a)) is convex and
//! |b - a|-Lipschitz in t. The sphere ([`segment_clearance`]) and the plane (the smaller of
//! the ends' heights) have closed forms. For the box and the cylinder f is minimised by golden
//! section ([`GOLDEN_ITERATIONS`]): a convex function keeps a minimiser in the bracket, so
//! the true minimum is at least f(midpoint) - |b - a| (width / 2), and that lower bound is
//! returned (within [`SEGMENT_TOLERANCE_M`] of the true distance). The clearance is therefore
//! never above the true one: the certification of [`super::swept`] stays a proof.
//! [`Obstacle::bound_clearance`] is a cheaper lower bound (the shape's bounding sphere) that
//! lets a caller skip the exact computation for a shape that cannot be the nearest.
//!
//! Fixed-size nalgebra types; no heap allocation.

use std::fmt;

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::sphere::{segment_clearance, Sphere};

/// Golden-section steps of a box or cylinder distance: the bracket shrinks to 0.618^60 ≈ 3e-13
/// of the segment.
pub const GOLDEN_ITERATIONS: usize = 60;
/// Largest amount (m) by which [`Obstacle::capsule_clearance`] of a box or cylinder is below
/// the true clearance for a segment of up to 1 m (the bracket left after [`GOLDEN_ITERATIONS`]).
pub const SEGMENT_TOLERANCE_M: f64 = 1e-12;
/// Longest [`ShapeId`] (bytes).
pub const MAX_ID_BYTES: usize = 47;

/// A box: centre, orientation (its axes in the planning frame: columns of `rotation`) and
/// half-extents along its own axes (m, each > 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cuboid {
    pub center_m: Vector3<f64>,
    pub rotation: Rotation3<f64>,
    pub half_extents_m: Vector3<f64>,
}

/// A finite solid cylinder about its own z axis: centre, orientation, radius and half-length
/// along the axis (m, both > 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    pub center_m: Vector3<f64>,
    pub rotation: Rotation3<f64>,
    pub radius_m: f64,
    pub half_length_m: f64,
}

/// A half-space: the solid is every x with `normal · (x - point) < 0` (a table top with its
/// normal up). `normal` is a unit vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub point_m: Vector3<f64>,
    pub normal: Vector3<f64>,
}

/// The geometry of an obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    Sphere(Sphere),
    Box(Cuboid),
    Cylinder(Cylinder),
    Plane(Plane),
}

/// What kind of shape an obstacle is (its word in scene files and refusals).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShapeKind {
    Sphere,
    Box,
    Cylinder,
    Plane,
}

impl ShapeKind {
    /// The scene file's `kind` word.
    pub fn word(self) -> &'static str {
        match self {
            ShapeKind::Sphere => "sphere",
            ShapeKind::Box => "box",
            ShapeKind::Cylinder => "cylinder",
            ShapeKind::Plane => "plane",
        }
    }
}

impl fmt::Display for ShapeKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.word())
    }
}

/// An obstacle's name, fixed-size (copied into every refusal without allocating): at most
/// [`MAX_ID_BYTES`] bytes of UTF-8.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct ShapeId {
    len: u8,
    bytes: [u8; MAX_ID_BYTES],
}

impl ShapeId {
    /// `text` as an id; `None` when it is longer than [`MAX_ID_BYTES`].
    pub fn new(text: &str) -> Option<ShapeId> {
        let n = text.len();
        if n > MAX_ID_BYTES {
            return None;
        }
        let mut bytes = [0; MAX_ID_BYTES];
        bytes[..n].copy_from_slice(text.as_bytes());
        Some(ShapeId { len: n as u8, bytes })
    }

    /// `text` cut at a character boundary to fit (a live marker's namespace and id).
    pub fn truncated(text: &str) -> ShapeId {
        let mut end = text.len().min(MAX_ID_BYTES);
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        ShapeId::new(&text[..end]).unwrap_or(ShapeId { len: 0, bytes: [0; MAX_ID_BYTES] })
    }

    pub fn as_str(&self) -> &str {
        // The bytes are a prefix of a str cut at a character boundary.
        std::str::from_utf8(&self.bytes[..self.len as usize]).unwrap_or("")
    }
}

impl fmt::Debug for ShapeId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

impl fmt::Display for ShapeId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// An obstacle's kind and id, as refusals name it: "box `left_box`".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShapeName {
    pub kind: ShapeKind,
    pub id: ShapeId,
}

impl fmt::Display for ShapeName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} `{}`", self.kind, self.id)
    }
}

/// A named shape the arm is kept from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    pub shape: Shape,
    pub id: ShapeId,
    /// The arm's base stands on this shape (a table plane under the base): the capsules only
    /// joint 1 moves (the base column and the turret on it) are not checked against it; every
    /// link joint 2 or later moves is.
    pub under_base: bool,
    /// Radius (m) of a sphere about [`Obstacle::bound_center_m`] enclosing the shape (+∞ for a plane).
    bound_radius_m: f64,
}

impl Obstacle {
    /// `shape` named `id`; the shape's numbers are the caller's to check (the scene parser and
    /// the marker reader do).
    pub fn new(shape: Shape, id: ShapeId) -> Obstacle {
        let bound_radius_m = match &shape {
            Shape::Sphere(s) => s.radius_m,
            Shape::Box(b) => b.half_extents_m.norm(),
            Shape::Cylinder(c) => c.radius_m.hypot(c.half_length_m),
            Shape::Plane(_) => f64::INFINITY,
        };
        Obstacle { shape, id, under_base: false, bound_radius_m }
    }

    /// The same obstacle with the base standing on it ([`Obstacle::under_base`]).
    pub fn under_base(mut self) -> Obstacle {
        self.under_base = true;
        self
    }

    pub fn kind(&self) -> ShapeKind {
        match self.shape {
            Shape::Sphere(_) => ShapeKind::Sphere,
            Shape::Box(_) => ShapeKind::Box,
            Shape::Cylinder(_) => ShapeKind::Cylinder,
            Shape::Plane(_) => ShapeKind::Plane,
        }
    }

    pub fn name(&self) -> ShapeName {
        ShapeName { kind: self.kind(), id: self.id }
    }

    fn bound_center_m(&self) -> Vector3<f64> {
        match &self.shape {
            Shape::Sphere(s) => s.center_m,
            Shape::Box(b) => b.center_m,
            Shape::Cylinder(c) => c.center_m,
            Shape::Plane(p) => p.point_m,
        }
    }

    /// Signed distance (m) of point `x` from the shape: > 0 outside, < 0 inside.
    pub fn signed_distance(&self, x: &Vector3<f64>) -> f64 {
        match &self.shape {
            Shape::Sphere(s) => (x - s.center_m).norm() - s.radius_m,
            Shape::Box(b) => box_distance(&(b.rotation.inverse() * (x - b.center_m)), &b.half_extents_m),
            Shape::Cylinder(c) => {
                cylinder_distance(&(c.rotation.inverse() * (x - c.center_m)), c.radius_m, c.half_length_m)
            }
            Shape::Plane(p) => p.normal.dot(&(x - p.point_m)),
        }
    }

    /// A lower bound (m) of [`Obstacle::capsule_clearance`]: the clearance to the shape's
    /// bounding sphere (-∞ for a plane, which has none).
    #[inline]
    pub fn bound_clearance(&self, a: &Vector3<f64>, b: &Vector3<f64>, r_capsule_m: f64) -> f64 {
        if self.bound_radius_m.is_infinite() {
            return f64::NEG_INFINITY;
        }
        let bound = Sphere { center_m: self.bound_center_m(), radius_m: self.bound_radius_m };
        segment_clearance(a, b, &bound, r_capsule_m)
    }

    /// Smallest distance (m) from the capsule with axis `a` -> `b` and radius `r_capsule_m` to
    /// the shape (module doc): exact for a sphere and a plane, at most
    /// [`SEGMENT_TOLERANCE_M`] below it for a box or a cylinder; negative inside.
    #[inline]
    pub fn capsule_clearance(&self, a: &Vector3<f64>, b: &Vector3<f64>, r_capsule_m: f64) -> f64 {
        self.capsule_clearance_below(a, b, r_capsule_m, f64::INFINITY)
    }

    /// [`Obstacle::capsule_clearance`] where it is below `above_m` (m); where it is not, any
    /// lower bound of it that is at least `above_m` (the search stops as soon as the bracket's
    /// bound shows the minimum cannot be below: a shape that is not a capsule's nearest costs
    /// a few steps).
    #[inline]
    pub fn capsule_clearance_below(&self, a: &Vector3<f64>, b: &Vector3<f64>, r_capsule_m: f64, above_m: f64) -> f64 {
        let stop = above_m + r_capsule_m;
        match &self.shape {
            Shape::Sphere(s) => segment_clearance(a, b, s, r_capsule_m),
            Shape::Plane(p) => p.normal.dot(&(a - p.point_m)).min(p.normal.dot(&(b - p.point_m))) - r_capsule_m,
            Shape::Box(c) => {
                let (la, lb) = local(&c.rotation, &c.center_m, a, b);
                let h = c.half_extents_m;
                segment_minimum(&la, &lb, |p| box_distance(p, &h), stop).1 - r_capsule_m
            }
            Shape::Cylinder(c) => {
                let (la, lb) = local(&c.rotation, &c.center_m, a, b);
                let (r, h) = (c.radius_m, c.half_length_m);
                segment_minimum(&la, &lb, |p| cylinder_distance(p, r, h), stop).1 - r_capsule_m
            }
        }
    }

    /// Where on the capsule's axis the shape is nearest: the fraction t of a -> b, the
    /// clearance there (as [`Obstacle::capsule_clearance`]) and the unit direction in which the
    /// shape's distance grows fastest at that point (away from the shape; zero where undefined).
    /// For a planner's repulsion.
    pub fn nearest_on_capsule(&self, a: &Vector3<f64>, b: &Vector3<f64>, r_capsule_m: f64) -> (f64, f64, Vector3<f64>) {
        let mut clearance = None;
        let t = match &self.shape {
            Shape::Sphere(s) => {
                let ab = b - a;
                let len2 = ab.norm_squared();
                if len2 > 0.0 {
                    ((s.center_m - a).dot(&ab) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            }
            Shape::Plane(p) => {
                if p.normal.dot(&(b - a)) < 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
            Shape::Box(c) => {
                let (la, lb) = local(&c.rotation, &c.center_m, a, b);
                let h = c.half_extents_m;
                let (t, lower) = segment_minimum(&la, &lb, |p| box_distance(p, &h), f64::INFINITY);
                clearance = Some(lower - r_capsule_m);
                t
            }
            Shape::Cylinder(c) => {
                let (la, lb) = local(&c.rotation, &c.center_m, a, b);
                let (r, h) = (c.radius_m, c.half_length_m);
                let (t, lower) = segment_minimum(&la, &lb, |p| cylinder_distance(p, r, h), f64::INFINITY);
                clearance = Some(lower - r_capsule_m);
                t
            }
        };
        let x = a + t * (b - a);
        const H: f64 = 1e-7;
        let g = Vector3::from_fn(|k, _| {
            let mut e = Vector3::zeros();
            e[k] = H;
            self.signed_distance(&(x + e)) - self.signed_distance(&(x - e))
        });
        let n = g.norm();
        let direction = if n > 0.0 { g / n } else { Vector3::zeros() };
        (t, clearance.unwrap_or_else(|| self.capsule_clearance(a, b, r_capsule_m)), direction)
    }
}

/// The segment's ends in the shape's own frame.
#[inline]
fn local(
    rotation: &Rotation3<f64>,
    center: &Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let inverse: Matrix3<f64> = rotation.matrix().transpose();
    (inverse * (a - center), inverse * (b - center))
}

/// Signed distance of `p` (box frame) from the box of half-extents `h`.
#[inline]
fn box_distance(p: &Vector3<f64>, h: &Vector3<f64>) -> f64 {
    let q = p.abs() - h;
    let outside = q.sup(&Vector3::zeros()).norm();
    outside + q.max().min(0.0)
}

/// Signed distance of `p` (cylinder frame, axis z) from the cylinder of radius `r` and
/// half-length `h`.
#[inline]
fn cylinder_distance(p: &Vector3<f64>, r: f64, h: f64) -> f64 {
    let radial = p.x.hypot(p.y) - r;
    let axial = p.z.abs() - h;
    let outside = radial.max(0.0).hypot(axial.max(0.0));
    outside + radial.max(axial).min(0.0)
}

/// A certified lower bound of min over t in [0, 1] of `phi(a + t (b - a))` for a convex,
/// 1-Lipschitz `phi` (module doc): golden section, then the midpoint's value less the
/// Lipschitz constant times the half bracket. Returns the midpoint t and the bound. Stops early
/// with a bound >= `stop` once the bracket shows the minimum is not below `stop` (a minimiser
/// lies in the bracket, where f >= f(c) - L (hi - lo)).
#[inline]
fn segment_minimum(a: &Vector3<f64>, b: &Vector3<f64>, phi: impl Fn(&Vector3<f64>) -> f64, stop: f64) -> (f64, f64) {
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let d = b - a;
    let length = d.norm();
    let f = |t: f64| phi(&(a + t * d));
    if length == 0.0 {
        return (0.0, f(0.0));
    }
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let mut c = hi - INV_PHI * (hi - lo);
    let mut e = lo + INV_PHI * (hi - lo);
    let (mut fc, mut fe) = (f(c), f(e));
    for _ in 0..GOLDEN_ITERATIONS {
        let floor = fc.min(fe) - length * (hi - lo);
        if floor >= stop {
            return (0.5 * (lo + hi), floor);
        }
        if fc <= fe {
            hi = e;
            e = c;
            fe = fc;
            c = hi - INV_PHI * (hi - lo);
            fc = f(c);
        } else {
            lo = c;
            c = e;
            fc = fe;
            e = lo + INV_PHI * (hi - lo);
            fe = f(e);
        }
    }
    let m = 0.5 * (lo + hi);
    (m, f(m) - length * 0.5 * (hi - lo))
}

#[cfg(test)]
#[path = "shape_tests.rs"]
mod tests;
