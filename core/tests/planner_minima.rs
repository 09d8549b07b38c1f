//! Local minima (an obstacle on the start-goal line) and seeded random scenes.

use motomini_dik::arm::scene::Scene;
use motomini_dik::planner::{plan, plan_into, random, Method, Outcome, PlanOptions, Trace};

fn head_on() -> Scene {
    Scene::parse(
        "start: [0.25, 0.0, 0.0]\ngoal: [0.10, 0.0, 0.0]\nobstacles: [{center: [0.175, 0.0, 0.0], radius: 0.03}]\n",
        "head_on.yaml",
    )
    .unwrap()
}

#[test]
fn head_on_obstacle_traps_the_traditional_planner() {
    let (s, trace) = plan(&head_on(), Method::Traditional);
    let Outcome::LocalMinimum { position_m, .. } = s.outcome else { panic!("{:?}", s.outcome) };
    // Stuck in front of the sphere, on the line, where attraction and repulsion cancel.
    assert!(position_m.x > 0.175 + 0.03 && position_m.y.abs() < 1e-9 && position_m.z.abs() < 1e-9);
    assert!(trace.min_clearance_all_m() > 0.0);
}

#[test]
fn modified_planner_detects_the_stall_and_escapes_around_the_sphere() {
    let scene = head_on();
    let (s, trace) = plan(&scene, Method::Modified);
    assert_eq!(s.outcome, Outcome::Reached);
    assert!(s.escapes >= 1 && trace.escape_steps() > 0);
    assert!(trace.min_clearance_all_m() > 0.0);
    // It went around: off the line by more than the sphere's radius somewhere.
    let max_off = trace.positions_m.iter().map(|p| p.yz().norm()).fold(0.0, f64::max);
    assert!(max_off > 0.03, "{max_off}");
    // Without the escape the modified fields stall too.
    let mut t = Trace::default();
    let no_escape = PlanOptions { escape: Some(false), ..PlanOptions::default() };
    let s = plan_into(&scene, Method::Modified, &no_escape, &mut t);
    assert!(matches!(s.outcome, Outcome::LocalMinimum { .. }), "{:?}", s.outcome);
}

#[test]
fn iteration_limit_is_reported() {
    let mut scene = head_on();
    scene.max_iterations = 10;
    let (s, trace) = plan(&scene, Method::Modified);
    assert_eq!(s.outcome, Outcome::IterationLimit);
    assert_eq!(s.iterations, 10);
    assert_eq!(trace.positions_m.len(), 11);
}

#[test]
fn a_step_through_an_obstacle_is_a_collision_and_is_not_taken() {
    let mut scene = head_on();
    scene.traditional.lambda = 13.0; // λ k_att = 0.91: one jump almost to the goal, through the sphere
    let (s, trace) = plan(&scene, Method::Traditional);
    let Outcome::Collision { iteration, obstacle, clearance_m } = s.outcome else { panic!("{:?}", s.outcome) };
    assert_eq!((iteration, obstacle), (0, 0));
    assert!(clearance_m < 0.0);
    assert_eq!(trace.iterations(), 0);
}

#[test]
fn random_scenes_never_collide_and_the_modified_planner_reaches_them() {
    let template = head_on();
    let mut trace = Trace::default();
    let mut reached = 0;
    for seed in 0..200 {
        let scene = random::random_scene(seed, &template);
        for method in [Method::Traditional, Method::Modified] {
            let s = plan_into(&scene, method, &PlanOptions::default(), &mut trace);
            assert!(!matches!(s.outcome, Outcome::Collision { .. }), "seed {seed} {method:?}: {}", s.outcome);
            assert!(trace.min_clearance_all_m() >= 0.0);
            if method == Method::Modified && s.outcome.reached() {
                reached += 1;
            }
        }
    }
    assert!(reached >= 198, "{reached}/200");
}
