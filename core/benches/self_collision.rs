//! The self-collision check (`arm::self_collision`) in the validity test, on the paper scene
//! (config/paper_scene.yaml) at the start pose: `motomini_cargo bench --bench self_collision`
//! (`--quick`: fewer repetitions).
//!
//! Cases: the self-distance alone at one configuration (every checked pair of link volumes);
//! `Validity::clearance` at one configuration with and without it (obstacles + self against
//! obstacles only: the added cost per configuration); the certified motion check of one
//! 25 ms command step (10 mrad on the largest joint, what the 40 Hz guard would certify per
//! cycle) with and without it; the guard's whole cycle on that step (its obstacle rules and its
//! rule 4, the same self check), on the paper scene and without obstacles; and the pair list's
//! sampling (once per arm model and process).
//!
//! Times are the benchmark thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`, the machine is
//! shared): median and p99 over batches (each batch's mean).

use std::hint::black_box;

use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::self_collision::SelfPairs;
use motomini_dik::arm::validity::Validity;
use motomini_dik::dik::guard::{Guard, GuardConfig};
use motomini_dik::kinematics::{ik, tool_down_pose, IkOptions, JointVector};

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::{thread_cpu_time_ns, time_us};

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let (batches, per_batch) = if quick { (21, 2000) } else { (101, 10_000) };
    let scene = Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap();
    let with = Validity::for_scene(&scene).unwrap();
    let without = with.clone().without_self_collision();
    let chain = with.chain().clone();
    let q_start =
        ik(&chain, &tool_down_pose(&scene.start_m), &JointVector::zeros(), &IkOptions::default()).unwrap().q_rad;
    let q_goal = ik(&chain, &tool_down_pose(&scene.goal_m), &q_start, &IkOptions::default()).unwrap().q_rad;
    let dq = q_goal - q_start;
    let q_step = q_start + dq * (0.01 / dq.amax());
    let (model, pairs) = (with.model(), with.self_pairs());
    println!("checked pairs: {} (margin {:.1} mm)", pairs.pairs().len(), with.margin_m() * 1e3);
    println!("| case | median µs | p99 µs |");
    println!("|---|---|---|");
    let row = |name: &str, (median, p99): (f64, f64)| println!("| {name} | {median:.3} | {p99:.3} |");
    row(
        "self-distance at one configuration",
        time_us(batches, per_batch, || {
            black_box(pairs.clearance(model, black_box(&q_start)));
        }),
    );
    row(
        "clearance(q), obstacles + self",
        time_us(batches, per_batch, || {
            black_box(with.clearance(black_box(&q_start)));
        }),
    );
    row(
        "clearance(q), obstacles only",
        time_us(batches, per_batch, || {
            black_box(without.clearance(black_box(&q_start)));
        }),
    );
    row(
        "certified 10 mrad step, self only",
        time_us(batches, per_batch, || {
            black_box(pairs.certify(model, black_box(&q_start), &q_step, with.margin_m()).is_ok());
        }),
    );
    row(
        "certified 10 mrad step (check_joint_step), obstacles + self",
        time_us(batches, per_batch, || {
            black_box(with.check_joint_step(black_box(&q_start), &q_step, with.side(&q_start)).is_ok());
        }),
    );
    row(
        "certified 10 mrad step (check_joint_step), obstacles only",
        time_us(batches, per_batch, || {
            black_box(without.check_joint_step(black_box(&q_start), &q_step, without.side(&q_start)).is_ok());
        }),
    );
    // The guard's whole cycle on the same step (obstacle rules + rule 4), on the paper scene
    // and without a scene (rule 4 alone beside the unobstructed step).
    let guard = Guard::for_scene(&scene, GuardConfig::for_scene(&scene)).unwrap();
    let bare = Guard::without_scene(&scene.frame, GuardConfig::for_scene(&scene)).unwrap();
    println!("guard verdicts: {} / {}", guard.check(&q_start, &q_step, 0.025), bare.check(&q_start, &q_step, 0.025));
    row(
        "guard cycle (check) on the paper scene, with rule 4",
        time_us(batches, per_batch, || {
            black_box(guard.check(black_box(&q_start), &q_step, 0.025));
        }),
    );
    row(
        "guard cycle (check) without obstacles, with rule 4",
        time_us(batches, per_batch, || {
            black_box(bare.check(black_box(&q_start), &q_step, 0.025));
        }),
    );
    let runs = if quick { 3 } else { 11 };
    let mut sampling = (0..runs)
        .map(|_| {
            let t0 = thread_cpu_time_ns();
            black_box(SelfPairs::sampled(model, pairs.safety_m()));
            (thread_cpu_time_ns() - t0) as f64 / 1e3
        })
        .collect::<Vec<_>>();
    sampling.sort_by(f64::total_cmp);
    row("pair list sampling (once per model)", (cpu_time::percentile(&sampling, 0.5), sampling[runs - 1]));
}
