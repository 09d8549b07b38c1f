//! The paper's scene (§V.B): Table II's traditional columns and the modified planner's figures.

use motomini_dik::arm::scene::Scene;
use motomini_dik::datafile;
use motomini_dik::planner::{metrics, plan, plan_into, Method, Outcome, PlanOptions, StepKind, Trace};

fn paper_scene() -> Scene {
    Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap()
}

fn traditional(scene: &Scene, lambda: f64) -> (motomini_dik::planner::PlanSummary, Trace) {
    let mut trace = Trace::default();
    let options = PlanOptions { lambda_s: Some(lambda), ..PlanOptions::default() };
    let s = plan_into(scene, Method::Traditional, &options, &mut trace);
    (s, trace)
}

/// The stated goal tolerance: the traditional attraction contracts d(p, goal) by
/// (1 - λ k_att) per step (eq. 12 with eq. 3), so 1829 steps at λ = 0.05 end within
/// d0 (1 - 0.0035)^1829 = 0.584 mm; the scene's 0.585 mm is inside (q^1829 d0, q^1828 d0].
#[test]
fn calibrated_goal_tolerance_is_the_one_that_gives_1829_free_space_steps() {
    let scene = paper_scene();
    assert_eq!(scene.goal_tolerance_m, 0.000585);
    let d0 = (scene.goal_m - scene.start_m).norm();
    let q: f64 = 1.0 - 0.05 * scene.traditional.k_att;
    assert!(d0 * q.powi(1829) <= 0.000585 && 0.000585 < d0 * q.powi(1828));
    // Without obstacles the planner is exactly that contraction.
    let mut free = scene.clone();
    free.obstacles.clear();
    for (lambda, n) in [(0.05, 1829), (0.1, 913), (0.2, 455)] {
        let (s, _) = traditional(&free, lambda);
        let expected = ((0.000585f64 / d0).ln() / (1.0 - lambda * 0.07f64).ln()).ceil() as usize;
        assert_eq!(expected, n);
        assert_eq!(s.iterations, n, "λ = {lambda}");
    }
}

#[test]
fn table_ii_traditional_iterations_within_10_percent_at_the_calibrated_tolerance() {
    let scene = paper_scene();
    for (lambda, paper) in [(0.05, 1829usize), (0.1, 914), (0.2, 459)] {
        let (s, trace) = traditional(&scene, lambda);
        assert_eq!(s.outcome, Outcome::Reached, "λ = {lambda}");
        let error = (s.iterations as f64 - paper as f64).abs() / paper as f64;
        assert!(error <= 0.10, "λ = {lambda}: {} iterations vs paper {paper} ({:.1} %)", s.iterations, error * 100.0);
        // Table II "Time" is iterations x λ.
        assert!((s.total_time_s - s.iterations as f64 * lambda).abs() < 1e-9);
        assert!(trace.min_clearance_all_m() > 0.0);
    }
}

#[test]
fn traditional_large_lambda_oscillates_near_the_obstacle_and_small_does_not() {
    // Fig. 12b: with λ = 0.2 the distance to the obstacle bounces; the measure sees it.
    let scene = paper_scene();
    let (_, t005) = traditional(&scene, 0.05);
    let (_, t02) = traditional(&scene, 0.2);
    assert_eq!(metrics::excess_oscillations(&t005, metrics::OSCILLATION_BAND_M), 0);
    assert!(metrics::excess_oscillations(&t02, metrics::OSCILLATION_BAND_M) >= 10);
    assert!(metrics::direction_reversals(&t02) > 0);
}

#[test]
fn modified_planner_beats_table_ii_on_the_paper_scene() {
    let scene = paper_scene();
    let (s, trace) = plan(&scene, Method::Modified);
    assert_eq!(s.outcome, Outcome::Reached);
    assert!(s.iterations <= 132, "{} iterations", s.iterations);
    assert!(s.path_length_m <= 0.383, "{} m", s.path_length_m);
    // Clearance: eq. (9) (r_thick included) over every step's segment, never below zero.
    assert!(trace.min_clearance_all_m() > 0.0);
    for (i, d) in trace.distances_m.iter().enumerate() {
        assert!(*d > 0.0, "point {} inside obstacle {}", i / 2, i % 2);
    }
    // No oscillation: one distance minimum per obstacle at most, no zig-zag.
    for j in 0..2 {
        assert!(metrics::distance_oscillations(&trace, j, metrics::OSCILLATION_BAND_M) <= 1);
    }
    assert_eq!(metrics::direction_reversals(&trace), 0);
    assert_eq!(s.escapes, 0);
    // It ends on the goal.
    assert!((trace.positions_m.last().unwrap() - scene.goal_m).norm() <= scene.goal_tolerance_m);
}

#[test]
fn adaptive_step_follows_eq_13() {
    let scene = paper_scene();
    let (_, trace) = plan(&scene, Method::Modified);
    let [b1, b2, b3] = scene.modified.beta;
    let n = trace.iterations();
    // Every step but the last (capped so it lands on the goal) has λ = β1 + β2 d_goal + β3 d_obs.
    for i in 0..n - 1 {
        let d_obs = trace.distances_at(i).iter().copied().fold(f64::INFINITY, f64::min);
        let lambda = b1 + b2 * trace.goal_distance_m[i] + b3 * d_obs;
        assert!((trace.lambda_s[i] - lambda).abs() < 1e-12, "step {i}");
        let step = trace.positions_m[i + 1] - trace.positions_m[i];
        let force = match trace.step_kind[i] {
            StepKind::Field => trace.f_total[i],
            StepKind::Capture => trace.f_att[i],
            StepKind::Escape => panic!("no escape on the paper scene"),
        };
        assert!((step - lambda * force).norm() < 1e-12, "step {i} is λ F (eq. 12)");
    }
    // Goal capture only acts within 2 d0 of the goal.
    for i in 0..n {
        if trace.step_kind[i] == StepKind::Capture {
            assert!(trace.goal_distance_m[i] < 2.0 * scene.modified.d0);
        }
    }
    assert!(trace.step_kind.iter().filter(|k| **k == StepKind::Field).count() > n - 10);
    assert!(trace.lambda_s[n - 1] <= b1 + b2 * trace.goal_distance_m[n - 1] + b3 * 1.0);
}

#[test]
fn larger_beta_means_fewer_longer_steps() {
    let scene = paper_scene();
    let mut trace = Trace::default();
    let mut last = usize::MAX;
    for beta in [[0.01, 0.0, 1.0], [0.02, 0.0, 2.0], [0.04, 0.0, 4.0]] {
        let options = PlanOptions { beta: Some(beta), ..PlanOptions::default() };
        let s = plan_into(&scene, Method::Modified, &options, &mut trace);
        assert!(s.outcome.reached());
        assert!(s.iterations < last, "β {beta:?}: {} iterations", s.iterations);
        last = s.iterations;
    }
}

#[test]
fn data_file_dt_is_the_lambda_of_the_step_leaving_each_point() {
    let scene = paper_scene();
    let (s, trace) = plan(&scene, Method::Modified);
    let points = trace.path_points();
    assert_eq!(points.len(), s.iterations + 1);
    for i in 0..s.iterations {
        assert_eq!(points[i].position_m, trace.positions_m[i]);
        assert_eq!(points[i].dt_s, trace.lambda_s[i]);
    }
    let moves: f64 = points[..s.iterations].iter().map(|p| p.dt_s).sum();
    assert!((moves - s.total_time_s).abs() < 1e-12);
    let parsed = datafile::parse(&datafile::format(&points, &[]), "t").unwrap();
    assert_eq!(parsed.len(), points.len());
}

#[test]
fn committed_paper_path_is_the_current_planners_output() {
    let scene = paper_scene();
    let (_, trace) = plan(&scene, Method::Modified);
    let file = datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_path_modified.txt")).unwrap();
    let fresh = trace.path_points();
    assert_eq!(file.len(), fresh.len(), "config/paper_path_modified.txt is stale: re-run apf_plan");
    for (a, b) in file.iter().zip(&fresh) {
        assert!((a.position_m - b.position_m).norm() < 1e-8 && (a.dt_s - b.dt_s).abs() < 1e-8);
    }
}

/// The same runs at an uncalibrated, round tolerance (1 mm): the counts beside Table II that
/// do not lean on the calibration (README "Table II"). Each is the calibrated count less the
/// steps of the contraction from 0.585 mm to 1 mm, ln(1 / 0.585) / -ln(1 - λ k_att).
#[test]
fn table_ii_traditional_iterations_at_a_round_1_mm_tolerance() {
    let mut scene = paper_scene();
    scene.goal_tolerance_m = 0.001;
    for (lambda, calibrated) in [(0.05, 1912usize), (0.1, 955), (0.2, 476)] {
        let (s, _) = traditional(&scene, lambda);
        assert_eq!(s.outcome, Outcome::Reached, "λ = {lambda}");
        let fewer = ((0.001f64 / 0.000585).ln() / -(1.0 - lambda * scene.traditional.k_att).ln()).round() as i64;
        println!(
            "λ = {lambda}: {} iterations at 1 mm ({calibrated} at 0.585 mm, {fewer} contraction steps between)",
            s.iterations
        );
        assert!(
            (calibrated as i64 - s.iterations as i64 - fewer).abs() <= 1,
            "λ = {lambda}: {} iterations at 1 mm",
            s.iterations
        );
    }
    let (m, _) = motomini_dik::planner::plan(&scene, Method::Modified);
    println!("modified: {} iterations at 1 mm", m.iterations);
}
