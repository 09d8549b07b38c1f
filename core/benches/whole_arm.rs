//! Whole-arm planner benchmark (issue 11): `motomini_cargo bench --bench whole_arm`.
//!
//! - Paper scene, tool down and with a 30° tilt: whole-arm plan + check (the plan includes the
//!   continuous certification of every output segment), median over repeated runs, path
//!   length, certified clearance, iterations; and the continuous re-check of the output path
//!   alone (what an online guard pays for the whole path).
//! - 1000 seeded random scenes (`planner::random`) whose start and goal poses clear the whole
//!   arm by the margin (tool down, IK from q = 0, base column included): success rate and
//!   median / p99 plan time.
//!
//! - For every random scene the planner does not solve, an independent answer to "is there a
//!   path at all?": a flood fill over tool-down positions on a 5 mm grid (IK from the
//!   neighbour, clearance at the grid points by the margin + allowance): a scene it does not
//!   connect either has no tool-down path through the free space at that resolution.
//!
//! Times are the benchmark thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`): this 2-core machine
//! is shared, and other engineers' builds preempt the benchmark (wall-clock medians are
//! printed beside them). `--quick` runs 200 random scenes.

use std::hint::black_box;
use std::time::Instant;

use motomini_dik::kinematics::{ik, tool_down_pose, IkOptions, JointVector};
use motomini_dik::planner::swept::{configuration_clearance, segment_clear, ArmModel};
use motomini_dik::planner::whole_arm::{plan_whole_arm, WholeArmMethod, WholeArmOptions, WholeArmPlan};
use motomini_dik::planner::{random, Scene};

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::thread_cpu_time_ns;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// (plan, CPU ms, wall ms) of one plan.
fn timed(scene: &Scene, options: &WholeArmOptions) -> (Option<WholeArmPlan>, f64, f64) {
    let (c0, w0) = (thread_cpu_time_ns(), Instant::now());
    let plan = plan_whole_arm(black_box(scene), options).ok();
    let cpu = (thread_cpu_time_ns() - c0) as f64 / 1e6;
    (black_box(plan), cpu, w0.elapsed().as_secs_f64() * 1e3)
}

struct Paper {
    length_m: f64,
    median_ms: f64,
}

fn paper_row(scene: &Scene, name: &str, options: &WholeArmOptions, runs: usize) -> Paper {
    let mut cpu = Vec::with_capacity(runs);
    let mut wall = Vec::with_capacity(runs);
    let mut last = None;
    for _ in 0..runs {
        let (plan, c, w) = timed(scene, options);
        cpu.push(c);
        wall.push(w);
        last = plan;
    }
    cpu.sort_by(f64::total_cmp);
    wall.sort_by(f64::total_cmp);
    let plan = last.expect("the paper scene plans");
    // The continuous re-check of the output path alone (an online guard's whole-path cost).
    let model = ArmModel::for_scene(scene, scene.arm.base_column_radius_m).unwrap();
    let mut check = Vec::with_capacity(runs);
    for _ in 0..runs {
        let c0 = thread_cpu_time_ns();
        for w in plan.q_rad.windows(2) {
            black_box(segment_clear(&model, &w[0], &w[1], &scene.obstacles, scene.arm.min_clearance_m).is_ok());
        }
        check.push((thread_cpu_time_ns() - c0) as f64 / 1e6);
    }
    check.sort_by(f64::total_cmp);
    let s = &plan.stats;
    println!(
        "| {name} | {:.4} | {:.2} | {:.1} | {} | {} / {} / {} | {:.3} | {:.3} | {:.3} | {:.3} |",
        plan.path_length_m(),
        plan.min_clearance_m() * 1e3,
        plan.max_tilt_rad.to_degrees(),
        match s.method {
            WholeArmMethod::Field => "field",
            WholeArmMethod::RrtConnect => "field, then RRT-Connect",
        },
        s.field_iterations,
        s.rrt_iterations,
        s.shortcuts_accepted,
        percentile(&cpu, 0.5),
        percentile(&cpu, 0.9),
        percentile(&wall, 0.5),
        percentile(&check, 0.5),
    );
    Paper { length_m: plan.path_length_m(), median_ms: percentile(&cpu, 0.5) }
}

struct Random {
    /// Scenes whose start and goal the grid flood fill connects (planned ones included).
    connected: usize,
    feasible: usize,
    planned: usize,
    median_ms: f64,
}

/// Grid step of the connectivity check (m).
const GRID_M: f64 = 0.005;

/// Flood fill from `start` over the tool-down configurations on a `GRID_M` grid (6-neighbours,
/// IK seeded from the neighbour it was reached from, every grid point clear by `margin_m`):
/// whether the goal's grid point is reached, and how many points were visited.
fn grid_connected(model: &ArmModel, scene: &Scene, margin_m: f64) -> (bool, usize) {
    use std::collections::{HashMap, VecDeque};
    let chain = model.chain();
    let cell = |p: &nalgebra::Vector3<f64>| {
        [(p.x / GRID_M).round() as i64, (p.y / GRID_M).round() as i64, (p.z / GRID_M).round() as i64]
    };
    let point = |c: [i64; 3]| nalgebra::Vector3::new(c[0] as f64 * GRID_M, c[1] as f64 * GRID_M, c[2] as f64 * GRID_M);
    let options = IkOptions { restarts: 0, max_iterations: 30, ..IkOptions::default() };
    let solve = |p: &nalgebra::Vector3<f64>, seed: &JointVector| {
        ik(chain, &tool_down_pose(p), seed, &options)
            .ok()
            .map(|s| s.q_rad)
            .filter(|q| configuration_clearance(model, q, &scene.obstacles).clearance_m >= margin_m)
    };
    let (start, goal) = (cell(&scene.start_m), cell(&scene.goal_m));
    let Some(q0) =
        ik(chain, &tool_down_pose(&point(start)), &JointVector::zeros(), &IkOptions::default()).ok().map(|s| s.q_rad)
    else {
        return (false, 0);
    };
    let mut seen: HashMap<[i64; 3], bool> = HashMap::new();
    let mut queue = VecDeque::from([(start, q0)]);
    seen.insert(start, true);
    while let Some((c, q)) = queue.pop_front() {
        if c == goal {
            return (true, seen.len());
        }
        for (axis, step) in [(0, 1), (0, -1), (1, 1), (1, -1), (2, 1), (2, -1)] {
            let mut n = c;
            n[axis] += step;
            if seen.contains_key(&n) {
                continue;
            }
            let free = solve(&point(n), &q);
            seen.insert(n, free.is_some());
            if let Some(qn) = free {
                queue.push_back((n, qn));
            }
        }
    }
    (false, seen.len())
}

fn random_table(template: &Scene, scenes: u64) -> Random {
    let options = WholeArmOptions::default();
    let model = ArmModel::for_scene(template, template.arm.base_column_radius_m).unwrap();
    let clear_at = |scene: &Scene, p: &nalgebra::Vector3<f64>| match ik(
        model.chain(),
        &tool_down_pose(p),
        &JointVector::zeros(),
        &IkOptions::default(),
    ) {
        Ok(s) => {
            configuration_clearance(&model, &s.q_rad, &scene.obstacles).clearance_m
                >= scene.arm.min_clearance_m + options.tracking_allowance_m
        }
        Err(_) => false,
    };
    let (mut feasible, mut planned, mut by_field) = (0usize, 0usize, 0usize);
    let mut not_planned = Vec::new();
    let mut cpu = Vec::new();
    let mut detour = Vec::new();
    for seed in 0..scenes {
        let scene = random::random_scene(seed, template);
        if !(clear_at(&scene, &scene.start_m) && clear_at(&scene, &scene.goal_m)) {
            continue;
        }
        feasible += 1;
        let (plan, c, _) = timed(&scene, &options);
        cpu.push(c);
        if let Some(plan) = plan {
            planned += 1;
            if plan.stats.method == WholeArmMethod::Field {
                by_field += 1;
            }
            detour.push(plan.path_length_m() / (scene.goal_m - scene.start_m).norm());
        } else {
            not_planned.push(seed);
        }
    }
    cpu.sort_by(f64::total_cmp);
    detour.sort_by(f64::total_cmp);
    println!("\n### Whole arm: {scenes} random scenes, the {feasible} whose start and goal poses clear the arm by {} mm (margin + tracking allowance)\n", (template.arm.min_clearance_m + options.tracking_allowance_m) * 1e3);
    println!("| planned, whole arm clear | by the field alone | then RRT-Connect | path / straight line (median, p90) | plan + check CPU time median (ms) | p99 (ms) |");
    println!("|---|---|---|---|---|---|");
    println!(
        "| {planned} ({:.2} %) | {by_field} | {} | {:.3}, {:.3} | {:.3} | {:.3} |",
        100.0 * planned as f64 / feasible.max(1) as f64,
        planned - by_field,
        percentile(&detour, 0.5),
        percentile(&detour, 0.9),
        percentile(&cpu, 0.5),
        percentile(&cpu, 0.99)
    );
    let margin = template.arm.min_clearance_m + options.tracking_allowance_m;
    let mut disconnected = 0;
    for seed in &not_planned {
        let scene = random::random_scene(*seed, template);
        let (connected, visited) = grid_connected(&model, &scene, margin);
        println!(
            "  not planned: seed {seed}: the {} mm grid flood fill {} ({visited} grid points visited)",
            GRID_M * 1e3,
            if connected {
                "connects start and goal: a planner miss"
            } else {
                "does not connect start and goal either"
            }
        );
        disconnected += usize::from(!connected);
    }
    let connected = feasible - disconnected;
    println!(
        "\nOf the {} not planned, {disconnected} have no tool-down path on the {} mm grid either: planned {planned} of the {connected} scenes the grid connects ({:.2} %).",
        not_planned.len(),
        GRID_M * 1e3,
        100.0 * planned as f64 / connected.max(1) as f64
    );
    Random { feasible, planned, median_ms: percentile(&cpu, 0.5), connected }
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let scene = Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap();
    println!(
        "\n### Whole arm: paper scene (margin {} mm, base column r = {} m), 101 runs each\n",
        scene.arm.min_clearance_m * 1e3,
        scene.arm.base_column_radius_m
    );
    println!("| tool | path (m) | certified clearance (mm) | max tilt (deg) | planner | field steps / RRT iterations / shortcuts | plan + check CPU median (ms) | p90 (ms) | wall median (ms) | re-check of the path (ms) |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let down = paper_row(&scene, "down", &WholeArmOptions::default(), 101);
    let mut tilt_scene = scene.clone();
    tilt_scene.arm.tool_tilt_max_deg = 30.0;
    let tilted = paper_row(&tilt_scene, "tilt <= 30°", &WholeArmOptions::default(), 101);
    let random = random_table(&scene, if quick { 200 } else { 1000 });
    println!(
        "\nwhole_arm summary: paper scene tool down {:.3} m [goal <= 0.60 m], tilt <= 30° {:.3} m [goal <= 0.50 m], plan + check median {:.2} ms [goal < 5 ms]; \
         random scenes {:.2} % of {} feasible planned with the whole arm clear [goal >= 99 %] ({:.2} % of the {} a {} mm grid connects), median {:.2} ms",
        down.length_m,
        tilted.length_m,
        down.median_ms,
        100.0 * random.planned as f64 / random.feasible.max(1) as f64,
        random.feasible,
        100.0 * random.planned as f64 / random.connected.max(1) as f64,
        random.connected,
        GRID_M * 1e3,
        random.median_ms,
    );
}
