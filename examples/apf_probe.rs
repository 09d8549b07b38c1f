use motomini_dik::planner::*;
fn main() {
    let scene = Scene::read("config/paper_scene.yaml").unwrap();
    let args: Vec<f64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    for lam in [0.05, 0.1, 0.2] {
        let mut t = Trace::default();
        let s = plan_into(&scene, Method::Traditional, &PlanOptions { lambda_s: Some(lam), ..Default::default() }, &mut t);
        println!("trad {lam}: {:?} it {} len {:.4} time {:.2} clr {:.4} osc {} rev {}", s.outcome, s.iterations, s.path_length_m, s.total_time_s, t.min_clearance_all_m(), metrics::excess_oscillations(&t, 0.03), metrics::direction_reversals(&t));
    }
    let beta = if args.len() == 3 { Some([args[0], args[1], args[2]]) } else { None };
    let mut t = Trace::default();
    let s = plan_into(&scene, Method::Modified, &PlanOptions { beta, ..Default::default() }, &mut t);
    println!("mod: {:?} it {} len {:.4} time {:.2} clr {:.4} osc {} rev {} esc {}", s.outcome, s.iterations, s.path_length_m, s.total_time_s, t.min_clearance_all_m(), metrics::excess_oscillations(&t, 0.03), metrics::direction_reversals(&t), s.escapes);
    let t0 = std::time::Instant::now();
    let mut ok = [0; 2]; let mut its = [0usize; 2];
    for seed in 0..1000 { let sc = random::random_scene(seed, &scene);
        for (k, m) in [Method::Traditional, Method::Modified].into_iter().enumerate() {
            let s = plan_into(&sc, m, &PlanOptions { beta, ..Default::default() }, &mut t);
            if s.outcome.reached() { ok[k] += 1; its[k] += s.iterations; } else if k == 1 && std::env::var("V").is_ok() { println!("seed {seed}: {} n={}", s.outcome, sc.obstacles.len()); }
        }
    }
    println!("random: trad {} ({}), mod {} ({}) in {:?}", ok[0], its[0] / ok[0].max(1), ok[1], its[1] / ok[1].max(1), t0.elapsed());
}
