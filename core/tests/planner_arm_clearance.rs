//! Whole-arm clearance: capsules from the URDF joint frames, IK along the path.

use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::kinematics::{Chain, JointVector};
use motomini_dik::planner::{arm_clearance, plan, plan_into, Method, Outcome, PlanOptions};
use nalgebra::Vector3;

fn scene(text: &str) -> Scene {
    Scene::parse(text, "arm.yaml").unwrap()
}

#[test]
fn capsules_follow_the_urdf_frames() {
    let chain = Chain::motomini().unwrap();
    let c = arm_clearance::capsules(&chain, &JointVector::zeros());
    // q = 0 in `base`: joint 2 at 0.02 m forward, elbow 0.165 m above it, wrist 0.165 m ahead,
    // tool0 0.04 m below the wrist at (0.185, 0, 0.125) (shared/motomini.md).
    assert!((c[1].0 - Vector3::new(0.02, 0.0, 0.0)).norm() < 1e-9);
    assert!((c[2].0 - Vector3::new(0.02, 0.0, 0.165)).norm() < 1e-9);
    assert!((c[3].0 - Vector3::new(0.185, 0.0, 0.165)).norm() < 1e-9);
    assert!((c[3].1 - Vector3::new(0.185, 0.0, 0.125)).norm() < 1e-9);
    let radii = [0.035, 0.025, 0.02, 0.005];
    let on_forearm = [Sphere { center_m: Vector3::new(0.1, 0.0, 0.2), radius_m: 0.02 }];
    let (clearance, link, obstacle) = arm_clearance::link_clearance(&chain, &JointVector::zeros(), &on_forearm, &radii);
    assert_eq!((link, obstacle), (2, 0));
    assert!((clearance - (0.035 - 0.02 - 0.02)).abs() < 1e-9, "{clearance}");
}

#[test]
fn ik_pass_reaches_every_path_point_continuously() {
    let s = scene("start: [0.207, 0.1, 0.015]\ngoal: [0.096, -0.201, -0.14]\nobstacles: [{center: [0.168, 0.017, 0.04], radius: 0.03}]\n");
    let (_, trace) = plan(&s, Method::Modified);
    let report = arm_clearance::check_path(&s, &trace.positions_m).unwrap();
    let chain = arm_clearance::chain_for(&s).unwrap();
    for (q, p) in report.q_rad.iter().zip(&trace.positions_m) {
        assert!(chain.within_limits(q));
        assert!((chain.forward(q).translation.vector - p).norm() < 1e-5);
    }
    assert!(report.max_joint_step_rad < 0.2, "{}", report.max_joint_step_rad);
    assert_eq!(report.clearance_per_point_m.len(), trace.positions_m.len());
}

#[test]
fn paper_path_passes_under_the_second_sphere_and_the_forearm_would_hit_it() {
    // The paper keeps only the end-effector clear: its path dips under obstacle 1 while the
    // forearm comes down from above, through the sphere.
    let s = Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap();
    let (_, trace) = plan(&s, Method::Modified);
    let report = arm_clearance::check_path(&s, &trace.positions_m).unwrap();
    assert!(report.min_clearance_m < 0.0);
    assert_eq!((arm_clearance::LINK_NAMES[report.link], report.obstacle), ("forearm", 1));
}

#[test]
fn a_sphere_beside_the_path_clears_the_whole_arm() {
    let s = scene(
        "start: [0.22, 0.08, 0.0]\ngoal: [0.22, -0.08, 0.0]\nobstacles: [{center: [0.28, 0.0, -0.02], radius: 0.02}]\n",
    );
    let (summary, trace) = plan(&s, Method::Modified);
    assert!(summary.outcome.reached());
    let report = arm_clearance::check_path(&s, &trace.positions_m).unwrap();
    assert!(report.min_clearance_m > 0.0, "{}", report.min_clearance_m);
}

#[test]
fn unreachable_points_are_reported_with_their_index() {
    let s = scene("start: [0.2, 0.0, 0.0]\ngoal: [0.6, 0.0, 0.0]\nobstacles: []\n");
    let points = [Vector3::new(0.2, 0.0, 0.0), Vector3::new(0.6, 0.0, 0.0)];
    let e = arm_clearance::check_path(&s, &points).unwrap_err().to_string();
    assert!(e.starts_with("path point 1 at [0.6000, 0.0000, 0.0000] m has no IK solution"), "{e}");
}

#[test]
fn arm_aware_planning_finds_a_path_the_whole_arm_clears() {
    // The end-effector-only path is clear, but the forearm sweeps through the sphere.
    let s = scene("start: [0.2152, 0.1064, -0.1144]\ngoal: [0.1061, 0.2017, -0.0191]\nobstacles: [{center: [0.1846, 0.1734, -0.0541], radius: 0.0299}]\n");
    let (summary, trace) = plan(&s, Method::Modified);
    assert!(summary.outcome.reached());
    let report = arm_clearance::check_path(&s, &trace.positions_m).unwrap();
    assert!(report.min_clearance_m < 0.0, "{}", report.min_clearance_m);

    let mut trace = motomini_dik::planner::Trace::default();
    let options = PlanOptions { arm_aware: true, ..PlanOptions::default() };
    let summary = plan_into(&s, Method::Modified, &options, &mut trace);
    assert!(summary.outcome.reached(), "{}", summary.outcome);
    assert!(trace.min_clearance_all_m() > 0.0);
    let report = arm_clearance::check_path(&s, &trace.positions_m).unwrap();
    assert!(report.min_clearance_m > 0.0, "{}", report.min_clearance_m);
}

#[test]
fn arm_aware_planning_stops_on_an_arm_collision_at_the_start() {
    // A sphere on the forearm at the start pose: nothing to plan.
    let s = scene("start: [0.207, 0.1, 0.015]\ngoal: [0.096, -0.201, -0.14]\nobstacles: [{center: [0.15, 0.07, 0.10], radius: 0.02}]\n");
    let mut trace = motomini_dik::planner::Trace::default();
    let options = PlanOptions { arm_aware: true, ..PlanOptions::default() };
    let summary = plan_into(&s, Method::Modified, &options, &mut trace);
    let Outcome::ArmCollision { iteration, link, obstacle, clearance_m } = summary.outcome else {
        panic!("{}", summary.outcome)
    };
    assert_eq!((iteration, obstacle), (0, 0));
    assert!(link <= 2 && clearance_m < 0.0);
}
