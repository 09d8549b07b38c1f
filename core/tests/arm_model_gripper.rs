//! The checked arm is the user's arm: with a gripper in the robot description
//! (`urdf/motomini_gripper.urdf`, a 40 x 40 x 80 mm box fixed past `tool0`) and a sphere the
//! bare flange clears by 10 mm but the gripper would enter, the preflight refuses naming the
//! gripper link, the whole-arm planner plans around it, and the guard halts at the margin on a
//! live sphere, all judged on the gripper's volume. The arm's own capsules are the bundled
//! URDF's, figure for figure.

use std::sync::Arc;

use motomini_dik::arm::feasibility::{ArmSetup, FeasibilityOptions};
use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::arm::link_volumes::{plain_mesh_path, RobotDescription};
use motomini_dik::arm::model::{configuration_clearance, ArmModel, ArmRadii};
use motomini_dik::arm::scene::{ArmParams, Scene};
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::datafile;
use motomini_dik::dik::checks::preflight::{check, Clearance, Input, OnPathCollision, Refusal, Verdict};
use motomini_dik::dik::guard::{Guard, GuardAction, GuardConfig, HaltReason, LiveSphere};
use motomini_dik::kinematics::{ik, tool_down_pose, tool_down_rotation, IkOptions, JointVector, Pose};
use motomini_dik::planner::whole_arm::{plan_whole_arm_for, WholeArmOptions};
use motomini_dik::reference::Reference;
use motomini_dik::robot::paper_start_q;
use nalgebra::{Point3, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const GRIPPER_URDF: &str = "urdf/motomini_gripper.urdf";
const MARGIN_M: f64 = 0.005;
const DT_S: f64 = 0.025;

fn file(name: &str) -> String {
    format!("{}/../{name}", env!("CARGO_MANIFEST_DIR"))
}

fn bare() -> ArmModel {
    ArmModel::with_default_radii("base").unwrap()
}

fn gripper() -> ArmModel {
    let xml = std::fs::read_to_string(file(GRIPPER_URDF)).unwrap();
    let description = RobotDescription { urdf_xml: &xml, source_name: GRIPPER_URDF, mesh_path: &plain_mesh_path };
    ArmModel::from_description(&description, "base", "tool0", &ArmRadii::of(&ArmParams::default())).unwrap()
}

/// A point `along_m` down the gripper's axis from `tool0` at `q`.
fn on_gripper_axis(model: &ArmModel, q: &JointVector, along_m: f64) -> Vector3<f64> {
    let tool: Pose = model.chain().forward(q);
    tool.transform_point(&Point3::new(0.0, 0.0, along_m)).coords
}

/// Smallest clearance over the joint path, every segment at 20 sub-samples.
fn dense_clearance(model: &ArmModel, path: &[JointVector], spheres: &[Sphere]) -> f64 {
    let mut lowest = f64::INFINITY;
    for w in path.windows(2) {
        for k in 0..=20 {
            let q = w[0] + (k as f64 / 20.0) * (w[1] - w[0]);
            lowest = lowest.min(configuration_clearance(model, &q, spheres).clearance_m);
        }
    }
    lowest
}

/// A sphere at the gripper's far end (70 mm past `tool0`) at the path's middle sample, its
/// radius set so that the bare arm clears it by 10 mm over the whole (dense) path.
fn sphere_in_the_grippers_way(path: &[JointVector]) -> Sphere {
    let centre = on_gripper_axis(&bare(), &path[path.len() / 2], 0.07);
    let point = Sphere { center_m: centre, radius_m: 0.0 };
    let d = dense_clearance(&bare(), path, &[point]);
    Sphere { center_m: centre, radius_m: d - 0.010 }
}

#[test]
fn the_gripper_is_a_capsule_past_the_flange_and_the_arm_keeps_the_bundled_capsules() {
    let (b, g) = (bare(), gripper());
    assert_eq!(b.capsule_count(), 5);
    assert_eq!(g.capsule_count(), 6);
    assert_eq!(g.link_name(5), "gripper");
    let mut rng = StdRng::seed_from_u64(5);
    let limits = b.chain().limits().clone();
    for _ in 0..100 {
        let q = JointVector::from_fn(|i, _| rng.gen_range(limits[i].lower_rad..limits[i].upper_rad));
        let (sb, sg) = (b.state(&q), g.state(&q));
        for k in 0..5 {
            assert_eq!(b.link_name(k), g.link_name(k));
            assert_eq!(b.radii_m()[k], g.radii_m()[k]);
            let ((a0, b0), (a1, b1)) = (sb.capsule(k), sg.capsule(k));
            assert!((a0 - a1).norm() < 1e-12 && (b0 - b1).norm() < 1e-12, "capsule {k} at {q:?}");
        }
        // Every corner of the box (tool0's frame, z from 0 to 80 mm) is inside the capsule.
        let (a, c) = sg.capsule(5);
        let tool = g.chain().forward(&q);
        for corner in 0..8 {
            let x = if corner & 1 == 1 { 0.02 } else { -0.02 };
            let y = if corner & 2 == 2 { 0.02 } else { -0.02 };
            let z = if corner & 4 == 4 { 0.08 } else { 0.0 };
            let p = tool.transform_point(&Point3::new(x, y, z)).coords;
            let t = ((p - a).dot(&(c - a)) / (c - a).norm_squared()).clamp(0.0, 1.0);
            assert!((p - (a + t * (c - a))).norm() <= g.radii_m()[5] + 1e-12, "corner {corner} at {q:?}");
        }
    }
}

struct Case {
    chain: motomini_dik::kinematics::Chain,
    limiter: JointLimiter,
    rd: nalgebra::Matrix3<f64>,
    points: Vec<datafile::PathPoint>,
    lines: Vec<usize>,
    reference: Reference,
}

fn case() -> Case {
    let chain = bare().chain().clone();
    let limiter = JointLimiter::with_defaults(&chain).unwrap();
    let n = datafile::read_numbered(file("config/paper_path_whole_arm.txt")).unwrap();
    let reference = Reference::from_path(&n.points, 0.025).unwrap().with_source_lines(&n.lines).unwrap();
    Case { chain, limiter, rd: *tool_down_rotation().matrix(), points: n.points, lines: n.lines, reference }
}

impl Case {
    fn verdict(&self, guard: &Guard) -> Verdict {
        check(&Input {
            arm: ArmSetup::new(&self.chain, &self.rd, &self.limiter),
            reference: &self.reference,
            points: &self.points,
            lines: &self.lines,
            q_arm_rad: paper_start_q(),
            degenerate_path_m: 0.001,
            orientation_tolerance_rad: 0.01,
            options: FeasibilityOptions::default(),
            guard,
            on_path_collision: OnPathCollision::Refuse,
        })
    }
}

#[test]
fn the_preflight_refuses_a_sphere_the_bare_flange_clears_naming_the_gripper() {
    let c = case();
    let Verdict::Go(free) = c.verdict(&Guard::new(bare(), "base", &[], GuardConfig::default()).unwrap()) else {
        panic!("the whole-arm path goes without spheres")
    };
    let sphere = sphere_in_the_grippers_way(&free.q_path);
    assert!(sphere.radius_m > 0.01, "{sphere:?}");
    // The bare arm: clear by 10 mm (certified between samples, a little lower than sampled).
    let Verdict::Go(go) = c.verdict(&Guard::new(bare(), "base", &[sphere], GuardConfig::default()).unwrap()) else {
        panic!("the bare flange clears the sphere")
    };
    let Clearance::Clear { lowest_m, .. } = go.clearance else { panic!("{:?}", go.clearance) };
    assert!(lowest_m > 0.009 && lowest_m <= 0.010 + 1e-9, "{lowest_m}");
    // The gripper enters it: refused before anything moves, naming the gripper.
    let verdict = c.verdict(&Guard::new(gripper(), "base", &[sphere], GuardConfig::default()).unwrap());
    let Verdict::Refuse(Refusal::Clearance(blocked)) = &verdict else { panic!("{verdict:?}") };
    let text = Refusal::Clearance(blocked.clone()).to_string();
    assert!(text.contains("link `gripper` comes within 5.00 mm of obstacles[0]"), "{text}");
}

#[test]
fn the_whole_arm_planner_plans_around_the_gripper() {
    let mut scene = Scene::read(file("config/paper_scene.yaml")).unwrap();
    scene.obstacles.clear();
    let options = WholeArmOptions::default();
    let free = plan_whole_arm_for(&scene, bare(), &options).unwrap();
    let sphere = sphere_in_the_grippers_way(&free.q_rad);
    scene.obstacles = vec![sphere];
    // The bare arm's plan with the sphere keeps the bare arm clear, and not the gripper.
    let bare_plan = plan_whole_arm_for(&scene, bare(), &options).unwrap();
    assert!(dense_clearance(&bare(), &bare_plan.q_rad, &[sphere]) >= MARGIN_M);
    let gripper_on_bare_plan = dense_clearance(&gripper(), &bare_plan.q_rad, &[sphere]);
    assert!(gripper_on_bare_plan < 0.0, "the gripper enters the sphere on the bare plan: {gripper_on_bare_plan}");
    // The gripper's plan keeps the gripper clear.
    let plan = plan_whole_arm_for(&scene, gripper(), &options).unwrap();
    let lowest = dense_clearance(&gripper(), &plan.q_rad, &[sphere]);
    assert!(lowest >= MARGIN_M, "gripper clearance {lowest}");
    assert!(plan.min_clearance_m() >= scene.arm.min_clearance_m, "{}", plan.min_clearance_m());
    assert!((plan.positions_m.last().unwrap() - scene.goal_m).norm() < 1e-3);
}

#[test]
fn the_guard_halts_at_the_margin_judged_on_the_grippers_volume() {
    let g = gripper();
    // The tool pointing down 0.22 m in front of the base.
    let down = tool_down_pose(&Vector3::new(0.22, 0.0, 0.0));
    let q0 = ik(g.chain(), &down, &paper_start_q(), &IkOptions::default()).unwrap().q_rad;
    let radius = g.radii_m()[5];
    // A live sphere 30 mm below the gripper's end, on its axis.
    let r = 0.02;
    let sphere = Sphere { center_m: on_gripper_axis(&g, &q0, 0.08 + radius + 0.03 + r), radius_m: r };
    let mut guard = Guard::new(g.clone(), "base", &[], GuardConfig::default()).unwrap();
    guard.set_live(vec![LiveSphere::fixed(Arc::from("camera"), 4, sphere)]).unwrap();
    let c0 = guard.clearance(&q0);
    assert!((c0.clearance_m - 0.03).abs() < 1e-9, "{c0:?}");
    // Towards it: the tool moves down its own axis at 20 mm/s without turning.
    let towards = |q: &JointVector| {
        let axis = on_gripper_axis(&g, q, 1.0) - on_gripper_axis(&g, q, 0.0);
        let twist = nalgebra::Vector6::new(axis.x, axis.y, axis.z, 0.0, 0.0, 0.0) * 0.02 * DT_S;
        g.chain().jacobian(q).try_inverse().unwrap() * twist
    };
    let mut q = q0;
    let mut last = None;
    for k in 0..400 {
        let v = guard.check(&q, &(q + towards(&q)), DT_S);
        assert!(v.clearance_m >= MARGIN_M, "cycle {k}: {v}");
        assert!(dense_clearance(&g, &[q, v.q_cmd], &[sphere]) >= MARGIN_M, "cycle {k}");
        q = v.q_cmd;
        last = Some(v);
    }
    let last = last.unwrap();
    assert_eq!(last.action, GuardAction::Halted(HaltReason::ApproachLimit), "{last}");
    let text = last.to_string();
    assert!(text.contains("halted at the margin (5.00 mm): link `gripper`"), "{text}");
    assert!(text.contains("live sphere (ns \"camera\", id 4)"), "{text}");
    // The bare arm there is still far from it: the gripper's volume judged the halt.
    let bare_clearance = configuration_clearance(&bare(), &q, &[sphere]).clearance_m;
    assert!(bare_clearance > 0.08, "{bare_clearance}");
}
