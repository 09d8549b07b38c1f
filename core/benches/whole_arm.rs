//! Whole-arm planner benchmark (issue 11): `motomini_cargo bench --bench whole_arm`.
//!
//! - Paper scene, tool down and with a 30° tilt: whole-arm plan + check (the plan includes the
//!   continuous certification of every output segment), median over repeated runs, path
//!   length, certified clearance, iterations; and the continuous re-check of the output path
//!   alone (what an online guard pays for the whole path).
//! - 1000 seeded random scenes from each of two generators (`planner::random::random_scene`
//!   and the differently drawn `random_scene_wide`) whose start and goal poses clear the whole
//!   arm by the margin on one side of the singularities (tool at arm.tool_rpy, IK from q = 0,
//!   an independent capsule model): the rate written AND accepted by the trajectory node's
//!   feasibility pass (the planner runs it on its own output), a dense independent check of
//!   every written path as the tracker follows it (tool lines between the written points,
//!   the kinematics IK, nalgebra's SVD, independent capsules), and plan + check CPU time
//!   (median, p95, p99). Scenes whose start and goal are on opposite sides of a singularity
//!   are counted apart: the planner must refuse them before planning (`Impossible`). Of the
//!   others, those the planner refuses before planning because joint 1 would have to turn
//!   through a value where the base column or the shoulder (which only joint 1 moves) is within
//!   the margin of a sphere are counted apart too, each confirmed by the independent model
//!   (its own capsules swept over joint 1 between its start and goal solutions); the rate is
//!   over the rest, and an unconfirmed refusal counts as not planned.
//!
//! - For every random scene the planner does not solve, an independent answer to "is there a
//!   path at all?": a flood fill over tool-down positions on a 5 mm grid (IK from the
//!   neighbour, clearance at the grid points by the margin + allowance): a scene it does not
//!   connect either has no tool-down path through the free space at that resolution.
//!
//! Times are the benchmark thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`): this 2-core machine
//! is shared, and other engineers' builds preempt the benchmark (wall-clock medians are
//! printed beside them). `--quick` runs 200 random scenes.

// A benchmark reads top to bottom as one scenario: the 80-line rule (clippy.toml) is for the
// library, the nodes and the tools.
#![allow(clippy::too_many_lines)]

use std::hint::black_box;
use std::time::Instant;

use motomini_dik::arm::limits::DEFAULT_JOINT_LIMIT_MARGIN_RAD;
use motomini_dik::arm::model::{configuration_clearance, ArmModel};
use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::singularity::SingularityRule;
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::arm::swept::segment_clear;
use motomini_dik::kinematics::{ik, tool_down_pose, IkOptions, JointVector, Pose};
use motomini_dik::planner::random;
use motomini_dik::planner::whole_arm::{plan_whole_arm, WholeArmError, WholeArmMethod, WholeArmOptions, WholeArmPlan};
use nalgebra::Rotation3;

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::{percentile, thread_cpu_time_ns};

/// (plan, CPU ms, wall ms) of one plan.
fn timed(scene: &Scene, options: &WholeArmOptions) -> (Result<WholeArmPlan, WholeArmError>, f64, f64) {
    let (c0, w0) = (thread_cpu_time_ns(), Instant::now());
    let plan = plan_whole_arm(black_box(scene), options);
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
        last = plan.ok();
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
    /// Of `feasible`, refused before planning as impossible (joint 1's turn blocked), confirmed.
    impossible: usize,
    /// Written and accepted by the feasibility pass.
    planned: usize,
    median_ms: f64,
    p95_ms: f64,
    dense_failures: usize,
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

/// The independent model's rules: the URDF limits less the trajectory node's margin, the halt
/// threshold on σ (nalgebra's SVD), det J of one sign, the scene's `arm.min_clearance_m`.
struct Independent<'a> {
    chain: &'a motomini_dik::kinematics::Chain,
    lower: JointVector,
    upper: JointVector,
    halt: f64,
}

impl Independent<'_> {
    fn new(chain: &motomini_dik::kinematics::Chain) -> Independent<'_> {
        let l = chain.limits();
        let m = DEFAULT_JOINT_LIMIT_MARGIN_RAD;
        Independent {
            chain,
            lower: JointVector::from_fn(|i, _| l[i].lower_rad + m),
            upper: JointVector::from_fn(|i, _| l[i].upper_rad - m),
            halt: SingularityRule::default().halt,
        }
    }

    fn pose_q(
        &self,
        p: &nalgebra::Vector3<f64>,
        r: &Rotation3<f64>,
        seed: &JointVector,
        restarts: usize,
    ) -> Option<JointVector> {
        let target = Pose::from_parts(nalgebra::Translation3::from(*p), *r);
        ik(self.chain, &target, seed, &IkOptions { restarts, ..IkOptions::default() }).ok().map(|s| s.q_rad)
    }

    /// Clearance (m) of independent capsules: [column from base_link, shoulder, upper arm, forearm, wrist + tool].
    fn clearance(&self, q: &JointVector, spheres: &[Sphere], radii: &[f64; 5]) -> f64 {
        let frames = self.chain.joint_frames(q);
        let o = |i: usize| frames[i].translation.vector;
        let tip = self.chain.forward(q).translation.vector;
        let caps =
            [(nalgebra::Vector3::new(0.0, 0.0, -0.103), o(1)), (o(0), o(1)), (o(1), o(2)), (o(2), o(3)), (o(3), tip)];
        let mut worst = f64::INFINITY;
        for (k, (a, b)) in caps.iter().enumerate() {
            let ab = b - a;
            for s in spheres {
                let t = ((s.center_m - a).dot(&ab) / ab.norm_squared().max(1e-300)).clamp(0.0, 1.0);
                worst = worst.min((a + ab * t - s.center_m).norm() - s.radius_m - radii[k]);
            }
        }
        worst
    }

    /// Where joint 1's turn from `a` to `b` (rad) brings the capsules only joint 1 moves (the
    /// column and the shoulder, the other joints at 0: they do not move them) within `margin_m`
    /// of a sphere: (joint 1 there, clearance m), sampled every 1 mrad. Such a scene has no path.
    fn first_joint_wall(&self, scene: &Scene, a: f64, b: f64, margin_m: f64) -> Option<(f64, f64)> {
        let [r_shoulder, ..] = scene.arm.link_radii;
        let radii = [scene.arm.base_column_radius_m, r_shoulder];
        let n = ((b - a).abs() / 1e-3).ceil().max(1.0) as usize;
        let mut worst: Option<(f64, f64)> = None;
        for k in 0..=n {
            let q1 = a + (b - a) * k as f64 / n as f64;
            let mut q = JointVector::zeros();
            q[0] = q1;
            let frames = self.chain.joint_frames(&q);
            let o = |i: usize| frames[i].translation.vector;
            let caps = [(nalgebra::Vector3::new(0.0, 0.0, -0.103), o(1)), (o(0), o(1))];
            for (cap, r) in caps.iter().zip(radii) {
                let ab = cap.1 - cap.0;
                for sp in &scene.obstacles {
                    let t = ((sp.center_m - cap.0).dot(&ab) / ab.norm_squared().max(1e-300)).clamp(0.0, 1.0);
                    let c = (cap.0 + ab * t - sp.center_m).norm() - sp.radius_m - r;
                    if c < margin_m && worst.map_or(true, |w| c < w.1) {
                        worst = Some((q1, c));
                    }
                }
            }
        }
        worst
    }

    /// The written path followed as the tracker does: the tool line between written points
    /// (position linear, orientation slerped, or the held arm.tool_rpy without rpy columns),
    /// solved every 0.5 mm / 5 mrad by the kinematics IK from the previous solution, from the
    /// plan's first configuration. The first violation, or None.
    fn dense(&self, scene: &Scene, plan: &WholeArmPlan) -> Option<String> {
        let [a, b, c, d] = scene.arm.link_radii;
        let radii = [scene.arm.base_column_radius_m, a, b, c, d];
        let [r, p, y] = scene.arm.tool_rpy;
        let held = Rotation3::from_euler_angles(r, p, y);
        let points = plan.path_points();
        let rot = |i: usize| points[i].rpy_rad.map(|v| Rotation3::from_euler_angles(v.x, v.y, v.z)).unwrap_or(held);
        let mut q = plan.q_rad[0];
        let side = self.chain.jacobian(&q).determinant().signum();
        for i in 0..points.len().saturating_sub(1) {
            let (pa, pb) = (points[i].position_m, points[i + 1].position_m);
            let (ra, rb) = (rot(i), rot(i + 1));
            let turn = (rb * ra.inverse()).scaled_axis();
            let n = ((pb - pa).norm() / 5e-4).max(turn.norm() / 5e-3).ceil().max(1.0) as usize;
            let at = |s: f64| (pa + s * (pb - pa), Rotation3::new(turn * s) * ra);
            for k in 1..=n {
                let s = k as f64 / n as f64;
                let (p_s, r_s) = at(s);
                let Some(mut next) = self.pose_q(&p_s, &r_s, &q, 0) else {
                    return Some(format!("point {i}: no IK on the tool line at s = {s:.3}"));
                };
                // A large joint step is split (near the wrist singularity the wrist turns fast):
                // a jump that stays at 1/64 of the step is a branch flip.
                if (next - q).amax() > 0.05 {
                    let s0 = (k - 1) as f64 / n as f64;
                    let mut qq = q;
                    for m in 1..=64 {
                        let (p_m, r_m) = at(s0 + (s - s0) * m as f64 / 64.0);
                        match self.pose_q(&p_m, &r_m, &qq, 0) {
                            Some(v) if (v - qq).amax() <= 0.05 => qq = v,
                            _ => {
                                return Some(format!(
                                    "point {i}: a joint jumps at s = {s:.3}, also at 1/64 of the step (branch flip)"
                                ))
                            }
                        }
                    }
                    next = qq;
                }
                q = next;
                if let Some(j) = (0..6).find(|&j| q[j] < self.lower[j] || q[j] > self.upper[j]) {
                    return Some(format!("point {i}: joint {} at {:.4} rad outside the usable range", j + 1, q[j]));
                }
                let jac = self.chain.jacobian(&q);
                let sigma = jac.svd(false, false).singular_values.min();
                if sigma < self.halt || jac.determinant().signum() != side {
                    return Some(format!("point {i}: σ {sigma:.4} (halt {}) or det J changed sign", self.halt));
                }
                let c = self.clearance(&q, &scene.obstacles, &radii);
                if c < scene.arm.min_clearance_m {
                    return Some(format!("point {i}: clearance {:.3} mm < arm.min_clearance_m", c * 1e3));
                }
            }
        }
        None
    }
}

/// How a random scene's start and goal are: clear (by margin + allowance) and on one side of
/// the singularities, or not (independent model: tool at arm.tool_rpy, IK from q = 0).
#[derive(PartialEq)]
enum Ends {
    /// Joint 1 at the start and at the goal (rad).
    Feasible(f64, f64),
    OppositeSides,
    NotClear,
}

fn ends(ind: &Independent, scene: &Scene, margin_m: f64) -> Ends {
    let [r, p, y] = scene.arm.tool_rpy;
    let held = Rotation3::from_euler_angles(r, p, y);
    let [a, b, c, d] = scene.arm.link_radii;
    let radii = [scene.arm.base_column_radius_m, a, b, c, d];
    let mut sides = Vec::new();
    let mut q1 = Vec::new();
    for point in [scene.start_m, scene.goal_m] {
        let Some(q) = ind.pose_q(&point, &held, &JointVector::zeros(), IkOptions::default().restarts) else {
            return Ends::NotClear;
        };
        if ind.clearance(&q, &scene.obstacles, &radii) < margin_m
            || (0..6).any(|j| q[j] < ind.lower[j] || q[j] > ind.upper[j])
        {
            return Ends::NotClear;
        }
        let jac = ind.chain.jacobian(&q);
        if jac.svd(false, false).singular_values.min() < ind.halt {
            return Ends::NotClear;
        }
        sides.push(jac.determinant().signum());
        q1.push(q[0]);
    }
    if sides[0] == sides[1] {
        Ends::Feasible(q1[0], q1[1])
    } else {
        Ends::OppositeSides
    }
}

fn random_table(template: &Scene, scenes: u64, name: &str, generate: fn(u64, &Scene) -> Scene) -> Random {
    let options = WholeArmOptions::default();
    let model = ArmModel::for_scene(template, template.arm.base_column_radius_m).unwrap();
    let ind = Independent::new(model.chain());
    let margin = template.arm.min_clearance_m + options.tracking_allowance_m;
    let (mut feasible, mut planned, mut by_field, mut dense_failures, mut opposite, mut refused_at_once) =
        (0usize, 0usize, 0usize, 0usize, 0usize, 0usize);
    let mut not_planned = Vec::new();
    let mut cpu = Vec::new();
    let mut refuse_ms: Vec<f64> = Vec::new();
    let mut detour = Vec::new();
    let mut attempts = 0usize;
    // Feasible-looking scenes refused before planning because joint 1 cannot turn from the
    // start to the goal (confirmed by the independent model), and their refusal times.
    let mut impossible_wall = 0usize;
    let mut impossible_ms: Vec<f64> = Vec::new();
    for seed in 0..scenes {
        let scene = generate(seed, template);
        let q1s = match ends(&ind, &scene, margin) {
            Ends::NotClear => continue,
            Ends::OppositeSides => {
                opposite += 1;
                let (c0, _) = (thread_cpu_time_ns(), ());
                let result = plan_whole_arm(&scene, &options);
                refuse_ms.push((thread_cpu_time_ns() - c0) as f64 / 1e6);
                if matches!(result, Err(WholeArmError::Impossible { .. })) {
                    refused_at_once += 1;
                }
                continue;
            }
            Ends::Feasible(a, b) => (a, b),
        };
        feasible += 1;
        let (plan, c, _) = timed(&scene, &options);
        if let Err(WholeArmError::Impossible { reason }) = &plan {
            // Refused before planning as impossible: confirmed when the independent model
            // finds the wall too; an unconfirmed refusal counts as not planned.
            let wall = ind.first_joint_wall(&scene, q1s.0, q1s.1, margin);
            println!(
                "  refused as impossible: seed {seed} ({:.3} ms): {reason}; independent model: {}",
                c,
                match wall {
                    Some((q1, cl)) => format!("joint 1 at {q1:.3} rad puts the column or the shoulder {:.2} mm from a sphere (margin {:.1} mm): confirmed", cl * 1e3, margin * 1e3),
                    None => "no wall found: NOT confirmed".into(),
                }
            );
            if wall.is_some() && reason.contains("`joint_1_s` must turn") {
                impossible_wall += 1;
                impossible_ms.push(c);
                continue;
            }
        }
        cpu.push(c);
        match plan {
            Ok(plan) => {
                planned += 1;
                attempts += plan.stats.attempts;
                if plan.stats.method == WholeArmMethod::Field {
                    by_field += 1;
                }
                detour.push(plan.path_length_m() / (scene.goal_m - scene.start_m).norm());
                if let Some(why) = ind.dense(&scene, &plan) {
                    dense_failures += 1;
                    println!("  dense independent check: seed {seed}: {why}");
                }
            }
            Err(e) => not_planned.push((seed, e.to_string())),
        }
    }
    cpu.sort_by(f64::total_cmp);
    detour.sort_by(f64::total_cmp);
    refuse_ms.sort_by(f64::total_cmp);
    impossible_ms.sort_by(f64::total_cmp);
    let possible = feasible - impossible_wall;
    println!("\n### Whole arm: {scenes} random scenes ({name}), the {feasible} whose start and goal poses clear the arm by {} mm (margin + tracking allowance) on one side of the singularities\n", margin * 1e3);
    println!(
        "Refused before planning as impossible: {impossible_wall} of the {feasible} (reason: joint 1 must turn through a value where the base column or the shoulder, which only joint 1 moves, is within the margin of a sphere; each confirmed by the independent model), CPU median {:.3} ms, max {:.3} ms; the rate below is over the other {possible}.\n",
        percentile(&impossible_ms, 0.5),
        impossible_ms.last().copied().unwrap_or(f64::NAN)
    );
    println!("| written and accepted by the feasibility pass | by the field alone | then RRT-Connect | attempts per plan (mean) | dense independent check failures | path / straight line (median, p90) | plan + check CPU median (ms) | p95 (ms) | p99 (ms) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    println!(
        "| {planned} ({:.2} %) | {by_field} | {} | {:.2} | {dense_failures} | {:.3}, {:.3} | {:.3} | {:.3} | {:.3} |",
        100.0 * planned as f64 / possible.max(1) as f64,
        planned - by_field,
        attempts as f64 / planned.max(1) as f64,
        percentile(&detour, 0.5),
        percentile(&detour, 0.9),
        percentile(&cpu, 0.5),
        percentile(&cpu, 0.95),
        percentile(&cpu, 0.99)
    );
    println!(
        "\nStart and goal on opposite sides of a singularity (clear otherwise): {opposite} scenes, {refused_at_once} refused before planning (`Impossible`), CPU median {:.3} ms, max {:.3} ms.",
        percentile(&refuse_ms, 0.5),
        refuse_ms.last().copied().unwrap_or(f64::NAN)
    );
    let mut disconnected = 0;
    for (seed, why) in &not_planned {
        let scene = generate(*seed, template);
        let (connected, visited) = grid_connected(&model, &scene, margin);
        println!(
            "  not planned: seed {seed}: {why}; the {} mm grid flood fill {} ({visited} grid points visited)",
            GRID_M * 1e3,
            if connected { "connects start and goal" } else { "does not connect start and goal either" }
        );
        disconnected += usize::from(!connected);
    }
    Random {
        feasible,
        impossible: impossible_wall,
        planned,
        median_ms: percentile(&cpu, 0.5),
        p95_ms: percentile(&cpu, 0.95),
        connected: possible - disconnected,
        dense_failures,
    }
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
    // Start and goal across the wrist singularity (det J > 0 low near the base, < 0 up front):
    // refused before planning.
    let across = Scene::parse(
        "start: [0.14, 0.05, -0.12]\ngoal: [0.22, 0.0, 0.0]\nobstacles: [{center: [0.25, -0.2, 0.1], radius: 0.02}]\n",
        "across.yaml",
    )
    .unwrap();
    let mut refuse = Vec::with_capacity(101);
    for _ in 0..101 {
        let c0 = thread_cpu_time_ns();
        let r = plan_whole_arm(black_box(&across), &WholeArmOptions::default());
        refuse.push((thread_cpu_time_ns() - c0) as f64 / 1e6);
        assert!(matches!(r, Err(WholeArmError::Impossible { .. })), "{:?}", r.map(|p| p.stats));
    }
    refuse.sort_by(f64::total_cmp);
    println!(
        "\nStart and goal across the wrist singularity (start [0.14, 0.05, -0.12], goal [0.22, 0.0, 0.0]): refused before planning (`Impossible`) in {:.3} ms CPU median, {:.3} ms max of 101 [goal < 50 ms]",
        percentile(&refuse, 0.5),
        refuse[100]
    );
    let n = if quick { 200 } else { 1000 };
    let first = random_table(&scene, n, "planner::random::random_scene", random::random_scene);
    let second = random_table(&scene, n, "planner::random::random_scene_wide", random::random_scene_wide);
    let mut tilt_template = scene.clone();
    tilt_template.arm.tool_tilt_max_deg = 30.0;
    let third = random_table(
        &tilt_template,
        n,
        "planner::random::random_scene, arm.tool_tilt_max_deg 30",
        random::random_scene,
    );
    let rate = |r: &Random| 100.0 * r.planned as f64 / (r.feasible - r.impossible).max(1) as f64;
    println!(
        "\nwhole_arm summary: paper scene tool down {:.3} m [goal <= 0.45 m], tilt <= 30° {:.3} m, plan + check median {:.2} ms [goal < 5 ms]; \
         random_scene {:.2} % of {} written and accepted by the feasibility pass [goal >= 99 %] ({} of {} clear ones refused as impossible), {} dense failures [goal 0], median {:.2} ms p95 {:.2} ms ({} of the {} a {} mm grid connects); \
         random_scene_wide {:.2} % of {} ({} refused as impossible), {} dense failures, median {:.2} ms p95 {:.2} ms ({} of the {} the grid connects); \
         random_scene tilt <= 30° {:.2} % of {} ({} refused as impossible), {} dense failures, median {:.2} ms p95 {:.2} ms [goals: median < 5 ms, p95 < 20 ms]",
        down.length_m,
        tilted.length_m,
        down.median_ms,
        rate(&first),
        first.feasible - first.impossible,
        first.impossible,
        first.feasible,
        first.dense_failures,
        first.median_ms,
        first.p95_ms,
        first.planned,
        first.connected,
        GRID_M * 1e3,
        rate(&second),
        second.feasible - second.impossible,
        second.impossible,
        second.dense_failures,
        second.median_ms,
        second.p95_ms,
        second.planned,
        second.connected,
        rate(&third),
        third.feasible - third.impossible,
        third.impossible,
        third.dense_failures,
        third.median_ms,
        third.p95_ms,
    );
}
