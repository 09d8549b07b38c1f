//! The benchmark's random scenes are inside the arm's reach (tool pointing down).

use motomini_dik::arm::scene::Scene;
use motomini_dik::kinematics::{ik, tool_down_pose, IkOptions, JointVector};
use motomini_dik::planner::{arm_clearance, random};

#[test]
fn every_benchmark_scene_starts_and_ends_inside_the_tool_down_workspace() {
    let template = Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap();
    let chain = arm_clearance::chain_for(&template).unwrap();
    let mut failures = Vec::new();
    for seed in 0..1000 {
        let scene = random::random_scene(seed, &template);
        assert!((1..=6).contains(&scene.obstacles.len()));
        for (name, p) in [("start", scene.start_m), ("goal", scene.goal_m)] {
            if ik(&chain, &tool_down_pose(&p), &JointVector::zeros(), &IkOptions::default()).is_err() {
                failures.push(format!("seed {seed} {name} {p:?}"));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}
