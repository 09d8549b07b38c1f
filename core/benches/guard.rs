//! The online whole-arm clearance guard (`dik::guard`): time of one per-cycle check on the
//! paper scene (config/paper_scene.yaml) at the start pose, and of a whole-path check.
//! `motomini_cargo bench --bench guard` (`--quick`: fewer repetitions).
//!
//! Cases (the guard's verdict is printed beside each): a 10 mrad step far from the obstacles
//! (clear), the same step towards a live sphere 8 mm ahead of the tool (slowed: the scale is
//! searched), a long step that sweeps through a small live sphere between two clear ends
//! (halted by the certification), the clear step with 64 live spheres (the live set's cap)
//! around the arm, the same with 64 fixed shapes of mixed kinds (a table plane, boxes,
//! cylinders, spheres; goal p99 < 25 µs), and the whole-path check of 101 IK samples of the straight tool line
//! start -> goal (it runs into obstacles[0]: the check stops there) and of that line lifted
//! until it is certified.
//!
//! The `obstacles` input: one 10,000-marker message applied to the subscriber's live set and
//! made into the guard's update ([`LiveSet::apply`] + [`LiveSet::snapshot`]): 10,000 spheres on
//! 10,000 keys (over the limit: the set holds), 10,000 modifications of 32 keys (spheres and
//! cubes), and 10,000 markers of which every other one is refused (NaN scale). Goal < 5 ms.
//!
//! Times are the benchmark thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`, the machine is
//! shared): median and p99 over batches of 1000 checks (each batch's mean), goal well under
//! 1 ms (the 25 ms cycle).

// A benchmark reads top to bottom as one scenario: the 80-line rule (clippy.toml) is for the
// library, the nodes and the tools.
#![allow(clippy::too_many_lines)]

use std::hint::black_box;
use std::sync::Arc;

use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::shape::{Cuboid, Cylinder, Obstacle, Plane, Shape, ShapeId};
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::dik::guard::{
    Guard, GuardConfig, LiveSet, LiveSphere, MarkerInput, DEFAULT_MAX_LIVE_SPHERES as MAX_LIVE_SPHERES, MARKER_ADD,
    MARKER_CUBE, MARKER_SPHERE,
};
use motomini_dik::kinematics::{ik, tool_down_pose, IkOptions, JointVector};
use nalgebra::{Rotation3, Vector3};

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::time_us;

fn live(spheres: &[Sphere]) -> Vec<LiveSphere> {
    spheres.iter().enumerate().map(|(i, s)| LiveSphere::fixed(Arc::from("bench"), i as i32, *s)).collect()
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let (batches, per_batch) = if quick { (21, 200) } else { (101, 1000) };
    let scene = Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap();
    let base = Guard::for_scene(&scene, GuardConfig::for_scene(&scene)).unwrap();
    let chain = base.model().chain().clone();
    let ik_at = |p: &Vector3<f64>, seed: &JointVector| {
        ik(&chain, &tool_down_pose(p), seed, &IkOptions::default()).unwrap().q_rad
    };
    let q_start = ik_at(&scene.start_m, &JointVector::zeros());
    let q_goal = ik_at(&scene.goal_m, &q_start);
    // A 10 mrad step (largest joint) towards the goal's configuration: ~0.4 rad/s at 25 ms.
    let dq = q_goal - q_start;
    let step = 0.01 / dq.amax() * dq;
    let q_next = q_start + step;
    let tool = |q: &JointVector| chain.forward(q).translation.vector;
    let (p0, p1) = (tool(&q_start), tool(&q_next));
    let ahead = (p1 - p0).normalize();
    let tool_radius = scene.arm.link_radii[3];

    let mut cases: Vec<(&str, Guard, JointVector)> = Vec::new();
    cases.push(("clear step, paper scene", base.clone(), q_next));
    let mut slowed = base.clone();
    slowed.set_live(live(&[Sphere { center_m: p0 + ahead * (0.02 + tool_radius + 0.008), radius_m: 0.02 }])).unwrap();
    cases.push(("step towards a live sphere 8 mm ahead", slowed, q_next));
    // (Without the scene's spheres, which the long step's end would approach: the approach
    // limit would shorten it first.)
    let mut through = Guard::new(base.model().clone(), &scene.frame, &[], base.config().clone()).unwrap();
    // A step long enough to carry the tool 80 mm, a 5 mm sphere half way: both ends clear.
    let k = (1..200).find(|&k| (tool(&(q_start + k as f64 * step)) - p0).norm() > 0.08).unwrap() as f64;
    through.set_live(live(&[Sphere { center_m: 0.5 * (p0 + tool(&(q_start + k * step))), radius_m: 0.005 }])).unwrap();
    cases.push(("a long step sweeping through a live sphere (that sphere only)", through, q_start + k * step));
    let mut many = base.clone();
    let ring: Vec<Sphere> = (0..MAX_LIVE_SPHERES)
        .map(|i| {
            let a = i as f64 / MAX_LIVE_SPHERES as f64 * std::f64::consts::TAU;
            Sphere {
                center_m: Vector3::new(0.45 * a.cos(), 0.45 * a.sin(), 0.05 + 0.1 * (3.0 * a).sin()),
                radius_m: 0.03,
            }
        })
        .collect();
    many.set_live(live(&ring)).unwrap();
    cases.push(("clear step, paper scene + 64 live spheres", many, q_next));
    // 64 fixed shapes of mixed kinds: the table under the base, then boxes, cylinders and
    // spheres on the same ring.
    let mut shapes = vec![Obstacle::new(
        Shape::Plane(Plane { point_m: Vector3::new(0.0, 0.0, -0.16), normal: Vector3::z() }),
        ShapeId::new("table").unwrap(),
    )
    .under_base()];
    for (i, s) in ring.iter().enumerate().skip(1) {
        let rotation = Rotation3::from_euler_angles(0.3 * i as f64, 0.2, 0.1 * i as f64);
        let center_m = s.center_m;
        let shape = match i % 3 {
            0 => Shape::Box(Cuboid { center_m, rotation, half_extents_m: Vector3::new(0.02, 0.03, 0.025) }),
            1 => Shape::Cylinder(Cylinder { center_m, rotation, radius_m: 0.02, half_length_m: 0.03 }),
            _ => Shape::Sphere(*s),
        };
        shapes.push(Obstacle::new(shape, ShapeId::new(&format!("s{i}")).unwrap()));
    }
    let mixed = base.clone().with_shapes(shapes);
    cases.push(("clear step, paper scene + 64 shapes (table, boxes, cylinders, spheres)", mixed, q_next));

    println!("\n### Whole-arm guard: one check on the paper scene (margin {} mm, slow below {} mm), {batches} batches of {per_batch}\n", base.config().margin_m * 1e3, base.config().slow_distance_m * 1e3);
    println!("| case | verdict | clearance at q_prev (mm) | scale | check CPU median (µs) | p99 of batch means (µs) |");
    println!("|---|---|---|---|---|---|");
    let mut worst_us: f64 = 0.0;
    for (name, guard, q_next) in &cases {
        let v = guard.check(&q_start, q_next, 0.025);
        let (median, p99) = time_us(batches, per_batch, || {
            black_box(guard.check(black_box(&q_start), black_box(q_next), 0.025));
        });
        worst_us = worst_us.max(p99);
        let verdict = v.to_string();
        let verdict = verdict.split(':').next().unwrap_or_default();
        println!("| {name} | {verdict} | {:.2} | {:.3} | {median:.2} | {p99:.2} |", v.clearance_prev_m * 1e3, v.scale);
    }
    // Whole paths: 101 IK samples (tool down) of the straight line start -> goal, which runs
    // into obstacles[0], and of the same line lifted until the whole arm clears both spheres.
    let line = |lift_m: f64| -> Vec<JointVector> {
        let up = Vector3::new(0.0, 0.0, lift_m);
        (0..=100)
            .scan(q_start, |seed, k| {
                let q = ik_at(&(scene.start_m + up + (scene.goal_m - scene.start_m) * (k as f64 / 100.0)), seed);
                *seed = q;
                Some(q)
            })
            .collect()
    };
    let lift =
        (0..=30).map(|i| i as f64 * 0.005).find(|&h| base.check_path(&line(h)).is_ok()).expect("a lifted line clears");
    for (name, path) in [
        ("the straight line start -> goal".to_string(), line(0.0)),
        (format!("the line lifted {:.0} mm", lift * 1e3), line(lift)),
    ] {
        let outcome = match base.check_path(&path) {
            Ok(lb) => format!("certified, {:.2} mm", lb * 1e3),
            Err(e) => format!("segment {} within the margin", e.segment),
        };
        let (median, p99) = time_us(batches, (per_batch / 20).max(1), || {
            black_box(base.check_path(black_box(&path)).is_ok());
        });
        println!("| whole-path check, 101 IK samples of {name} | {outcome} | | | {median:.2} | {p99:.2} |");
    }
    // The obstacles input: 10,000 markers a message.
    println!("\n### The `obstacles` input: one message of 10,000 markers applied and snapshotted\n");
    println!("| message | spheres after | holds | CPU median (ms) | p99 (ms) |");
    println!("|---|---|---|---|---|");
    let marker = |id: i32, kind: i32, d: f64| MarkerInput {
        frame_id: "base",
        stamp_s: 0.0,
        ns: "bench",
        id,
        kind,
        action: MARKER_ADD,
        position_m: [0.3 + 1e-5 * id as f64, 0.1, 0.2],
        orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        scale_m: [d; 3],
        points_m: &[],
    };
    let messages: [(&str, Vec<MarkerInput>); 3] = [
        ("10,000 spheres, 10,000 keys", (0..10_000).map(|i| marker(i, MARKER_SPHERE, 0.02)).collect()),
        (
            "10,000 modifications of 32 keys (spheres, cubes)",
            (0..10_000).map(|i| marker(i % 32, if i % 2 == 0 { MARKER_SPHERE } else { MARKER_CUBE }, 0.02)).collect(),
        ),
        (
            "10,000 markers, every other one refused (NaN scale)",
            (0..10_000).map(|i| marker(i % 64, MARKER_SPHERE, if i % 2 == 0 { 0.02 } else { f64::NAN })).collect(),
        ),
    ];
    let mut worst_ms: f64 = 0.0;
    for (name, markers) in &messages {
        let mut probe = LiveSet::new(MAX_LIVE_SPHERES);
        probe.apply("base", markers);
        let after = probe.snapshot();
        let (median, p99) = time_us(if quick { 11 } else { 51 }, 1, || {
            let mut set = LiveSet::new(MAX_LIVE_SPHERES);
            black_box(set.apply("base", black_box(markers)));
            black_box(set.snapshot());
        });
        worst_ms = worst_ms.max(p99 / 1e3);
        println!(
            "| {name} | {} | {} | {:.3} | {:.3} |",
            probe.sphere_count(),
            if after.hold.is_some() { "yes" } else { "no" },
            median / 1e3,
            p99 / 1e3
        );
    }
    println!("\nobstacles summary: a 10,000-marker message at most {worst_ms:.2} ms (p99) [goal < 5 ms]");
    println!(
        "\nguard summary: one per-cycle check at most {worst_us:.1} µs (p99 of batch means) [goal well under 1000 µs]"
    );
}
