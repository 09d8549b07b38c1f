//! The whole-arm checks with boxes, cylinders and a table plane: the paper scene on a table
//! with two boxes is planned and certified, and a dense independent check (capsule axis samples
//! against the table height and each box by clamping, no code of `arm::shape`) finds every link
//! above the table and outside every box; random box scenes (seeded) likewise; the guard's
//! check with 64 shapes of mixed kinds makes no heap allocation.

use std::time::Instant;

use motomini_dik::arm::model::ArmModel;
use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::shape::{Cuboid, Cylinder, Obstacle, Plane, Shape, ShapeId};
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::arm::validity::Validity;
use motomini_dik::dik::guard::{Guard, GuardConfig};
use motomini_dik::kinematics::{ik, tool_down_pose, IkOptions, JointVector};
use motomini_dik::planner::random::SplitMix64;
use motomini_dik::planner::whole_arm::{plan_whole_arm, WholeArmError, WholeArmOptions};
use nalgebra::{Rotation3, Vector3};

use alloc::allocations;
use motomini_dik_test_support::alloc;

const TABLE_Z_M: f64 = -0.16;

fn table_scene() -> Scene {
    Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene_table.yaml")).unwrap()
}

/// Distance of `x` from the box by clamping into it (0 inside).
fn box_gap(b: &Cuboid, x: &Vector3<f64>) -> f64 {
    let p = b.rotation.inverse() * (x - b.center_m);
    let clamped = Vector3::from_fn(|k, _| p[k].clamp(-b.half_extents_m[k], b.half_extents_m[k]));
    (p - clamped).norm()
}

/// The smallest clearance over `k` joint-space samples of every segment of `path`, each capsule's
/// axis sampled 40 times: to the table (moving links: not the base column), the boxes and the
/// spheres.
fn dense_clearance(model: &ArmModel, scene: &Scene, path: &[JointVector], k: usize) -> f64 {
    let radii = model.radii_m().to_vec();
    let mut lowest = f64::INFINITY;
    for w in path.windows(2) {
        for i in 0..=k {
            let q = w[0] + (w[1] - w[0]) * (i as f64 / k as f64);
            for (link, (a, b)) in model.capsules(&q).iter().enumerate().take(model.capsule_count()) {
                for j in 0..=40 {
                    let x = a + (b - a) * (j as f64 / 40.0);
                    for o in &scene.shapes {
                        let gap = match &o.shape {
                            Shape::Plane(_) if link == 0 && o.under_base => continue,
                            Shape::Plane(p) => p.normal.dot(&(x - p.point_m)),
                            Shape::Box(bx) => box_gap(bx, &x),
                            _ => unreachable!("boxes and planes only"),
                        };
                        lowest = lowest.min(gap - radii[link]);
                    }
                    for s in &scene.obstacles {
                        lowest = lowest.min((x - s.center_m).norm() - s.radius_m - radii[link]);
                    }
                }
            }
        }
    }
    lowest
}

#[test]
fn the_paper_scene_on_a_table_with_two_boxes_is_planned_above_the_table_and_certified() {
    let scene = table_scene();
    assert_eq!(scene.shapes.len(), 3);
    let plan = plan_whole_arm(&scene, &WholeArmOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    // Certified by the tracker's own test at the scene's margin, segment by segment.
    let validity = Validity::for_scene(&scene).unwrap();
    let report =
        validity.check_path(&plan.q_rad).unwrap_or_else(|(i, e)| panic!("segment {i}: {}", validity.explain(&e)));
    assert!(report.clearance_m >= scene.arm.min_clearance_m, "{}", report.clearance_m);
    // The independent dense check: no link below the table or in a box, by the margin less
    // the samplings' resolution (3 mm samples, 40 points per capsule axis).
    let dense = dense_clearance(validity.model(), &scene, &plan.q_rad, 8);
    assert!(dense >= scene.arm.min_clearance_m - 1e-4, "dense clearance {dense}");
    // Lowering the table to the goal's height is refused naming the plane.
    let mut high = scene.clone();
    high.shapes[0] = Obstacle::new(
        Shape::Plane(Plane { point_m: Vector3::new(0.0, 0.0, scene.goal_m.z - 0.01), normal: Vector3::z() }),
        ShapeId::new("table").unwrap(),
    )
    .under_base();
    let e = plan_whole_arm(&high, &WholeArmOptions::default()).unwrap_err();
    assert!(e.to_string().contains("plane `table`"), "{e}");
}

/// A random box scene: the paper's start and goal on the table, 2 to 4 boxes of 2-6 cm half
/// extents at random poses in the arm's reach.
fn random_box_scene(rng: &mut SplitMix64, base: &Scene) -> Option<Scene> {
    let mut s = base.clone();
    s.shapes.truncate(1);
    s.obstacles.clear();
    let n = 2 + (rng.unit() * 3.0) as usize;
    for i in 0..n {
        let r = 0.12 + 0.2 * rng.unit();
        let a = -1.6 + 3.2 * rng.unit();
        let h = Vector3::new(0.02 + 0.04 * rng.unit(), 0.02 + 0.04 * rng.unit(), 0.02 + 0.04 * rng.unit());
        let center = Vector3::new(r * a.cos(), r * a.sin(), TABLE_Z_M + h.z + 0.15 * rng.unit());
        let rotation = Rotation3::from_euler_angles(0.0, 0.0, std::f64::consts::PI * rng.unit());
        let o = Obstacle::new(
            Shape::Box(Cuboid { center_m: center, rotation, half_extents_m: h }),
            ShapeId::new(&format!("box{i}")).unwrap(),
        );
        for p in [&s.start_m, &s.goal_m] {
            if o.signed_distance(p) <= 0.01 {
                return None;
            }
        }
        s.shapes.push(o);
    }
    Some(s)
}

#[test]
fn random_box_scenes_are_planned_and_no_written_path_collides() {
    let base = table_scene();
    let mut rng = SplitMix64::new(24);
    let (mut feasible, mut planned, mut colliding) = (0, 0, 0);
    let mut times_ms = Vec::new();
    let mut misses = Vec::new();
    for _ in 0..40 {
        let Some(scene) = random_box_scene(&mut rng, &base) else { continue };
        let started = Instant::now();
        let result = plan_whole_arm(&scene, &WholeArmOptions::default());
        match result {
            Err(WholeArmError::Scene { .. }) | Err(WholeArmError::Impossible { .. }) => continue,
            Err(e) => {
                feasible += 1;
                misses.push(e.to_string());
            }
            Ok(plan) => {
                feasible += 1;
                planned += 1;
                times_ms.push(started.elapsed().as_secs_f64() * 1e3);
                let model = ArmModel::for_scene(&scene, scene.arm.base_column_radius_m).unwrap();
                if dense_clearance(&model, &scene, &plan.q_rad, 4) < scene.arm.min_clearance_m - 1e-4 {
                    colliding += 1;
                }
            }
        }
    }
    times_ms.sort_by(f64::total_cmp);
    let median = times_ms.get(times_ms.len() / 2).copied().unwrap_or(f64::NAN);
    println!("random box scenes: {planned}/{feasible} planned, {colliding} colliding, median plan {median:.1} ms");
    assert!(feasible >= 20, "{feasible} feasible");
    assert_eq!(colliding, 0);
    assert!(planned * 100 >= feasible * 95, "{planned}/{feasible}: {misses:?}");
}

/// 64 obstacles of mixed kinds around the arm: a table, then boxes, cylinders and spheres in a ring.
fn mixed_shapes() -> Vec<Obstacle> {
    let id = |i: usize| ShapeId::new(&format!("s{i}")).unwrap();
    let mut out = vec![Obstacle::new(
        Shape::Plane(Plane { point_m: Vector3::new(0.0, 0.0, TABLE_Z_M), normal: Vector3::z() }),
        id(0),
    )
    .under_base()];
    for i in 1..64 {
        let a = i as f64 / 63.0 * std::f64::consts::TAU;
        let center_m = Vector3::new(0.45 * a.cos(), 0.45 * a.sin(), 0.05 + 0.1 * (3.0 * a).sin());
        let rotation = Rotation3::from_euler_angles(0.3 * a, 0.2, a);
        let shape = match i % 3 {
            0 => Shape::Box(Cuboid { center_m, rotation, half_extents_m: Vector3::new(0.02, 0.03, 0.025) }),
            1 => Shape::Cylinder(Cylinder { center_m, rotation, radius_m: 0.02, half_length_m: 0.03 }),
            _ => Shape::Sphere(Sphere { center_m, radius_m: 0.03 }),
        };
        out.push(Obstacle::new(shape, id(i)));
    }
    out
}

#[test]
fn the_guard_with_64_shapes_of_mixed_kinds_allocates_nothing_per_cycle() {
    let scene = Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap();
    let guard = Guard::for_scene(&scene, GuardConfig::for_scene(&scene)).unwrap().with_shapes(mixed_shapes());
    let chain = guard.model().chain().clone();
    let q0 = ik(&chain, &tool_down_pose(&scene.start_m), &JointVector::zeros(), &IkOptions::default()).unwrap().q_rad;
    let q1 = ik(&chain, &tool_down_pose(&scene.goal_m), &q0, &IkOptions::default()).unwrap().q_rad;
    let step = 0.01 / (q1 - q0).amax() * (q1 - q0);
    assert!(guard.clearance(&q0).clearance_m.is_finite());
    let before = allocations();
    let mut q = q0;
    for _ in 0..200 {
        let v = std::hint::black_box(guard.check(&q, &(q + step), 0.025));
        q = v.q_cmd;
    }
    assert_eq!(allocations() - before, 0, "the guard allocated");
}
