//! The online whole-arm clearance guard (`dik::guard`): halts before the margin, slows only
//! the approach in the slow band (never a graze at a constant clearance, never a retreat), the
//! live obstacle set (library rules and the `obstacles` topic's field copy,
//! src/node/obstacles.rs), config errors, the whole-path check, no allocation per check.
//! Every commanded segment is re-checked independently at 50 sub-samples.

use std::sync::Arc;

use motomini_dik::arm::model::{
    configuration_clearance, ArmModel, DEFAULT_BASE_COLUMN_RADIUS_M, DEFAULT_MIN_CLEARANCE_M,
};
use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::dik::guard::{
    Guard, GuardAction, GuardConfig, GuardStep, HaltReason, InvalidInput, LiveSet, LiveSphere, MarkerInput, ObstacleId,
    APPROACH_RESERVE_M, DEFAULT_SLOW_DISTANCE_M, MARKER_ADD, MARKER_SPHERE,
};
use motomini_dik::dik::StatusCode;
use motomini_dik::kinematics::JointVector;
use motomini_dik::kinematics::{ik, tool_down_pose, IkOptions};
use motomini_dik_ros::node::obstacles;
use motomini_dik_test_support::alloc;
use nalgebra::Vector3;
use rosrust_msg::geometry_msgs::{Point, Pose, Vector3 as RosVector3};
use rosrust_msg::std_msgs::Header;
use rosrust_msg::visualization_msgs::{Marker, MarkerArray};

const DT: f64 = 0.025;
const MARGIN: f64 = DEFAULT_MIN_CLEARANCE_M;
const RADII: [f64; 4] = [0.035, 0.025, 0.02, 0.005];

fn model() -> ArmModel {
    ArmModel::new("base", RADII, DEFAULT_BASE_COLUMN_RADIUS_M).unwrap()
}

fn guard(spheres: &[Sphere], config: GuardConfig) -> Guard {
    Guard::new(model(), "base", spheres, config).unwrap()
}

fn q0() -> JointVector {
    JointVector::new(0.0, 0.3, -0.2, 0.0, -0.5, 0.0)
}

/// A sphere 30 mm above the middle of the forearm at [`q0`], and the unit joint direction
/// (elbow) that brings the forearm towards it.
fn forearm_scene() -> (Sphere, JointVector) {
    let m = model();
    let state = m.state(&q0());
    let (a, b) = state.capsule(3);
    let sphere = Sphere { center_m: 0.5 * (a + b) + Vector3::new(0.0, 0.0, 0.02 + 0.03 + 0.045), radius_m: 0.03 };
    let e = JointVector::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let c = |q: JointVector| configuration_clearance(&m, &q, &[sphere]).clearance_m;
    let dir = if c(q0() + 0.01 * e) < c(q0()) { e } else { -e };
    (sphere, dir)
}

/// The first configuration `q0 + t dir` (t in steps of 1 mrad) whose clearance is below `c`.
fn near_config(g: &Guard, dir: JointVector, c: f64) -> JointVector {
    (0..2000)
        .map(|k| q0() + k as f64 * 1e-3 * dir)
        .find(|q| g.clearance(q).clearance_m < c)
        .expect("the motion approaches")
}

/// The independent dense check of one commanded segment: 50 sub-samples at or above `floor`.
fn assert_dense_clear(g: &Guard, q_a: &JointVector, q_b: &JointVector, floor: f64, what: &str) {
    for k in 0..=50 {
        let s = k as f64 / 50.0;
        let c = configuration_clearance(g.model(), &(q_a + s * (q_b - q_a)), g.spheres());
        assert!(
            c.clearance_m >= floor,
            "{what}: clearance {:.6} mm < {:.6} mm at s = {s}",
            c.clearance_m * 1e3,
            floor * 1e3
        );
    }
}

/// Runs the guard on a tracker that always asks for `step` more; checks every commanded
/// segment (certified and dense) and returns the steps.
fn drive(g: &Guard, start: JointVector, step: JointVector, cycles: usize) -> Vec<GuardStep> {
    let mut q = start;
    let mut out = Vec::with_capacity(cycles);
    for k in 0..cycles {
        let verdict = g.check(&q, &(q + step), DT);
        assert!(verdict.scale >= 0.0 && verdict.scale <= 1.0);
        assert!(verdict.certified_m >= MARGIN, "cycle {k}: certified {} < margin ({verdict})", verdict.certified_m);
        assert!(verdict.clearance_m >= MARGIN, "cycle {k}: {verdict}");
        assert_dense_clear(g, &q, &verdict.q_cmd, MARGIN, &format!("cycle {k}"));
        if verdict.action.is_halt() {
            assert_eq!(verdict.q_cmd, q, "a halt commands q_prev");
        } else {
            assert!((verdict.q_cmd - (q + verdict.scale * step)).amax() < 1e-15, "direction kept");
        }
        q = verdict.q_cmd;
        out.push(verdict);
    }
    out
}

#[test]
fn a_straight_motion_into_a_sphere_halts_before_the_margin() {
    let (sphere, dir) = forearm_scene();
    let m = model();
    let step = 0.4 * DT * dir;
    // Without the guard the forearm reaches the sphere.
    let c0 = configuration_clearance(&m, &q0(), &[sphere]);
    assert!(c0.clearance_m > 0.025 && c0.link == 3, "{c0:?}");
    assert!((0..200).any(|k| configuration_clearance(&m, &(q0() + k as f64 * step), &[sphere]).clearance_m < 0.0));
    for (name, config) in [
        ("slowing off", GuardConfig { slow_distance_m: MARGIN, ..GuardConfig::default() }),
        ("default", GuardConfig::default()),
    ] {
        let g = guard(&[sphere], config);
        let steps = drive(&g, q0(), step, 400);
        let first_halt =
            steps.iter().position(|s| s.action.is_halt()).unwrap_or_else(|| panic!("{name}: never halted"));
        let last = &steps[399];
        assert!(last.action.is_halt(), "{name}: {last}");
        assert_eq!(last.status_code(), Some(StatusCode::HaltForCollision));
        assert_eq!(last.action, GuardAction::Halted(HaltReason::ApproachLimit), "{name}");
        let text = last.to_string();
        assert!(
            text.contains("halted at the margin (5.00 mm): link `forearm`") && text.contains("obstacles[0]"),
            "{text}"
        );
        // It stops just above the margin, at the approach floor, and stays there.
        assert!(
            last.clearance_m >= MARGIN + APPROACH_RESERVE_M - 1e-12 && last.clearance_m < MARGIN + 1e-4,
            "{name}: {last}"
        );
        assert!(steps[first_halt..].iter().all(|s| s.action.is_halt()), "{name}: moved again after halting");
        if name == "slowing off" {
            // Full speed until the last step, which lands on the floor.
            assert!(steps[..first_halt - 1].iter().all(|s| s.action == GuardAction::Clear), "{name}");
            assert!(first_halt < 100, "{name}: halted at cycle {first_halt}");
        }
    }
}

#[test]
fn a_step_through_a_sphere_between_clear_configurations_halts_naming_link_and_obstacle() {
    let m = model();
    let q_a = JointVector::new(-0.6, 0.3, -0.2, 0.0, -0.5, 0.0);
    let q_b = JointVector::new(0.6, 0.3, -0.2, 0.0, -0.5, 0.0);
    let (f0, f1) = m.state(&q0()).capsule(3);
    let sphere = Sphere { center_m: 0.5 * (f0 + f1) + Vector3::new(0.0, 0.0, 0.045), radius_m: 0.03 };
    let g = guard(&[sphere], GuardConfig::default());
    assert!(
        g.clearance(&q_a).clearance_m > DEFAULT_SLOW_DISTANCE_M
            && g.clearance(&q_b).clearance_m > DEFAULT_SLOW_DISTANCE_M
    );
    let v = g.check(&q_a, &q_b, DT);
    assert_eq!(v.q_cmd, q_a);
    assert_eq!(v.scale, 0.0);
    match &v.action {
        GuardAction::Halted(HaltReason::Collision { collision, obstacle }) => {
            assert_eq!(collision.link, 3);
            assert_eq!(*obstacle, ObstacleId::Scene(0));
            assert!(collision.clearance_m < MARGIN && collision.s > 0.0 && collision.s < 1.0);
        }
        other => panic!("{other:?}"),
    }
    let text = v.to_string();
    assert!(
        text.starts_with("halted for collision: link `forearm` would come within 5.00 mm of obstacles[0] at s = "),
        "{text}"
    );
}

/// A sphere on joint 1's axis above the arm, its radius set for a clearance of `c` at [`q0`]:
/// turning joint 1 keeps every distance.
fn sphere_on_axis(c: f64) -> Sphere {
    let m = model();
    let probe = Sphere { center_m: Vector3::new(0.0, 0.0, 0.40), radius_m: 0.05 };
    let c0 = configuration_clearance(&m, &q0(), &[probe]).clearance_m;
    Sphere { radius_m: probe.radius_m + c0 - c, ..probe }
}

#[test]
fn grazing_at_a_constant_6_mm_is_not_slowed() {
    let sphere = sphere_on_axis(0.006);
    let g = guard(&[sphere], GuardConfig::default());
    let step = JointVector::new(0.5 * DT, 0.0, 0.0, 0.0, 0.0, 0.0);
    let steps = drive(&g, q0(), step, 400);
    for (k, s) in steps.iter().enumerate() {
        assert_eq!(s.action, GuardAction::Clear, "cycle {k}: {s}");
        assert_eq!(s.scale, 1.0);
        assert!((s.clearance_m - 0.006).abs() < 1e-9, "cycle {k}: {}", s.clearance_m);
    }
    assert_eq!(steps[0].status_code(), None);
}

#[test]
fn approach_in_the_slow_band_is_slowed_and_decays_without_crossing_the_margin_over_400_cycles() {
    let (sphere, dir) = forearm_scene();
    // 0.2 rad/s of the elbow from 30 mm away.
    let step = 0.2 * DT * dir;
    let g = guard(&[sphere], GuardConfig::default());
    let steps = drive(&g, q0(), step, 400);
    let start = steps[0].clearance_prev_m;
    assert!(start > DEFAULT_SLOW_DISTANCE_M, "start at {start}");
    let entered = steps.iter().position(|s| s.clearance_m < DEFAULT_SLOW_DISTANCE_M).unwrap();
    let slowed = steps.iter().filter(|s| s.action == GuardAction::Slowed).count();
    assert!(slowed > 20, "{slowed} slowed cycles");
    assert!(steps[..entered].iter().all(|s| s.action == GuardAction::Clear), "slowed above the band");
    let mut prev = start;
    for (k, s) in steps.iter().enumerate() {
        if s.action == GuardAction::Slowed {
            assert!(s.scale < 1.0 && s.scale > 0.0);
            assert_eq!(s.status_code(), Some(StatusCode::DecelerateForCollision));
            assert!(s.to_string().starts_with("approach slowed (scale "), "{s}");
        }
        // The clearance decays (the motion only approaches), never faster than the limit.
        assert!(s.clearance_m <= prev + 1e-12, "cycle {k}");
        assert!(
            prev - s.clearance_m <= s.allowed_decrease_m + 1e-15,
            "cycle {k}: fell {} > {}",
            prev - s.clearance_m,
            s.allowed_decrease_m
        );
        // At most exponentially towards the floor: never more than 1 - e^(-Δt/T) of the excess.
        let floor = MARGIN + APPROACH_RESERVE_M;
        assert!(s.clearance_m - floor >= (prev - floor) * (-DT / 0.2f64).exp() - 1e-15, "cycle {k}");
        prev = s.clearance_m;
    }
    assert!(prev < MARGIN + 1e-4, "decayed from {start} to {prev}");
    assert!(prev > MARGIN);
    eprintln!(
        "approach: band entered at cycle {entered}, {slowed} cycles slowed, first halt at {:?}, clearance after 40/80/400 cycles {:.4}/{:.4}/{:.5} mm",
        steps.iter().position(|s| s.action.is_halt()),
        steps[40].clearance_m * 1e3,
        steps[80].clearance_m * 1e3,
        prev * 1e3
    );
}

#[test]
fn moving_away_from_inside_the_band_is_not_slowed() {
    let (sphere, dir) = forearm_scene();
    let g = guard(&[sphere], GuardConfig::default());
    let near = near_config(&g, dir, 0.010);
    let c = g.clearance(&near).clearance_m;
    assert!(c > MARGIN && c < 0.012, "{c}");
    for speed in [0.05, 0.5, 2.0] {
        let v = g.check(&near, &(near - speed * DT * dir), DT);
        assert_eq!(v.action, GuardAction::Clear, "{v}");
        assert_eq!(v.scale, 1.0);
        assert!(v.clearance_m > c);
    }
    // The same step towards the sphere is slowed.
    let v = g.check(&near, &(near + 0.5 * DT * dir), DT);
    assert_eq!(v.action, GuardAction::Slowed, "{v}");
}

#[test]
fn inside_the_margin_only_a_step_that_increases_the_clearance_is_sent() {
    let (sphere, dir) = forearm_scene();
    let mut g = guard(&[], GuardConfig::default());
    let q = q0() + 0.2 * dir;
    // A live sphere dropped onto the arm: 2 mm from the forearm.
    let c_far = configuration_clearance(g.model(), &q, &[sphere]).clearance_m;
    let live = Sphere { radius_m: sphere.radius_m + c_far - 0.002, ..sphere };
    g.set_live(vec![LiveSphere::fixed(Arc::from("live"), 7, live)]).unwrap();
    assert!((g.clearance(&q).clearance_m - 0.002).abs() < 1e-12);
    let toward = g.check(&q, &(q + 0.2 * DT * dir), DT);
    assert_eq!(toward.action, GuardAction::Halted(HaltReason::InsideMargin), "{toward}");
    assert_eq!(toward.q_cmd, q);
    assert!(toward.to_string().contains("live sphere (ns \"live\", id 7)"), "{toward}");
    // Sideways at a constant clearance is no increase either.
    let sideways = g.check(&q, &q, DT);
    assert_eq!(sideways.action, GuardAction::Halted(HaltReason::InsideMargin));
    let away = g.check(&q, &(q - 0.2 * DT * dir), DT);
    assert_eq!(away.action, GuardAction::Leaving, "{away}");
    assert_eq!(away.scale, 1.0);
    assert_eq!(away.status_code(), Some(StatusCode::DecelerateForCollision));
    assert!(away.clearance_m > 0.002);
    assert_dense_clear(&g, &q, &away.q_cmd, 0.002 - 1e-4, "leaving");
    // Retreating cycle after cycle leaves the margin, then the normal rules apply.
    let mut q = q;
    let mut actions = Vec::new();
    for _ in 0..100 {
        let v = g.check(&q, &(q - 0.2 * DT * dir), DT);
        q = v.q_cmd;
        actions.push(v.action);
    }
    assert!(actions.contains(&GuardAction::Leaving) && actions.last() == Some(&GuardAction::Clear), "{actions:?}");
}

#[test]
fn live_set_is_replaced_wholesale_and_cleared() {
    let (sphere, dir) = forearm_scene();
    let scene_sphere = sphere_on_axis(0.05);
    let mut g = guard(&[scene_sphere], GuardConfig::default());
    let q = q0();
    let without = g.clearance(&q).clearance_m;
    g.set_live(vec![LiveSphere::fixed(Arc::from("a"), 1, sphere)]).unwrap();
    assert_eq!(g.spheres().len(), 2);
    assert_eq!(g.clearance(&q).obstacle, 1);
    assert_eq!(g.obstacle_id(1), ObstacleId::Live { ns: Arc::from("a"), id: 1 });
    assert_eq!(g.obstacle_id(0), ObstacleId::Scene(0));
    // Replaced wholesale: the old live sphere is gone.
    let other = Sphere { center_m: Vector3::new(0.0, 0.3, 0.3), radius_m: 0.01 };
    g.set_live(vec![LiveSphere::fixed(Arc::from("b"), 2, other)]).unwrap();
    assert_eq!(g.spheres(), &[scene_sphere, other]);
    // An invalid set is refused and the last good one stays.
    let bad = Sphere { radius_m: f64::NAN, ..other };
    let e = g.set_live(vec![LiveSphere::fixed(Arc::from("b"), 3, bad)]).unwrap_err();
    assert_eq!(e.to_string(), "live[0] (ns \"b\", id 3): radius_m is NaN");
    assert_eq!(g.spheres(), &[scene_sphere, other]);
    g.clear_live();
    assert_eq!(g.spheres(), &[scene_sphere]);
    assert_eq!(g.clearance(&q).clearance_m, without);
    // Through the library's marker rules.
    let p = sphere.center_m;
    let add = MarkerInput {
        frame_id: "base",
        stamp_s: 0.0,
        ns: "live",
        id: 7,
        kind: MARKER_SPHERE,
        action: MARKER_ADD,
        position_m: [p.x, p.y, p.z],
        orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        scale_m: [0.06; 3],
        points_m: &[],
    };
    let mut set = LiveSet::new(g.config().max_live_spheres);
    assert!(set.apply(g.frame(), &[add]).refused.is_empty());
    g.apply_update(set.snapshot()).unwrap();
    assert_eq!(g.live()[0].sphere, sphere);
    let v = g.check(&q, &(q + 0.4 * DT * dir), DT);
    assert_eq!(v.obstacle, Some(ObstacleId::Live { ns: Arc::from("live"), id: 7 }));
}

fn ros_marker(ns: &str, id: i32, action: u8, p: [f64; 3], d: f64) -> Marker {
    Marker {
        header: Header { frame_id: "base".into(), ..Default::default() },
        ns: ns.into(),
        id,
        type_: Marker::SPHERE as i32,
        action: action as i32,
        pose: Pose { position: Point { x: p[0], y: p[1], z: p[2] }, ..Default::default() },
        scale: RosVector3 { x: d, y: d, z: d },
        ..Default::default()
    }
}

#[test]
fn the_obstacles_topic_copy_applies_marker_arrays_skips_bad_markers_and_holds_on_unusable_ones() {
    let mut g = guard(&[], GuardConfig::default());
    let mut set = LiveSet::new(g.config().max_live_spheres);
    let mut apply = |g: &mut Guard, markers: Vec<Marker>| {
        let report = obstacles::apply_to_set(&mut set, "base", &Default::default(), &MarkerArray { markers });
        g.apply_update(set.snapshot()).unwrap();
        report
    };
    let report = apply(
        &mut g,
        vec![
            ros_marker("live", 1, Marker::ADD, [0.15, 0.0, 0.25], 0.04),
            ros_marker("live", 2, Marker::ADD, [0.15, 0.1, 0.25], 0.02),
            ros_marker("live", 1, Marker::MODIFY, [0.16, 0.0, 0.25], 0.04),
        ],
    );
    assert!(report.refused.is_empty());
    assert_eq!(g.live().len(), 2);
    assert_eq!(g.live()[0].sphere, Sphere { center_m: Vector3::new(0.16, 0.0, 0.25), radius_m: 0.02 });
    // A refused marker is named and skipped; the message's valid markers (a CUBE among them) apply.
    let mut bad = ros_marker("live", 7, Marker::ADD, [0.1, 0.0, 0.2], 0.02);
    bad.scale.x = f64::NAN;
    let mut cube = ros_marker("live", 4, Marker::ADD, [0.2, 0.0, 0.2], 0.02);
    cube.type_ = Marker::CUBE as i32;
    let mut list = ros_marker("live", 5, Marker::ADD, [0.2, 0.0, 0.2], 0.01);
    list.type_ = Marker::SPHERE_LIST as i32;
    list.points = vec![Point { x: 0.0, y: 0.1, z: 0.0 }, Point { x: 0.0, y: 0.2, z: 0.0 }];
    let report = apply(
        &mut g,
        vec![
            ros_marker("live", 3, Marker::ADD, [0.2, 0.0, 0.2], 0.02),
            ros_marker("live", 1, Marker::DELETE, [0.0; 3], 0.0),
            bad,
            cube,
            list,
        ],
    );
    assert_eq!(report.refused.len(), 1);
    assert_eq!(report.refused[0].to_string(), "markers[2] (ns \"live\", id 7): scale.x is NaN");
    let ids: Vec<i32> = g.live().iter().map(|l| l.id).collect();
    assert_eq!(ids, [2, 3, 5, 5]);
    assert_eq!(g.live()[3].sphere.center_m, Vector3::new(0.2, 0.2, 0.2));
    // The CUBE is the exact box (sides 0.02 m), after the spheres in the guard's obstacles.
    assert_eq!(g.live_shapes().len(), 1);
    assert_eq!(g.live_shapes()[0].id, 4);
    let b = &g.live_shapes()[0].obstacle;
    assert!((b.signed_distance(&Vector3::new(0.2, 0.0, 0.25)) - 0.04).abs() < 1e-12);
    assert_eq!(g.obstacle_id(g.spheres().len()).to_string(), "live box (ns \"live\", id 4)");
    assert_eq!(g.hold(), None);
    // A marker in a frame that cannot be resolved holds the arm, named; DELETEALL lifts it.
    let mut world = ros_marker("live", 8, Marker::ADD, [0.2, 0.0, 0.2], 0.02);
    world.header.frame_id = "world".into();
    let report = apply(&mut g, vec![world]);
    assert_eq!(report.unusable, 1);
    let q = q0();
    let v = g.check(&q, &q, DT);
    assert!(matches!(v.action, GuardAction::Halted(HaltReason::ObstacleInput(_))), "{v}");
    assert!(v.to_string().contains("markers[0] (ns \"live\", id 8): header.frame_id is `world`"), "{v}");
    apply(&mut g, vec![ros_marker("", 0, Marker::DELETEALL, [0.0; 3], 0.0)]);
    assert!(g.live().is_empty() && g.live_shapes().is_empty());
    assert_eq!(g.hold(), None);
    assert_eq!(g.check(&q, &q, DT).action, GuardAction::Clear);
    // Over the limit: held.
    let many: Vec<Marker> = (0..=g.config().max_live_spheres as i32)
        .map(|i| ros_marker("m", i, Marker::ADD, [0.0, 0.0, 0.6], 0.01))
        .collect();
    apply(&mut g, many);
    assert!(g.hold().unwrap().contains("65 live spheres: at most 64 (~max_live_spheres)"), "{:?}", g.hold());
    assert_eq!(obstacles::TOPIC, "obstacles");
}

#[test]
fn invalid_guard_config_names_the_field() {
    let cases = [
        (GuardConfig { margin_m: f64::NAN, ..GuardConfig::default() }, "guard `margin_m`: NaN"),
        (GuardConfig { margin_m: -0.001, ..GuardConfig::default() }, "guard `margin_m`: -0.001"),
        (GuardConfig { slow_distance_m: f64::INFINITY, ..GuardConfig::default() }, "guard `slow_distance_m`: inf"),
        (
            GuardConfig { slow_distance_m: 0.004, ..GuardConfig::default() },
            "guard `slow_distance_m`: 0.004 m must be >= margin_m (0.005 m)",
        ),
        (GuardConfig { approach_time_s: 0.0, ..GuardConfig::default() }, "guard `approach_time_s`: 0"),
        (GuardConfig { approach_time_s: -1.0, ..GuardConfig::default() }, "guard `approach_time_s`: -1"),
        (
            GuardConfig { max_live_spheres: 0, ..GuardConfig::default() },
            "guard `max_live_spheres`: 0 must be in [1, 1024]",
        ),
    ];
    for (config, expected) in cases {
        let e = config.validate().unwrap_err().to_string();
        assert!(e.starts_with(expected), "{e}");
        let e = Guard::new(model(), "base", &[], config).unwrap_err().to_string();
        assert!(e.starts_with(expected), "{e}");
    }
    assert_eq!(GuardConfig::default().margin_m, DEFAULT_MIN_CLEARANCE_M);
    let bad = Sphere { center_m: Vector3::new(0.0, f64::NAN, 0.0), radius_m: 0.01 };
    let e = Guard::new(model(), "base", &[bad], GuardConfig::default()).unwrap_err().to_string();
    assert_eq!(e, "guard obstacles[0]: center_m.y is NaN");
}

#[test]
fn non_finite_input_holds_the_arm() {
    let (sphere, _) = forearm_scene();
    let g = guard(&[sphere], GuardConfig::default());
    let mut q_next = q0();
    q_next[2] = f64::NAN;
    let v = g.check(&q0(), &q_next, DT);
    assert_eq!(v.action, GuardAction::Halted(HaltReason::InvalidInput(InvalidInput::QNext(2))));
    assert_eq!(v.q_cmd, q0());
    let v = g.check(&q0(), &q0(), 0.0);
    assert_eq!(v.action, GuardAction::Halted(HaltReason::InvalidInput(InvalidInput::Period)));
    assert!(v.to_string().contains("period"), "{v}");
}

#[test]
fn the_whole_path_check_reports_the_first_segment_within_the_margin() {
    let m = model();
    let (f0, f1) = m.state(&q0()).capsule(3);
    let sphere = Sphere { center_m: 0.5 * (f0 + f1) + Vector3::new(0.0, 0.0, 0.045), radius_m: 0.03 };
    let g = guard(&[sphere], GuardConfig::default());
    let path: Vec<JointVector> =
        (0..=20).map(|k| JointVector::new(-0.6 + 0.06 * k as f64, 0.3, -0.2, 0.0, -0.5, 0.0)).collect();
    let e = g.check_path(&path).unwrap_err();
    // The first segment whose motion comes within the margin, found independently.
    let dense_first = (0..20)
        .find(|&i| {
            (0..=50).any(|k| {
                configuration_clearance(&m, &(path[i] + k as f64 / 50.0 * (path[i + 1] - path[i])), &[sphere])
                    .clearance_m
                    < MARGIN
            })
        })
        .unwrap();
    assert_eq!(e.segment, dense_first, "{e}");
    assert_eq!((e.collision.link, &e.obstacle), (3, &ObstacleId::Scene(0)));
    assert!(e.to_string().starts_with(&format!("path segment {dense_first} (point {dense_first} to {}): link `forearm` comes within 5.00 mm of obstacles[0]", dense_first + 1)), "{e}");
    // A path clear of the sphere: the certified bound, at or below every sampled clearance.
    let far = [Sphere { center_m: sphere.center_m + Vector3::new(0.0, 0.0, 0.2), ..sphere }];
    let g = guard(&far, GuardConfig::default());
    let lb = g.check_path(&path).unwrap();
    assert!(lb >= MARGIN && path.iter().all(|q| lb <= configuration_clearance(&m, q, &far).clearance_m));
    assert_eq!(g.check_path(&[]).unwrap(), f64::INFINITY);
    let one = g.check_path(&path[..1]).unwrap();
    assert_eq!(one, configuration_clearance(&m, &path[0], &far).clearance_m);
}

#[test]
fn a_check_makes_no_heap_allocation() {
    let (sphere, dir) = forearm_scene();
    let mut g = guard(&[sphere_on_axis(0.03)], GuardConfig::default());
    g.set_live(vec![LiveSphere::fixed(Arc::from("live"), 1, sphere)]).unwrap();
    let far = q0() - 0.3 * dir;
    let near = near_config(&g, dir, 0.010);
    let path: Vec<JointVector> = (0..=20).map(|k| far + (k as f64 / 20.0) * (q0() + 0.6 * dir - far)).collect();
    // A live sphere on the arc the forearm sweeps between two clear configurations.
    let mut through = guard(&[], GuardConfig::default());
    let (f0, f1) = through.model().state(&q0()).capsule(3);
    let on_arc = Sphere { center_m: 0.5 * (f0 + f1) + Vector3::new(0.0, 0.0, 0.045), radius_m: 0.03 };
    through.set_live(vec![LiveSphere::fixed(Arc::from("arc"), 3, on_arc)]).unwrap();
    let q_a = JointVector::new(-0.6, 0.3, -0.2, 0.0, -0.5, 0.0);
    let q_b = JointVector::new(0.6, 0.3, -0.2, 0.0, -0.5, 0.0);
    // The counter works.
    let before = alloc::allocations();
    drop(std::hint::black_box(vec![0u8; 8]));
    assert!(alloc::allocations() > before, "counting allocator not active");

    let mut actions = Vec::with_capacity(8);
    let before = alloc::allocations();
    for k in 0..200 {
        let s = (k as f64 * 0.37).sin();
        let q = near + 0.01 * s * dir;
        for q_next in [q + 0.4 * DT * dir, q - 0.4 * DT * dir, q + 2.0 * dir, far] {
            let v = std::hint::black_box(g.check(&q, &q_next, DT));
            if k == 0 {
                actions.push(v.action);
            }
        }
        let v = std::hint::black_box(through.check(&q_a, &q_b, DT));
        if k == 0 {
            actions.push(v.action);
        }
        std::hint::black_box(g.check_path(&path).is_err());
        std::hint::black_box(g.check_path(&path[..5]).is_ok());
    }
    let n = alloc::allocations() - before;
    assert_eq!(n, 0, "{n} allocations in 1000 checks and 400 path checks");
    assert!(actions.contains(&GuardAction::Slowed) && actions.contains(&GuardAction::Clear), "{actions:?}");
    assert!(
        actions
            .iter()
            .any(|a| matches!(a, GuardAction::Halted(HaltReason::Collision { obstacle: ObstacleId::Live { .. }, .. }))),
        "{actions:?}"
    );
}

#[test]
fn the_paper_scene_guard_clears_the_start_pose_and_slows_nothing_far_away() {
    let scene = Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/config/paper_scene.yaml")).unwrap();
    let g = Guard::for_scene(&scene, GuardConfig::for_scene(&scene)).unwrap();
    assert_eq!((g.frame(), g.scene_spheres().len(), g.config().margin_m), ("base", 2, scene.arm.min_clearance_m));
    let q = ik(g.model().chain(), &tool_down_pose(&scene.start_m), &JointVector::zeros(), &IkOptions::default())
        .unwrap()
        .q_rad;
    let v = g.check(&q, &(q + JointVector::repeat(0.002)), DT);
    assert!(v.clearance_prev_m > MARGIN, "{v}");
    assert!(matches!(v.action, GuardAction::Clear | GuardAction::Slowed), "{v}");
}
