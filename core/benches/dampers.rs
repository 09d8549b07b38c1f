//! The velocity dampers (`dik::law::damper`): time of one [`Dampers::solve`] (the damper rows
//! of every capsule against every obstacle within d_i, then the QP) at the paper scene's start
//! pose (config/paper_scene.yaml, tool down), the task a 50 mm/s tool twist towards the goal.
//! `motomini_cargo bench -p motomini_dik --bench dampers` (`--quick`: fewer repetitions).
//!
//! Cases: no obstacle within d_i (the DLS step, no QP step), the paper scene's two spheres,
//! and the scene with 4, 16 and 32 live spheres near the wrist, forearm and upper arm, each
//! 12-40 mm from its link, all from one side (+y, where the arm can give way), coming at it at 0.2 m/s (their dampers bind: at most 6 rows can
//! be active at once in 6 joint velocities). The rows built, the rows active at the answer and
//! the QP's steps are printed beside each.
//!
//! Times are the benchmark thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`, the machine is
//! shared): median and p99 over batches of 200 solves (each batch's mean), goal p99 < 1 ms
//! (the 25 ms cycle).

// A benchmark reads top to bottom as one scenario: the 80-line rule (clippy.toml) is for the
// library, the nodes and the tools.
#![allow(clippy::too_many_lines)]

use std::hint::black_box;

use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::dik::guard::{Guard, GuardConfig};
use motomini_dik::dik::law::damper::{DamperConfig, DamperObstacles, DamperTask, Dampers, VelocityBox};
use motomini_dik::kinematics::{ik, tool_down_pose, IkOptions, JointVector};
use nalgebra::{Vector3, Vector6};

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::time_us;

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let (batches, per_batch) = if quick { (21, 50) } else { (101, 200) };
    let scene = Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap();
    let guard_config = GuardConfig::for_scene(&scene);
    let guard = Guard::for_scene(&scene, guard_config.clone()).unwrap();
    let model = guard.model().clone();
    let chain = model.chain().clone();
    let q = ik(&chain, &tool_down_pose(&scene.start_m), &JointVector::zeros(), &IkOptions::default()).unwrap().q_rad;
    let (_, jacobian) = chain.forward_and_jacobian(&q);
    let toward_goal = (scene.goal_m - scene.start_m).normalize() * 0.05;
    let twist = Vector6::new(toward_goal.x, toward_goal.y, toward_goal.z, 0.0, 0.0, 0.0);
    let task = DamperTask::dls(&jacobian, 0.05, &twist).unwrap();
    let limiter = JointLimiter::with_defaults(&chain).unwrap();
    let bounds = VelocityBox::of_limiter(&limiter, &q, 0.025);
    let config = DamperConfig::with_margin(guard_config.margin_m);
    let mut dampers = Dampers::new(config).unwrap();

    // Live spheres around the arm's last three capsules, each coming at its link at 0.2 m/s.
    let state = model.state(&q);
    let links = model.capsule_count();
    let live = |n: usize| -> (Vec<Sphere>, Vec<Vector3<f64>>) {
        (0..n)
            .map(|i| {
                let link = links - 1 - i % 3;
                let (a, b) = state.capsule(link);
                let angle = i as f64 * 2.399;
                // From the +y side (towards which the arm can give way), spread over it.
                let dir = Vector3::new(angle.cos(), 1.0 + angle.sin().abs(), 0.4 * (1.7 * angle).sin()).normalize();
                let radius_m = 0.01;
                let gap = model.radii_m()[link] + radius_m + 0.012 + 0.028 * (i as f64 * 0.37).fract();
                let center_m = a + (b - a) * (0.2 + 0.6 * (i as f64 * 0.61).fract()) + dir * gap;
                (Sphere { center_m, radius_m }, -dir * 0.2)
            })
            .unzip()
    };
    let mut cases: Vec<(String, Vec<Sphere>, Vec<Vector3<f64>>)> = Vec::new();
    cases.push(("no obstacle within d_i".into(), Vec::new(), Vec::new()));
    cases.push(("paper scene (2 spheres, still)".into(), scene.obstacles.clone(), vec![Vector3::zeros(); 2]));
    for n in [4, 16, 32] {
        let (mut spheres, mut v) = (scene.obstacles.clone(), vec![Vector3::zeros(); scene.obstacles.len()]);
        let (s, w) = live(n);
        spheres.extend(s);
        v.extend(w);
        cases.push((format!("paper scene + {n} live spheres at 0.2 m/s"), spheres, v));
    }

    println!(
        "\n### Velocity dampers: one solve at the paper scene's start (d_i {} mm, d_s {} mm, ξ {} m/s), {batches} batches of {per_batch}\n",
        config.influence_m * 1e3,
        config.stop_m * 1e3,
        config.gain_m_s
    );
    println!("| case | rows built (pairs within d_i) | active at the answer | QP steps | |q̇ - q̇_dls| (rad/s) | solve CPU median (µs) | p99 of batch means (µs) |");
    println!("|---|---|---|---|---|---|---|");
    let mut worst_us: f64 = 0.0;
    for (name, spheres, v) in &cases {
        let obstacles = DamperObstacles { spheres, shapes: &[] };
        let outcome = dampers.solve(&model, &q, &task, &bounds, &obstacles, |i| v[i]);
        let (median, p99) = time_us(batches, per_batch, || {
            black_box(dampers.solve(black_box(&model), black_box(&q), &task, &bounds, &obstacles, |i| v[i]).is_ok());
        });
        worst_us = worst_us.max(p99);
        match outcome {
            Ok(step) => println!(
                "| {name} | {} ({}) | {} ({} dampers) | {} | {:.3} | {median:.2} | {p99:.2} |",
                step.count,
                step.within_influence,
                step.active,
                step.active_dampers,
                step.iterations,
                (step.qdot_rad_s - task.qdot_target_rad_s).norm()
            ),
            Err(e) => println!("| {name} | {} | {e} | | | {median:.2} | {p99:.2} |", dampers.dampers().len()),
        }
    }
    println!("\ndampers summary: one solve at most {worst_us:.1} µs (p99 of batch means) [goal < 1000 µs]");
}
