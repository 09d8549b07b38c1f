//! The whole-arm paths tracked by the closed loop with the online clearance guard on (issue 11):
//! on the simulated plant of the mock (0.18 s delay + 20 ms servo lag), the tool-down plan and
//! the tilted one (rpy columns: full pose), with every configuration of the true arm checked
//! against the scene; a path into a sphere halts before the margin and stops.

mod common;

use common::*;
use motomini_dik::arm::scene::Scene;
use motomini_dik::datafile::{self, PathPoint};
use motomini_dik::dik::guard::{Guard, GuardConfig};
use motomini_dik::dik::modes::session::Stop;
use motomini_dik::dik::{StatusCode, TrackerConfig};
use motomini_dik::planner::whole_arm::{plan_whole_arm, WholeArmOptions};
use nalgebra::UnitQuaternion;

const DELAY_S: f64 = 0.18;
const SERVO_LAG_S: f64 = 0.02;

fn paper_scene() -> Scene {
    Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap()
}

fn guard(scene: &Scene) -> Guard {
    Guard::for_scene(scene, GuardConfig::for_scene(scene)).unwrap()
}

fn start_q(path: &[PathPoint]) -> motomini_dik::kinematics::JointVector {
    match path[0].rpy_rad {
        Some(r) => q_at_pose(&path[0].position_m, &UnitQuaternion::from_euler_angles(r.x, r.y, r.z)),
        None => q_at(&path[0].position_m),
    }
}

#[test]
fn the_committed_whole_arm_path_is_the_current_planners_output() {
    let committed = datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_path_whole_arm.txt")).unwrap();
    let plan = plan_whole_arm(&paper_scene(), &WholeArmOptions::default()).unwrap().path_points();
    assert_eq!(
        committed.len(),
        plan.len(),
        "re-run: apf_plan --scene config/paper_scene.yaml --whole-arm --out config/paper_path_whole_arm.txt"
    );
    for (a, b) in committed.iter().zip(&plan) {
        assert!((a.position_m - b.position_m).amax() < 1e-8 && (a.dt_s - b.dt_s).abs() < 1e-8, "{a:?} vs {b:?}");
    }
}

#[test]
fn the_tool_down_whole_arm_path_is_tracked_within_2_mm_and_the_arm_stays_clear() {
    let scene = paper_scene();
    let path = plan_whole_arm(&scene, &WholeArmOptions::default()).unwrap().path_points();
    let r =
        simulate_guarded(&path, auto_config(), start_q(&path), DELAY_S, SERVO_LAG_S, 0.0, 40.0, Some(guard(&scene)));
    println!(
        "whole arm, tool down: max error {:.3} mm at {:.2} s, final {:.4} mm, arrival {:?} s, min true-arm clearance {:.2} mm, {} slowed / {} held cycles",
        r.max_error_during_motion_m * 1e3,
        r.max_error_at_s,
        r.final_error_m * 1e3,
        r.arrival_delay_s,
        r.min_clearance_m * 1e3,
        r.slowed_cycles,
        r.halted_cycles
    );
    assert!(r.done && r.stopped.is_none());
    assert!(r.max_error_during_motion_m < 0.002, "{}", r.max_error_during_motion_m);
    assert!(r.final_error_m < 0.0005);
    assert!(r.arrival_delay_s.is_some_and(|d| d.abs() < 0.5), "{:?}", r.arrival_delay_s);
    assert!(r.min_clearance_m >= scene.arm.min_clearance_m, "{}", r.min_clearance_m);
    assert_eq!(r.halted_cycles, 0);
}

#[test]
fn the_tilted_whole_arm_path_is_tracked_as_full_poses_and_the_arm_stays_clear() {
    let mut scene = paper_scene();
    scene.arm.tool_tilt_max_deg = 30.0;
    let plan = plan_whole_arm(&scene, &WholeArmOptions::default()).unwrap();
    assert!(plan.orientation_varies());
    let path = plan.path_points();
    let r =
        simulate_guarded(&path, auto_config(), start_q(&path), DELAY_S, SERVO_LAG_S, 0.0, 40.0, Some(guard(&scene)));
    println!(
        "whole arm, tilt <= 30 deg ({:.1} deg): max error {:.3} mm, orientation {:.4} rad, final {:.4} mm / {:.5} rad, arrival {:?} s, min true-arm clearance {:.2} mm, {} slowed / {} held cycles",
        plan.max_tilt_rad.to_degrees(),
        r.max_error_during_motion_m * 1e3,
        r.max_orientation_error_rad,
        r.final_error_m * 1e3,
        r.final_orientation_error_rad,
        r.arrival_delay_s,
        r.min_clearance_m * 1e3,
        r.slowed_cycles,
        r.halted_cycles
    );
    assert!(r.done && r.stopped.is_none());
    assert!(r.max_error_during_motion_m < 0.002, "{}", r.max_error_during_motion_m);
    assert!(r.max_orientation_error_rad < 0.01, "{}", r.max_orientation_error_rad);
    assert!(r.final_error_m < 0.0005);
    assert!(r.arrival_delay_s.is_some_and(|d| d.abs() < 0.5), "{:?}", r.arrival_delay_s);
    assert!(r.min_clearance_m >= scene.arm.min_clearance_m, "{}", r.min_clearance_m);
}

#[test]
fn a_path_into_a_sphere_halts_before_the_margin_and_stops_after_the_timeout() {
    let scene = Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../test/data/guard_scene.yaml")).unwrap();
    let path = datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../test/data/guard_into_obstacle.txt")).unwrap();
    let config = TrackerConfig { collision_halt_timeout_s: 2.0, ..auto_config() };
    let r = simulate_guarded(&path, config, start_q(&path), DELAY_S, SERVO_LAG_S, 0.0, 40.0, Some(guard(&scene)));
    println!(
        "into a sphere: min true-arm clearance {:.3} mm, {} slowed / {} held cycles, stopped: {:?}",
        r.min_clearance_m * 1e3,
        r.slowed_cycles,
        r.halted_cycles,
        r.stopped
    );
    assert!(!r.done);
    let Some(Stop { code: StatusCode::StoppedCollision, why, .. }) = &r.stopped else {
        panic!("no collision stop: {:?}", r.stopped)
    };
    assert!(
        why.contains("held 2.0 s by the clearance guard")
            && why.contains("link `wrist_tool`")
            && why.contains("obstacles[0]"),
        "{why}"
    );
    assert!(r.slowed_cycles > 0 && r.halted_cycles > 0);
    assert!(r.min_clearance_m >= scene.arm.min_clearance_m, "{}", r.min_clearance_m);
    assert!(r.min_clearance_m < scene.arm.min_clearance_m + 0.001, "it came close: {}", r.min_clearance_m);
}

#[test]
fn without_a_guard_the_same_path_would_enter_the_sphere() {
    // The counterfactual of the test above: the guard is what keeps the arm out.
    let scene = Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../test/data/guard_scene.yaml")).unwrap();
    let path = datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../test/data/guard_into_obstacle.txt")).unwrap();
    let g = guard(&scene);
    let q: Vec<_> = path.iter().map(|p| q_at(&p.position_m)).collect();
    let inside = (0..=100)
        .map(|k| k as f64 / 100.0)
        .map(|s| g.clearance(&(q[0] + (q[1] - q[0]) * s)).clearance_m)
        .fold(f64::INFINITY, f64::min);
    assert!(inside < 0.0, "{inside}");
}
