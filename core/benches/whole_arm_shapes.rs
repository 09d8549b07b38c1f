//! The whole-arm planner on random box scenes: the paper's start and goal on a table 0.16 m
//! below `base` (`config/paper_scene_table.yaml`'s plane) with 2 to 4 boxes of 2-6 cm half
//! extents at random poses in reach (seeded). A scene is feasible when its start and goal poses
//! are (the planner's refusals before planning, `Scene` or `Impossible`, are not); a plan is
//! written only after the planner's own feasibility pass. Each written path is then checked
//! densely by an independent test (8 joint-space samples per segment, 40 points per capsule
//! axis, against the table height and each box by clamping). Times are the thread's CPU time
//! of plan + the tracker's certified path check (`Validity::check_path`).
//! `motomini_cargo bench --bench whole_arm_shapes` (`--quick`: fewer scenes).

use motomini_dik::arm::model::ArmModel;
use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::shape::{Cuboid, Obstacle, Shape, ShapeId};
use motomini_dik::arm::validity::Validity;
use motomini_dik::kinematics::JointVector;
use motomini_dik::planner::random::SplitMix64;
use motomini_dik::planner::whole_arm::{plan_whole_arm, WholeArmError, WholeArmOptions};
use nalgebra::{Rotation3, Vector3};

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::thread_cpu_time_ns;

fn random_box_scene(rng: &mut SplitMix64, base: &Scene) -> Option<Scene> {
    let mut s = base.clone();
    s.shapes.truncate(1);
    s.obstacles.clear();
    let n = 2 + (rng.unit() * 3.0) as usize;
    for i in 0..n {
        let r = 0.12 + 0.2 * rng.unit();
        let a = -1.6 + 3.2 * rng.unit();
        let h = Vector3::new(0.02 + 0.04 * rng.unit(), 0.02 + 0.04 * rng.unit(), 0.02 + 0.04 * rng.unit());
        let center = Vector3::new(r * a.cos(), r * a.sin(), -0.16 + h.z + 0.15 * rng.unit());
        let rotation = Rotation3::from_euler_angles(0.0, 0.0, std::f64::consts::PI * rng.unit());
        let o = Obstacle::new(
            Shape::Box(Cuboid { center_m: center, rotation, half_extents_m: h }),
            ShapeId::new(&format!("box{i}")).unwrap(),
        );
        if [&s.start_m, &s.goal_m].iter().any(|p| o.signed_distance(p) <= 0.01) {
            return None;
        }
        s.shapes.push(o);
    }
    Some(s)
}

fn dense_clearance(model: &ArmModel, scene: &Scene, path: &[JointVector]) -> f64 {
    let radii = model.radii_m().to_vec();
    let mut lowest = f64::INFINITY;
    for w in path.windows(2) {
        for i in 0..=8 {
            let q = w[0] + (w[1] - w[0]) * (i as f64 / 8.0);
            for (link, (a, b)) in model.capsules(&q).iter().enumerate().take(model.capsule_count()) {
                for j in 0..=40 {
                    let x = a + (b - a) * (j as f64 / 40.0);
                    for o in &scene.shapes {
                        let gap = match &o.shape {
                            Shape::Plane(_) if link == 0 && o.under_base => continue,
                            Shape::Plane(p) => p.normal.dot(&(x - p.point_m)),
                            Shape::Box(bx) => {
                                let p = bx.rotation.inverse() * (x - bx.center_m);
                                let h = bx.half_extents_m;
                                (p - Vector3::from_fn(|k, _| p[k].clamp(-h[k], h[k]))).norm()
                            }
                            _ => unreachable!("boxes and planes only"),
                        };
                        lowest = lowest.min(gap - radii[link]);
                    }
                }
            }
        }
    }
    lowest
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let scenes = if quick { 60 } else { 300 };
    let base = Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene_table.yaml")).unwrap();
    println!("\n### Whole arm, random box scenes on a table ({scenes} drawn per seed)\n");
    println!(
        "| seed | feasible | written (feasibility pass) | dense failures | plan + check CPU median (ms) | p95 (ms) |"
    );
    println!("|---|---|---|---|---|---|");
    for seed in [24u64, 25] {
        let mut rng = SplitMix64::new(seed);
        let (mut feasible, mut written, mut failures) = (0, 0, 0);
        let mut times_ms = Vec::new();
        for _ in 0..scenes {
            let Some(scene) = random_box_scene(&mut rng, &base) else { continue };
            let validity = Validity::for_scene(&scene).unwrap();
            let t0 = thread_cpu_time_ns();
            let result = plan_whole_arm(&scene, &WholeArmOptions::default());
            let checked = result.as_ref().map(|plan| validity.check_path(&plan.q_rad).is_ok()).unwrap_or(false);
            let ms = (thread_cpu_time_ns() - t0) as f64 / 1e6;
            match result {
                Err(WholeArmError::Scene { .. } | WholeArmError::Impossible { .. }) => continue,
                Err(_) => feasible += 1,
                Ok(plan) => {
                    feasible += 1;
                    written += 1;
                    times_ms.push(ms);
                    if !checked
                        || dense_clearance(validity.model(), &scene, &plan.q_rad) < scene.arm.min_clearance_m - 1e-4
                    {
                        failures += 1;
                    }
                }
            }
        }
        times_ms.sort_by(f64::total_cmp);
        let at = |p: f64| {
            times_ms.get(((times_ms.len().max(1) - 1) as f64 * p).round() as usize).copied().unwrap_or(f64::NAN)
        };
        println!(
            "| {seed} | {feasible} | {written} ({:.1} %) | {failures} | {:.2} | {:.2} |",
            100.0 * written as f64 / feasible.max(1) as f64,
            at(0.5),
            at(0.95)
        );
    }
}
