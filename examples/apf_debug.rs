use motomini_dik::planner::*;
fn main() {
    let scene = Scene::read("config/paper_scene.yaml").unwrap();
    let seed: u64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let sc = random::random_scene(seed, &scene);
    println!("start {:?} goal {:?}", sc.start_m.as_slice(), sc.goal_m.as_slice());
    for o in &sc.obstacles { println!("  sphere c {:.4?} r {:.4}", o.center_m.as_slice(), o.radius_m); }
    let mut t = Trace::default();
    let s = plan_into(&sc, Method::Modified, &PlanOptions::default(), &mut t);
    println!("{} escapes {}", s.outcome, s.escapes);
    for i in (0..t.iterations()).step_by(5) {
        let d = t.distances_at(i);
        println!("{i:4} p [{:.4} {:.4} {:.4}] dg {:.4} esc {} lam {:.3} d {:.4?} |F| {:.4}", t.positions_m[i].x, t.positions_m[i].y, t.positions_m[i].z, t.goal_distance_m[i], t.escaping[i] as u8, t.lambda_s[i], d, t.f_total[i].norm());
    }
}
