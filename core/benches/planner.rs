//! APF planner benchmark: `motomini_cargo bench --bench planner`.
//!
//! First prints the tables of README "Planning (APF)" (Table II reproduction, the effect of
//! β1..β3, 1000 seeded random scenes with traditional and modified side by side, whole-arm
//! clearance of the random paths), then times the planners with criterion.
//!
//! Per-scene planning time in the random table: every scene is planned 3 times after a
//! warm-up pass and the fastest run counts (scheduler noise only adds); the table gives the
//! median and the 99th percentile over the 1000 scenes.

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, Criterion};
use motomini_dik::arm::scene::Scene;
use motomini_dik::planner::{arm_clearance, metrics, plan_into, random, Method, Outcome, PlanOptions, Trace};

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::percentile;

const SCENES: u64 = 1000;

fn paper_scene() -> Scene {
    Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap()
}

fn table_ii(scene: &Scene) {
    println!("\n### Table II (paper scene, goal tolerance {} m)\n", scene.goal_tolerance_m);
    println!("| | λ = 0.05 | λ = 0.1 | λ = 0.2 | modified |");
    println!("|---|---|---|---|---|");
    let mut trace = Trace::default();
    let mut rows: Vec<[String; 4]> = vec![Default::default(); 6];
    let paper =
        [("1829", "0.3824", "91.5"), ("914", "0.4221", "91.4"), ("459", "0.5291", "91.8"), ("132", "0.383", "14.2")];
    for (k, (method, lambda)) in [
        (Method::Traditional, Some(0.05)),
        (Method::Traditional, Some(0.1)),
        (Method::Traditional, Some(0.2)),
        (Method::Modified, None),
    ]
    .into_iter()
    .enumerate()
    {
        let s = plan_into(scene, method, &PlanOptions { lambda_s: lambda, ..PlanOptions::default() }, &mut trace);
        assert!(s.outcome.reached());
        rows[0][k] = format!("{} (paper {})", s.iterations, paper[k].0);
        rows[1][k] = format!("{:.4} (paper {})", s.path_length_m, paper[k].1);
        rows[2][k] = format!("{:.2} (paper {})", s.total_time_s, paper[k].2);
        rows[3][k] = format!("{:.2}", trace.min_clearance_all_m() * 1e3);
        rows[4][k] = format!("{}", metrics::excess_oscillations(&trace, metrics::OSCILLATION_BAND_M));
        rows[5][k] = format!("{}", metrics::direction_reversals(&trace));
    }
    for (name, row) in [
        "iterations",
        "path length (m)",
        "time Σλ (s)",
        "min clearance, eq. 9 (mm)",
        "excess distance extrema",
        "direction reversals",
    ]
    .iter()
    .zip(&rows)
    {
        println!("| {name} | {} |", row.join(" | "));
    }
}

struct Column {
    name: String,
    reached: usize,
    local_minimum: usize,
    collision: usize,
    limit: usize,
    arm: usize,
    iterations: Vec<f64>,
    length_m: Vec<f64>,
    detour: Vec<f64>,
    time_us: Vec<f64>,
    escapes: usize,
    oscillating: usize,
    zigzag: usize,
    /// Path length per seed when reached.
    per_seed_m: Vec<Option<f64>>,
}

fn run_column(name: &str, template: &Scene, method: Method, options: &PlanOptions) -> Column {
    let mut trace = Trace::default();
    let mut col = Column {
        name: name.into(),
        reached: 0,
        local_minimum: 0,
        collision: 0,
        limit: 0,
        arm: 0,
        iterations: vec![],
        length_m: vec![],
        detour: vec![],
        time_us: vec![],
        escapes: 0,
        oscillating: 0,
        zigzag: 0,
        per_seed_m: vec![],
    };
    for seed in 0..SCENES {
        let scene = random::random_scene(seed, template);
        let s = plan_into(&scene, method, options, &mut trace); // warm-up
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let t0 = Instant::now();
            black_box(plan_into(black_box(&scene), method, options, &mut trace));
            best = best.min(t0.elapsed().as_secs_f64() * 1e6);
        }
        col.time_us.push(best);
        col.per_seed_m.push(s.outcome.reached().then_some(s.path_length_m));
        match s.outcome {
            Outcome::Reached => {
                col.reached += 1;
                col.iterations.push(s.iterations as f64);
                col.length_m.push(s.path_length_m);
                col.detour.push(s.path_length_m / (scene.goal_m - scene.start_m).norm());
                if metrics::excess_oscillations(&trace, metrics::OSCILLATION_BAND_M) > 0 {
                    col.oscillating += 1;
                }
                if metrics::direction_reversals(&trace) > 0 {
                    col.zigzag += 1;
                }
            }
            Outcome::LocalMinimum { .. } => col.local_minimum += 1,
            Outcome::Collision { .. } => col.collision += 1,
            Outcome::IterationLimit => col.limit += 1,
            Outcome::ArmCollision { .. } | Outcome::Unreachable { .. } => col.arm += 1,
        }
        col.escapes += s.escapes;
    }
    col.time_us.sort_by(|a, b| a.partial_cmp(b).unwrap());
    col
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn random_table(template: &Scene) {
    let columns = [
        run_column("traditional λ=0.05", template, Method::Traditional, &PlanOptions::default()),
        run_column(
            "traditional λ=0.05 + escape",
            template,
            Method::Traditional,
            &PlanOptions { escape: Some(true), ..PlanOptions::default() },
        ),
        run_column("modified (default β)", template, Method::Modified, &PlanOptions::default()),
    ];
    println!("\n### {SCENES} seeded random scenes (seeds 0..{SCENES}, 1-6 spheres, `planner::random`)\n");
    println!("| | {} |", columns.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(" | "));
    println!("|---|{}", "---|".repeat(columns.len()));
    let row = |name: &str, f: &dyn Fn(&Column) -> String| {
        println!("| {name} | {} |", columns.iter().map(f).collect::<Vec<_>>().join(" | "));
    };
    row("success", &|c| format!("{:.1} %", 100.0 * c.reached as f64 / SCENES as f64));
    row("local minimum / collision / iteration limit", &|c| {
        format!("{} / {} / {}", c.local_minimum, c.collision, c.limit)
    });
    debug_assert!(columns.iter().all(|c| c.arm == 0));
    row("mean iterations (reached)", &|c| format!("{:.0}", mean(&c.iterations)));
    row("mean path length (reached, m)", &|c| format!("{:.4}", mean(&c.length_m)));
    row("mean path / straight line (reached)", &|c| format!("{:.3}", mean(&c.detour)));
    let common: Vec<usize> =
        (0..SCENES as usize).filter(|&k| columns.iter().all(|c| c.per_seed_m[k].is_some())).collect();
    row(&format!("mean path length on the {} scenes all reached (m)", common.len()), &|c| {
        format!("{:.4}", common.iter().map(|&k| c.per_seed_m[k].unwrap()).sum::<f64>() / common.len().max(1) as f64)
    });
    row("reached paths with a direction reversal (zig-zag)", &|c| format!("{}", c.zigzag));
    row("reached paths with > 1 distance minimum to a sphere within 3 cm", &|c| format!("{}", c.oscillating));
    row("escapes (total)", &|c| format!("{}", c.escapes));
    row("planning time median (µs/scene)", &|c| format!("{:.1}", percentile(&c.time_us, 0.5)));
    row("planning time p99 (µs/scene)", &|c| format!("{:.1}", percentile(&c.time_us, 0.99)));
}

fn beta_table(template: &Scene) {
    println!("\n### Effect of β1..β3 (eq. 13) on the paper scene and {SCENES} random scenes\n");
    println!("| β1, β2, β3 | paper: iterations | length (m) | time Σλ (s) | largest step (mm) | min clearance (mm) | excess extrema | random: success | mean iterations | zig-zag paths |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let paper = paper_scene();
    let mut trace = Trace::default();
    for beta in [
        [0.02, 0.0, 2.0],
        [0.05, 0.0, 0.0],
        [0.2, 0.0, 0.0],
        [0.0, 0.0, 2.0],
        [0.02, 0.0, 1.0],
        [0.02, 0.0, 4.0],
        [0.02, 0.2, 2.0],
        [0.02, 1.0, 2.0],
    ] {
        let options = PlanOptions { beta: Some(beta), ..PlanOptions::default() };
        let s = plan_into(&paper, Method::Modified, &options, &mut trace);
        let largest = trace.positions_m.windows(2).map(|w| (w[1] - w[0]).norm()).fold(0.0, f64::max);
        let paper_cells = format!(
            "{} | {:.4} | {:.2} | {:.1} | {:.2} | {}",
            if s.outcome.reached() { s.iterations.to_string() } else { s.outcome.to_string() },
            s.path_length_m,
            s.total_time_s,
            largest * 1e3,
            trace.min_clearance_all_m() * 1e3,
            metrics::excess_oscillations(&trace, metrics::OSCILLATION_BAND_M)
        );
        let (mut ok, mut its, mut osc) = (0usize, 0usize, 0usize);
        for seed in 0..SCENES {
            let scene = random::random_scene(seed, template);
            let r = plan_into(&scene, Method::Modified, &options, &mut trace);
            if r.outcome.reached() {
                ok += 1;
                its += r.iterations;
                if metrics::direction_reversals(&trace) > 0 {
                    osc += 1;
                }
            }
        }
        println!(
            "| {:?} | {paper_cells} | {:.1} % | {:.0} | {osc} |",
            beta,
            100.0 * ok as f64 / SCENES as f64,
            its as f64 / ok.max(1) as f64
        );
    }
}

fn arm_table(template: &Scene) {
    let mut trace = Trace::default();
    let chain = arm_clearance::chain_for(template).unwrap();
    let [roll, pitch, yaw] = template.arm.tool_rpy;
    let rotation = nalgebra::Rotation3::from_euler_angles(roll, pitch, yaw);
    // A scene is feasible for the whole arm when the arm clears every sphere at start and goal.
    let arm_clear_at = |scene: &Scene, p: &nalgebra::Vector3<f64>| {
        let pose = motomini_dik::kinematics::Pose::from_parts(nalgebra::Translation3::from(*p), rotation);
        match motomini_dik::kinematics::ik(
            &chain,
            &pose,
            &motomini_dik::kinematics::JointVector::zeros(),
            &Default::default(),
        ) {
            Ok(s) => arm_clearance::link_clearance(&chain, &s.q_rad, &scene.obstacles, &scene.arm.link_radii).0 >= 0.0,
            Err(_) => false,
        }
    };
    struct Row {
        clear: usize,
        collide: usize,
        no_ik: usize,
        failed: usize,
        time_us: Vec<f64>,
    }
    let mut rows = [
        Row { clear: 0, collide: 0, no_ik: 0, failed: 0, time_us: vec![] },
        Row { clear: 0, collide: 0, no_ik: 0, failed: 0, time_us: vec![] },
    ];
    let mut feasible = 0;
    for seed in 0..SCENES {
        let scene = random::random_scene(seed, template);
        if !(arm_clear_at(&scene, &scene.start_m) && arm_clear_at(&scene, &scene.goal_m)) {
            continue;
        }
        feasible += 1;
        for (k, arm_aware) in [false, true].into_iter().enumerate() {
            let options = PlanOptions { arm_aware, ..PlanOptions::default() };
            let t0 = Instant::now();
            let s = plan_into(&scene, Method::Modified, &options, &mut trace);
            let check = s.outcome.reached().then(|| arm_clearance::check_path(&scene, &trace.positions_m));
            rows[k].time_us.push(t0.elapsed().as_secs_f64() * 1e6);
            match check {
                None => rows[k].failed += 1,
                Some(Ok(r)) if r.min_clearance_m >= 0.0 => rows[k].clear += 1,
                Some(Ok(_)) => rows[k].collide += 1,
                Some(Err(_)) => rows[k].no_ik += 1,
            }
        }
    }
    println!("\n### Whole arm: modified paths on the {feasible} random scenes whose start and goal poses clear the arm (default `arm.link_radii`)\n");
    println!("| | whole arm clear (verified) | a link collides | a point without tool-down IK | planner gave up | plan + check time median (ms) |");
    println!("|---|---|---|---|---|---|");
    for (name, row) in
        ["modified (end-effector only, the paper's)", "modified `--arm-aware`"].iter().zip(rows.iter_mut())
    {
        row.time_us.sort_by(|a, b| a.partial_cmp(b).unwrap());
        println!(
            "| {name} | {} ({:.1} %) | {} | {} | {} | {:.2} |",
            row.clear,
            100.0 * row.clear as f64 / feasible.max(1) as f64,
            row.collide,
            row.no_ik,
            row.failed,
            percentile(&row.time_us, 0.5) / 1e3
        );
    }
}

fn timings(c: &mut Criterion) {
    let scene = paper_scene();
    let mut trace = Trace::default();
    let mut group = c.benchmark_group("planner/paper_scene");
    group.bench_function("modified", |b| {
        b.iter(|| plan_into(black_box(&scene), Method::Modified, &PlanOptions::default(), &mut trace))
    });
    group.bench_function("traditional_lambda_0.05", |b| {
        b.iter(|| plan_into(black_box(&scene), Method::Traditional, &PlanOptions::default(), &mut trace))
    });
    group.finish();

    let scenes: Vec<Scene> = (0..SCENES).map(|seed| random::random_scene(seed, &scene)).collect();
    let mut group = c.benchmark_group("planner/random_scene");
    for (name, method) in [("modified", Method::Modified), ("traditional_lambda_0.05", Method::Traditional)] {
        let mut k = 0usize;
        group.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % scenes.len();
                plan_into(black_box(&scenes[k]), method, &PlanOptions::default(), &mut trace)
            })
        });
    }
    group.finish();

    let (_, paper_trace) = motomini_dik::planner::plan(&scene, Method::Modified);
    c.bench_function("planner/arm_check/paper_path_modified", |b| {
        b.iter(|| {
            arm_clearance::check_path(black_box(&scene), &paper_trace.positions_m).map(|r| r.min_clearance_m).ok()
        })
    });
}

criterion_group!(benches, timings);

fn main() {
    let template = paper_scene();
    let quick = std::env::args().any(|a| a == "--tables-only");
    table_ii(&template);
    beta_table(&template);
    random_table(&template);
    arm_table(&template);
    println!();
    if !quick {
        benches();
        Criterion::default().configure_from_args().final_summary();
    }
}
