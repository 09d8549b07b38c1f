//! The shapes' distances against oracles that share none of their code: a dense sampling of
//! the segment against a dense sampling of the shape's surface (and an inside test).

use nalgebra::{Rotation3, Vector3};
use proptest::prelude::*;

use super::*;

fn v(x: [f64; 3]) -> Vector3<f64> {
    Vector3::from(x)
}

fn id(text: &str) -> ShapeId {
    ShapeId::new(text).unwrap()
}

/// Points on the box's surface, `n` per edge of each face, in the planning frame.
fn box_surface(b: &Cuboid, n: usize) -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    let h = b.half_extents_m;
    for axis in 0..3 {
        for side in [-1.0, 1.0] {
            for i in 0..=n {
                for j in 0..=n {
                    let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
                    let mut p = Vector3::zeros();
                    p[axis] = side * h[axis];
                    p[u] = h[u] * (2.0 * i as f64 / n as f64 - 1.0);
                    p[w] = h[w] * (2.0 * j as f64 / n as f64 - 1.0);
                    out.push(b.center_m + b.rotation * p);
                }
            }
        }
    }
    out
}

/// Points on the cylinder's surface: its side and both caps.
fn cylinder_surface(c: &Cylinder, n: usize) -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    for i in 0..4 * n {
        let a = std::f64::consts::TAU * i as f64 / (4 * n) as f64;
        for j in 0..=n {
            let z = c.half_length_m * (2.0 * j as f64 / n as f64 - 1.0);
            out.push(c.center_m + c.rotation * Vector3::new(c.radius_m * a.cos(), c.radius_m * a.sin(), z));
            let rho = c.radius_m * j as f64 / n as f64;
            for z in [-c.half_length_m, c.half_length_m] {
                out.push(c.center_m + c.rotation * Vector3::new(rho * a.cos(), rho * a.sin(), z));
            }
        }
    }
    out
}

/// Whether `x` is inside the shape, by its definition (no distance code).
fn inside(o: &Obstacle, x: &Vector3<f64>) -> bool {
    match &o.shape {
        Shape::Sphere(s) => (x - s.center_m).norm() < s.radius_m,
        Shape::Box(b) => {
            let p = b.rotation.inverse() * (x - b.center_m);
            (0..3).all(|k| p[k].abs() < b.half_extents_m[k])
        }
        Shape::Cylinder(c) => {
            let p = c.rotation.inverse() * (x - c.center_m);
            p.x.hypot(p.y) < c.radius_m && p.z.abs() < c.half_length_m
        }
        Shape::Plane(p) => p.normal.dot(&(x - p.point_m)) < 0.0,
    }
}

/// The oracle: over `k` samples of the segment, the distance to the nearest surface sample
/// (the segment's samples outside), or -0 when a sample is inside; less the capsule radius.
fn oracle(o: &Obstacle, surface: &[Vector3<f64>], a: &Vector3<f64>, b: &Vector3<f64>, r: f64, k: usize) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..=k {
        let x = a + (b - a) * (i as f64 / k as f64);
        if inside(o, &x) {
            return -r;
        }
        for p in surface {
            best = best.min((x - p).norm());
        }
    }
    best - r
}

fn cuboid(c: [f64; 3], rpy: [f64; 3], h: [f64; 3]) -> Obstacle {
    let rotation = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
    Obstacle::new(Shape::Box(Cuboid { center_m: v(c), rotation, half_extents_m: v(h) }), id("b"))
}

fn cylinder(c: [f64; 3], rpy: [f64; 3], r: f64, h: f64) -> Obstacle {
    let rotation = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
    Obstacle::new(Shape::Cylinder(Cylinder { center_m: v(c), rotation, radius_m: r, half_length_m: h }), id("c"))
}

#[test]
fn the_closed_cases_are_exact() {
    // A unit box at the origin: a segment above it along x, 0.2 m over the top face.
    let b = cuboid([0.0; 3], [0.0; 3], [0.1, 0.2, 0.3]);
    let d = b.capsule_clearance(&v([-1.0, 0.0, 0.5]), &v([1.0, 0.0, 0.5]), 0.01);
    assert!((d - 0.19).abs() < 1e-12, "{d}");
    // Past a corner: the distance to the corner.
    let d = b.capsule_clearance(&v([0.2, 0.3, 0.4]), &v([0.2, 0.3, 0.4]), 0.0);
    assert!((d - (0.01f64 + 0.01 + 0.01).sqrt()).abs() < 1e-12, "{d}");
    // Through the centre: as deep as the nearest face (0.1 m).
    let d = b.capsule_clearance(&v([0.0, 0.0, -0.05]), &v([0.0, 0.0, 0.05]), 0.0);
    assert!((d + 0.1).abs() < 1e-12, "{d}");
    // The plane: the lower end's height.
    let table =
        Obstacle::new(Shape::Plane(Plane { point_m: v([0.0, 0.0, -0.16]), normal: v([0.0, 0.0, 1.0]) }), id("t"));
    let d = table.capsule_clearance(&v([0.1, 0.0, 0.0]), &v([0.2, 0.0, -0.15]), 0.005);
    assert!((d - 0.005).abs() < 1e-15, "{d}");
    assert_eq!(table.bound_clearance(&v([0.0; 3]), &v([0.0; 3]), 0.0), f64::NEG_INFINITY);
    // A cylinder standing on z: beside it, on its axis above it, inside it.
    let c = cylinder([0.3, 0.0, 0.0], [0.0; 3], 0.05, 0.1);
    let d = c.capsule_clearance(&v([0.0, 0.0, -0.05]), &v([0.0, 0.0, 0.05]), 0.0);
    assert!((d - 0.25).abs() < 1e-12, "{d}");
    let d = c.capsule_clearance(&v([0.3, 0.0, 0.2]), &v([0.3, 0.0, 0.5]), 0.0);
    assert!((d - 0.1).abs() < 1e-12, "{d}");
    let d = c.capsule_clearance(&v([0.3, 0.0, 0.0]), &v([0.31, 0.0, 0.0]), 0.0);
    assert!((d + 0.05).abs() < 1e-12, "{d}");
    assert_eq!(format!("{}", c.name()), "cylinder `c`");
}

#[test]
fn ids_are_fixed_size_and_cut_at_a_character_boundary() {
    assert_eq!(id("left_box").as_str(), "left_box");
    assert!(ShapeId::new(&"x".repeat(MAX_ID_BYTES + 1)).is_none());
    let long = "é".repeat(30);
    let cut = ShapeId::truncated(&long);
    assert!(cut.as_str().len() <= MAX_ID_BYTES && long.starts_with(cut.as_str()));
}

fn arb_point() -> impl Strategy<Value = [f64; 3]> {
    [-0.4..0.4f64, -0.4..0.4f64, -0.4..0.4f64]
}
fn arb_rpy() -> impl Strategy<Value = [f64; 3]> {
    [-3.2..3.2f64, -1.5..1.5f64, -3.2..3.2f64]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]

    /// The clearance is never above the sampled truth and within the samplings' resolution below it.
    #[test]
    fn box_clearance_matches_dense_sampling(
        c in arb_point(), rpy in arb_rpy(), h in [0.01..0.15f64, 0.01..0.15f64, 0.01..0.15f64],
        a in arb_point(), b in arb_point(), r in 0.0..0.03f64,
    ) {
        let o = cuboid(c, rpy, h);
        let Shape::Box(geom) = o.shape else { unreachable!() };
        let n = 40;
        let surface = box_surface(&geom, n);
        let (a, b) = (v(a), v(b));
        let got = o.capsule_clearance(&a, &b, r);
        let k = 200;
        let truth = oracle(&o, &surface, &a, &b, r, k);
        // Surface grid spacing and segment sample spacing bound the oracle's error.
        let spacing = 2.0 * h.iter().cloned().fold(0.0, f64::max) / n as f64;
        let slack = spacing + (b - a).norm() / k as f64;
        if truth > -r {
            prop_assert!(got <= truth + 1e-12, "got {got} above sampled {truth}");
            prop_assert!(got >= truth - slack, "got {got} far below sampled {truth}");
        } else {
            prop_assert!(got <= -r + 1e-12, "a segment through the box: {got}");
        }
        prop_assert!(o.bound_clearance(&a, &b, r) <= got + 1e-12);
    }

    #[test]
    fn cylinder_clearance_matches_dense_sampling(
        c in arb_point(), rpy in arb_rpy(), radius in 0.01..0.12f64, half in 0.01..0.15f64,
        a in arb_point(), b in arb_point(), r in 0.0..0.03f64,
    ) {
        let o = cylinder(c, rpy, radius, half);
        let Shape::Cylinder(geom) = o.shape else { unreachable!() };
        let n = 30;
        let surface = cylinder_surface(&geom, n);
        let (a, b) = (v(a), v(b));
        let got = o.capsule_clearance(&a, &b, r);
        let k = 200;
        let truth = oracle(&o, &surface, &a, &b, r, k);
        let spacing = (std::f64::consts::TAU * radius / (4 * n) as f64).max(2.0 * half.max(radius) / n as f64);
        let slack = spacing + (b - a).norm() / k as f64;
        if truth > -r {
            prop_assert!(got <= truth + 1e-12, "got {got} above sampled {truth}");
            prop_assert!(got >= truth - slack, "got {got} far below sampled {truth}");
        } else {
            prop_assert!(got <= -r + 1e-12, "a segment through the cylinder: {got}");
        }
        prop_assert!(o.bound_clearance(&a, &b, r) <= got + 1e-12);
    }

    /// Inside, the clearance is the deepest point's depth: at most every sampled point's signed distance.
    #[test]
    fn the_segment_minimum_is_a_lower_bound_of_every_sample(
        c in arb_point(), rpy in arb_rpy(), h in [0.01..0.3f64, 0.01..0.3f64, 0.01..0.3f64],
        a in arb_point(), b in arb_point(),
    ) {
        for o in [cuboid(c, rpy, h), cylinder(c, rpy, h[0], h[1])] {
            let (a, b) = (v(a), v(b));
            let got = o.capsule_clearance(&a, &b, 0.0);
            let sampled = (0..=1000)
                .map(|i| o.signed_distance(&(a + (b - a) * (i as f64 / 1000.0))))
                .fold(f64::INFINITY, f64::min);
            prop_assert!(got <= sampled + 1e-12 && got >= sampled - (b - a).norm() / 1000.0, "{got} {sampled}");
        }
    }
}

#[test]
fn a_shape_farther_than_the_floor_stops_early_with_a_bound_not_below_it() {
    let b = cuboid([0.0; 3], [0.3, 0.2, 0.1], [0.05, 0.05, 0.05]);
    let (p, q) = (v([0.4, -0.3, 0.2]), v([0.4, 0.3, 0.25]));
    let exact = b.capsule_clearance(&p, &q, 0.01);
    for floor in [exact - 0.1, exact - 1e-6, exact + 1e-6, exact + 0.1, 0.0] {
        let got = b.capsule_clearance_below(&p, &q, 0.01, floor);
        assert!(got <= exact + 1e-15, "floor {floor}: {got} above {exact}");
        if exact < floor {
            assert!((got - exact).abs() < 1e-9, "below the floor the clearance itself: {got} {exact}");
        } else {
            assert!(got >= floor - 1e-12 || (got - exact).abs() < 1e-9, "floor {floor}: {got}");
        }
    }
}
