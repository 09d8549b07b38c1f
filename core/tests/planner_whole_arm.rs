//! Whole-arm planning (issue 11, item 1): the paper scene with the tool down and tilted,
//! seeded random scenes against a dense independent check, bad input, and the continuous
//! check itself (no allocation, never more optimistic than dense sampling).
//!
//! The dense independent check builds the five capsules from `Chain::joint_frames` and
//! `Chain::forward` itself (the base column from `base_link`'s origin, 0.103 m below `base`
//! in `urdf/motomini.urdf`), with its own segment-to-point distance, and samples every
//! segment of a joint path every 0.1 mrad of joint motion (largest joint).

use motomini_dik::arm::feasibility::{self, ArmSetup, FeasibilityOptions};
use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::arm::model::{configuration_clearance, ArmModel, DEFAULT_BASE_COLUMN_RADIUS_M};
use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::singularity::SingularityRule;
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::arm::swept::segment_clear;
use motomini_dik::arm::validity::{JointRules, Validity, REFERENCE_PERIOD_S};
use motomini_dik::datafile;
use motomini_dik::kinematics::{ik, tool_down_pose, Chain, IkOptions, JointVector};
use motomini_dik::planner::random;
use motomini_dik::planner::whole_arm::{
    plan_whole_arm, WholeArmError, WholeArmMethod, WholeArmOptions, WholeArmPlan, DEFAULT_TRACKING_ALLOWANCE_M,
};
use motomini_dik::reference::Reference;
use nalgebra::Vector3;

use alloc::allocations;
use motomini_dik_test_support::alloc;

/// The clearance the planned path keeps: the scene's `arm.min_clearance_m` (5 mm, where the
/// online guard halts) plus the planner's tracking allowance.
const MARGIN_M: f64 = 0.005 + DEFAULT_TRACKING_ALLOWANCE_M;
/// Dense sampling step of the independent check (rad of the largest joint).
const DENSE_STEP_RAD: f64 = 1e-4;
/// `base_link`'s origin in `base` (the URDF's fixed joint `base_link-base`).
const BASE_LINK_IN_BASE_M: [f64; 3] = [0.0, 0.0, -0.103];

fn paper() -> Scene {
    Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap()
}

fn scene(text: &str) -> Scene {
    Scene::parse(text, "whole_arm.yaml").unwrap()
}

/// Independent capsule model: [column, shoulder, upper arm, forearm, wrist + tool].
fn independent_capsules(chain: &Chain, q: &JointVector) -> [(Vector3<f64>, Vector3<f64>); 5] {
    let frames = chain.joint_frames(q);
    let o = |i: usize| frames[i].translation.vector;
    let tip = chain.forward(q).translation.vector;
    [(Vector3::from(BASE_LINK_IN_BASE_M), o(1)), (o(0), o(1)), (o(1), o(2)), (o(2), o(3)), (o(3), tip)]
}

fn point_segment_distance(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let t = if ab.norm_squared() > 0.0 { ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
    (a + ab * t - p).norm()
}

fn independent_clearance(chain: &Chain, q: &JointVector, spheres: &[Sphere], radii: &[f64; 5]) -> f64 {
    let mut worst = f64::INFINITY;
    for (k, (a, b)) in independent_capsules(chain, q).iter().enumerate() {
        for s in spheres {
            worst = worst.min(point_segment_distance(&s.center_m, a, b) - s.radius_m - radii[k]);
        }
    }
    worst
}

/// Smallest clearance over the joint path sampled every [`DENSE_STEP_RAD`], and the number of
/// samples below `margin` (m).
fn dense_check(chain: &Chain, path: &[JointVector], spheres: &[Sphere], radii: &[f64; 5], margin: f64) -> (f64, usize) {
    let mut worst = f64::INFINITY;
    let mut below = 0;
    for w in path.windows(2) {
        let dq = w[1] - w[0];
        let n = (dq.amax() / DENSE_STEP_RAD).ceil().max(1.0) as usize;
        for k in 0..=n {
            let c = independent_clearance(chain, &(w[0] + dq * (k as f64 / n as f64)), spheres, radii);
            worst = worst.min(c);
            if c < margin {
                below += 1;
            }
        }
    }
    (worst, below)
}

fn radii(scene: &Scene) -> [f64; 5] {
    let [a, b, c, d] = scene.arm.link_radii;
    [DEFAULT_BASE_COLUMN_RADIUS_M, a, b, c, d]
}

/// Everything a plan promises, checked: ends on start and goal, joint limits, steps, FK.
fn check_plan(scene: &Scene, plan: &WholeArmPlan) {
    let chain = Chain::motomini().unwrap();
    let n = plan.q_rad.len();
    assert!(n >= 2);
    assert_eq!(plan.positions_m.len(), n);
    assert_eq!(plan.rpy_rad.len(), n);
    assert_eq!(plan.dt_s.len(), n);
    assert_eq!(plan.segment_clearance_m.len(), n - 1);
    assert!((plan.positions_m[0] - scene.start_m).norm() < 1e-6);
    assert!((plan.positions_m[n - 1] - scene.goal_m).norm() <= scene.goal_tolerance_m + 1e-9);
    for (i, q) in plan.q_rad.iter().enumerate() {
        assert!(chain.within_limits(q), "sample {i} outside the joint limits");
        assert!((chain.forward(q).translation.vector - plan.positions_m[i]).norm() < 1e-12);
        assert!(plan.dt_s[i] > 0.0 && plan.dt_s[i].is_finite());
    }
    for w in plan.q_rad.windows(2) {
        assert!((w[1] - w[0]).amax() <= 0.1 + 1e-12);
    }
    assert!(plan.min_clearance_m() >= MARGIN_M);
    // Start and goal carry arm.tool_rpy exactly, whatever the tilt allowance.
    let [r, p, y] = scene.arm.tool_rpy;
    let nominal = nalgebra::Rotation3::from_euler_angles(r, p, y);
    for i in [0, n - 1] {
        let e = motomini_dik::kinematics::orientation_error(&nominal, &chain.forward(&plan.q_rad[i]).rotation).norm();
        assert!(e < 1e-6, "sample {i}: {e} rad from arm.tool_rpy");
    }
    assert!((plan.positions_m[n - 1] - scene.goal_m).norm() < 1e-6, "the goal itself, not within the tolerance");
    // Every sample inside the tracker's usable range less the interpolation pad.
    let limiter = JointLimiter::with_defaults(&chain).unwrap();
    let padded = JointRules::tracker(&limiter, SingularityRule::default().halt).padded();
    for (i, q) in plan.q_rad.iter().enumerate() {
        assert!(padded.check_range(q).is_ok(), "sample {i}: {:?}", padded.check_range(q));
    }
    // What the tracker does with the written file: its feasibility pass from the plan's first
    // configuration, and the tracker's own validity (tool lines between the written points).
    let points = plan.path_points();
    let reference = Reference::from_path(&points, REFERENCE_PERIOD_S).unwrap();
    if let Err(e) = feasibility::check(
        &ArmSetup::new(&chain, nominal.matrix(), &limiter),
        &reference,
        &plan.q_rad[0],
        &FeasibilityOptions::default(),
    ) {
        panic!("the feasibility pass refuses a written path: {e}");
    }
    let tracker = Validity::for_scene(scene).unwrap();
    if let Err((i, why)) = tracker.check_path(&plan.q_rad) {
        panic!("segment {i}: {}", tracker.explain(&why));
    }
}

#[test]
fn paper_scene_tool_down_keeps_the_whole_arm_clear_on_a_short_path() {
    let s = paper();
    let plan = plan_whole_arm(&s, &WholeArmOptions::default()).unwrap_or_else(|e| {
        print_free_space(&s);
        panic!("{e}")
    });
    check_plan(&s, &plan);
    let chain = Chain::motomini().unwrap();
    let (dense, below) = dense_check(&chain, &plan.q_rad, &s.obstacles, &radii(&s), MARGIN_M);
    println!(
        "paper scene, tool down: path {:.4} m (straight line {:.4} m), certified clearance {:.2} mm, dense {:.2} mm, \
         {} samples, {:.2} s, max tilt {:.2e} rad, orientation change {:.2e} rad; {:?}",
        plan.path_length_m(),
        (s.goal_m - s.start_m).norm(),
        plan.min_clearance_m() * 1e3,
        dense * 1e3,
        plan.q_rad.len(),
        plan.total_time_s(),
        plan.max_tilt_rad,
        plan.max_orientation_change_rad,
        plan.stats
    );
    if plan.path_length_m() > 1.0 {
        print_free_space(&s);
    }
    // Between samples the tracker interpolates the tool pose (positions linearly), not the
    // joints: the arm there differs from the certified joint path by second-order amounts.
    let model = ArmModel::for_scene(&s, DEFAULT_BASE_COLUMN_RADIUS_M).unwrap();
    let mut deviation: f64 = 0.0;
    for (i, w) in plan.q_rad.windows(2).enumerate() {
        let q_mid = 0.5 * (w[0] + w[1]);
        let p_mid = 0.5 * (plan.positions_m[i] + plan.positions_m[i + 1]);
        let q_task = ik(&chain, &tool_down_pose(&p_mid), &q_mid, &IkOptions::default()).unwrap().q_rad;
        let (a, b) = (model.capsules(&q_mid), model.capsules(&q_task));
        for k in 0..5 {
            deviation = deviation.max((a[k].0 - b[k].0).norm()).max((a[k].1 - b[k].1).norm());
        }
    }
    println!(
        "task-space interpolation between samples moves the arm off the certified joint path by at most {:.2} µm",
        deviation * 1e6
    );
    assert!(deviation < 1e-4, "{deviation}");
    assert_eq!(below, 0, "the dense check finds {below} samples inside the margin");
    assert!(
        dense >= plan.min_clearance_m() - 1e-9,
        "the certified bound {} exceeds the dense minimum {dense}",
        plan.min_clearance_m()
    );
    assert!(plan.path_length_m() <= 0.60, "{}", plan.path_length_m());
    // Tool down all along: the data file needs no rpy columns.
    assert!(!plan.orientation_varies(), "{}", plan.max_orientation_change_rad);
    assert!(plan.path_points().iter().all(|p| p.rpy_rad.is_none()));
    // The paper's end-effector-only path collides (tests/planner_arm_clearance.rs); this one clears the
    // forearm past obstacle 1: the field alone stalls there and RRT-Connect takes over.
    assert_eq!(plan.stats.method, WholeArmMethod::RrtConnect);
}

#[test]
fn paper_scene_with_a_30_degree_tilt_is_shorter_than_half_a_metre() {
    let mut s = paper();
    s.arm.tool_tilt_max_deg = 30.0;
    let plan = plan_whole_arm(&s, &WholeArmOptions::default()).unwrap();
    check_plan(&s, &plan);
    let chain = Chain::motomini().unwrap();
    let (dense, below) = dense_check(&chain, &plan.q_rad, &s.obstacles, &radii(&s), MARGIN_M);
    println!(
        "paper scene, tilt <= 30 deg: path {:.4} m, certified clearance {:.2} mm, dense {:.2} mm, max tilt {:.1} deg, {} samples; {:?}",
        plan.path_length_m(),
        plan.min_clearance_m() * 1e3,
        dense * 1e3,
        plan.max_tilt_rad.to_degrees(),
        plan.q_rad.len(),
        plan.stats
    );
    assert_eq!(below, 0);
    assert!(plan.path_length_m() <= 0.50, "{}", plan.path_length_m());
    assert!(plan.max_tilt_rad <= 30f64.to_radians() + 1e-6);
    // The orientation varies: the data file carries it, and reads back.
    assert!(plan.orientation_varies());
    let points = plan.path_points();
    assert!(points.iter().all(|p| p.rpy_rad.is_some()));
    let text = datafile::format(&points, &["whole-arm, tilt <= 30 deg".into()]);
    let back = datafile::parse(&text, "whole_arm.txt").unwrap();
    assert_eq!(back.len(), points.len());
    for (a, b) in back.iter().zip(&plan.q_rad) {
        let rpy = a.rpy_rad.unwrap();
        let r = nalgebra::Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z);
        let err = motomini_dik::kinematics::orientation_error(&r, &chain.forward(b).rotation).norm();
        assert!(err < 1e-8, "{err} at rpy {rpy:?}");
    }
}

#[test]
fn start_and_goal_on_opposite_sides_of_the_wrist_singularity_are_refused_before_planning() {
    // Tool down low and near the base (joint_5_b past π/2, det J > 0) and higher up in front
    // (joint_5_b below π/2, det J < 0): every joint path between them crosses the wrist
    // singularity. No obstacle: only the singularity makes it impossible.
    let text = "start: [0.14, 0.05, -0.12]\ngoal: [0.22, 0.0, 0.0]\nobstacles: []\n";
    for tilt in [0.0, 30.0] {
        let mut s = scene(text);
        s.arm.tool_tilt_max_deg = tilt;
        match plan_whole_arm(&s, &WholeArmOptions::default()) {
            Err(WholeArmError::Impossible { reason }) => {
                for needle in [
                    "opposite sides of a singularity",
                    "wrist singularity",
                    "joint_5_b",
                    "start [0.1400, 0.0500, -0.1200] m",
                    "move the goal",
                ] {
                    assert!(reason.contains(needle), "`{needle}` not in: {reason}");
                }
            }
            other => panic!("tilt {tilt}: {:?}", other.map(|p| p.stats)),
        }
    }
    // The same start with a goal on its side plans.
    let s = scene("start: [0.14, 0.05, -0.12]\ngoal: [0.12, -0.05, -0.14]\nobstacles: []\n");
    let plan = plan_whole_arm(&s, &WholeArmOptions::default()).unwrap();
    check_plan(&s, &plan);
}

#[test]
fn with_a_tilt_allowance_start_and_goal_keep_the_tool_rpy() {
    // check_plan asserts both ends at arm.tool_rpy; the random scenes with a 30° allowance
    // tilt the tool on the way (most of them) and still end on it.
    let template = {
        let mut t = paper();
        t.arm.tool_tilt_max_deg = 30.0;
        t
    };
    let chain = Chain::motomini().unwrap();
    let (mut planned, mut tilted) = (0, 0);
    for seed in 0..40 {
        let s = random::random_scene(seed, &template);
        if !arm_clear_at_start_and_goal(&chain, &s) {
            continue;
        }
        if let Ok(plan) = plan_whole_arm(&s, &WholeArmOptions::default()) {
            check_plan(&s, &plan);
            planned += 1;
            tilted += usize::from(plan.max_tilt_rad > 1f64.to_radians());
            let points = plan.path_points();
            if let (Some(a), Some(b)) = (points[0].rpy_rad, points.last().unwrap().rpy_rad) {
                for rpy in [a, b] {
                    let r = nalgebra::Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z);
                    let e = motomini_dik::kinematics::orientation_error(
                        &motomini_dik::kinematics::tool_down_rotation(),
                        &r,
                    )
                    .norm();
                    assert!(e < 1e-6, "seed {seed}: the written end is {e} rad off arm.tool_rpy");
                }
            }
        }
    }
    println!("tilt <= 30°: {planned} planned, {tilted} tilted on the way");
    assert!(planned >= 20 && tilted >= 5, "{planned} {tilted}");
}

#[test]
fn paper_scene_with_the_yaw_free_plans_and_stays_clear() {
    let mut s = paper();
    s.arm.tool_yaw = motomini_dik::arm::scene::ToolYaw::Free;
    s.arm.tool_tilt_max_deg = 10.0;
    let plan = plan_whole_arm(&s, &WholeArmOptions::default()).unwrap();
    check_plan(&s, &plan);
    let chain = Chain::motomini().unwrap();
    let (_, below) = dense_check(&chain, &plan.q_rad, &s.obstacles, &radii(&s), MARGIN_M);
    assert_eq!(below, 0);
    assert!(plan.max_tilt_rad <= 10f64.to_radians() + 1e-6);
    println!("paper scene, yaw free, tilt <= 10 deg: path {:.4} m; {:?}", plan.path_length_m(), plan.stats);
}

/// The arm's free space around the paper's straight line, printed when no short tool-down
/// path exists: the tool-down configuration's clearance (mm) on a grid of tool points in the
/// vertical plane through start and goal.
fn print_free_space(s: &Scene) {
    let model = ArmModel::for_scene(s, DEFAULT_BASE_COLUMN_RADIUS_M).unwrap();
    let chain = model.chain();
    let along = (s.goal_m - s.start_m).normalize();
    println!("free space (tool-down arm clearance, mm; '#' inside the margin, '-' no IK) along start -> goal, heights -0.1..+0.15 m:");
    for iz in (0..11).rev() {
        let dz = -0.1 + 0.025 * iz as f64;
        let mut row = format!("{dz:+.3} ");
        let mut seed = JointVector::zeros();
        for ix in 0..=20 {
            let p = s.start_m + along * ((s.goal_m - s.start_m).norm() * ix as f64 / 20.0) + Vector3::z() * dz;
            match ik(chain, &tool_down_pose(&p), &seed, &IkOptions::default()) {
                Ok(sol) => {
                    seed = sol.q_rad;
                    let c = configuration_clearance(&model, &sol.q_rad, &s.obstacles).clearance_m;
                    row += &if c < MARGIN_M { "   #".to_string() } else { format!("{:4.0}", (c * 1e3).min(999.0)) };
                }
                Err(_) => row += "   -",
            }
        }
        println!("{row}");
    }
}

/// Start and goal on opposite sides of the singularities (det J of their tool-down IK from q = 0).
fn opposite_sides(chain: &Chain, s: &Scene) -> bool {
    let det = |p: &Vector3<f64>| {
        let q = ik(chain, &tool_down_pose(p), &JointVector::zeros(), &IkOptions::default()).unwrap().q_rad;
        chain.jacobian(&q).determinant()
    };
    det(&s.start_m) * det(&s.goal_m) < 0.0
}

/// Start and goal poses clear for the whole arm (tool down, IK from q = 0, independent model).
fn arm_clear_at_start_and_goal(chain: &Chain, s: &Scene) -> bool {
    [s.start_m, s.goal_m].iter().all(|p| {
        match ik(chain, &tool_down_pose(p), &JointVector::zeros(), &IkOptions::default()) {
            Ok(sol) => independent_clearance(chain, &sol.q_rad, &s.obstacles, &radii(s)) >= MARGIN_M,
            Err(_) => false,
        }
    })
}

/// Where turning joint 1 from `a` to `b` (rad) puts the independent column or shoulder (which
/// only joint 1 moves) within `margin` of a sphere, sampled every 1 mrad: (joint 1, clearance).
fn independent_first_joint_wall(chain: &Chain, s: &Scene, a: f64, b: f64, margin: f64) -> Option<(f64, f64)> {
    let r = radii(s);
    let n = ((b - a).abs() / 1e-3).ceil().max(1.0) as usize;
    let mut worst: Option<(f64, f64)> = None;
    for k in 0..=n {
        let mut q = JointVector::zeros();
        q[0] = a + (b - a) * k as f64 / n as f64;
        let caps = independent_capsules(chain, &q);
        for (link, (p0, p1)) in caps.iter().take(2).enumerate() {
            for sphere in &s.obstacles {
                let c = point_segment_distance(&sphere.center_m, p0, p1) - sphere.radius_m - r[link];
                if c < margin && worst.map_or(true, |w| c < w.1) {
                    worst = Some((q[0], c));
                }
            }
        }
    }
    worst
}

/// Joint 1 of the tool-down IK (from q = 0) at `p`.
fn q1_at(chain: &Chain, p: &Vector3<f64>) -> f64 {
    ik(chain, &tool_down_pose(p), &JointVector::zeros(), &IkOptions::default()).unwrap().q_rad[0]
}

#[test]
fn a_sphere_beside_the_base_column_that_joint_1_must_turn_past_is_refused_before_planning() {
    // random_scene seed 391: start at 82.5° and goal at -37.2° of azimuth, a sphere at 25°,
    // 0.096 m from the base axis: turning joint 1 from the start to the goal brings the base
    // column within 2.1 mm of it (margin 8 mm), whatever the other joints do.
    let chain = Chain::motomini().unwrap();
    for tilt in [0.0, 30.0] {
        let mut template = paper();
        template.arm.tool_tilt_max_deg = tilt;
        let s = random::random_scene(391, &template);
        assert!(arm_clear_at_start_and_goal(&chain, &s) && !opposite_sides(&chain, &s));
        let wall =
            independent_first_joint_wall(&chain, &s, q1_at(&chain, &s.start_m), q1_at(&chain, &s.goal_m), MARGIN_M);
        let (q1, c) = wall.expect("the independent model finds the wall");
        assert!(c < 0.0025, "{c}");
        match plan_whole_arm(&s, &WholeArmOptions::default()) {
            Err(WholeArmError::Impossible { reason }) => {
                for needle in [
                    "`joint_1_s` must turn from 1.439 rad at the start to -0.649 rad at the goal",
                    "the base column",
                    "obstacles[3]",
                    "within the margin 8.00 mm",
                    "move obstacles[3] away from the base",
                ] {
                    assert!(reason.contains(needle), "`{needle}` not in: {reason}");
                }
                // The planner's model and the independent one put the wall at the same joint_1_s.
                assert!(reason.contains("at `joint_1_s` = 0.44"), "{reason}");
                assert!((q1 - 0.44).abs() < 0.01, "{q1}");
            }
            other => panic!("tilt {tilt}: {:?}", other.map(|p| p.stats)),
        }
    }
    // The same scene without the two spheres beside the base (obstacles[2] and [3]): the turn
    // is free and the scene plans.
    let mut s = random::random_scene(391, &paper());
    s.obstacles.truncate(2);
    let plan = plan_whole_arm(&s, &WholeArmOptions::default()).unwrap();
    check_plan(&s, &plan);
    let v = Validity::for_scene(&s).unwrap();
    assert!(v.check_first_joint_sweep(plan.q_rad[0][0], plan.q_rad.last().unwrap()[0]).is_ok());
}

#[test]
fn random_scenes_are_planned_with_the_whole_arm_clear_and_the_dense_check_agrees() {
    const SCENES: u64 = 600;
    let template = paper();
    let chain = Chain::motomini().unwrap();
    let (mut feasible, mut planned, mut by_field, mut disagreements) = (0usize, 0usize, 0usize, 0usize);
    let mut impossible = 0usize;
    let mut failures = Vec::new();
    let mut times_ms = Vec::new();
    let mut worst_dense = f64::INFINITY;
    for seed in 0..SCENES {
        // Both generators: the project's and the differently drawn one.
        let s = if seed % 2 == 0 {
            random::random_scene(seed / 2, &template)
        } else {
            random::random_scene_wide(seed / 2, &template)
        };
        if !arm_clear_at_start_and_goal(&chain, &s) || opposite_sides(&chain, &s) {
            continue;
        }
        feasible += 1;
        let t0 = std::time::Instant::now();
        let result = plan_whole_arm(&s, &WholeArmOptions::default());
        times_ms.push(t0.elapsed().as_secs_f64() * 1e3);
        // Refused as impossible because joint 1 cannot turn past a sphere beside the base:
        // counted apart only when the independent model finds that wall too.
        if let Err(WholeArmError::Impossible { reason }) = &result {
            let (a, b) = (q1_at(&chain, &s.start_m), q1_at(&chain, &s.goal_m));
            if reason.contains("`joint_1_s` must turn")
                && independent_first_joint_wall(&chain, &s, a, b, MARGIN_M).is_some()
            {
                impossible += 1;
                continue;
            }
        }
        match result {
            Ok(plan) => {
                check_plan(&s, &plan);
                planned += 1;
                if plan.stats.method == WholeArmMethod::Field {
                    by_field += 1;
                }
                let (dense, below) = dense_check(&chain, &plan.q_rad, &s.obstacles, &radii(&s), MARGIN_M);
                worst_dense = worst_dense.min(dense);
                if below > 0 || dense < plan.min_clearance_m() - 1e-9 {
                    disagreements += 1;
                    println!("seed {seed}: reported clear (certified {:.3} mm) but the dense check finds {below} samples below the margin (min {:.3} mm)", plan.min_clearance_m() * 1e3, dense * 1e3);
                }
            }
            Err(e) => failures.push(format!("seed {seed}: {e}")),
        }
    }
    times_ms.sort_by(f64::total_cmp);
    let rate = planned as f64 / (feasible - impossible) as f64;
    println!(
        "random scenes: {planned}/{} planned with the whole arm clear ({:.2} %; {by_field} by the field alone) of {SCENES} scenes \
         ({feasible} with clear ends, {impossible} refused as impossible, confirmed), \
         {disagreements} dense-check disagreements, smallest dense clearance {:.3} mm, plan time median {:.2} ms (wall, debug timing only)",
        feasible - impossible,
        100.0 * rate,
        worst_dense * 1e3,
        times_ms[times_ms.len() / 2]
    );
    for f in &failures {
        println!("  not planned: {f}");
    }
    assert_eq!(disagreements, 0);
    assert!(impossible < feasible / 20, "{impossible} of {feasible} refused as impossible");
    assert!(rate >= 0.99, "{planned}/{}", feasible - impossible);
}

#[test]
fn a_start_or_goal_pose_with_a_link_inside_a_sphere_is_an_error_naming_the_key() {
    // A sphere on the forearm at the start pose (the end-effector itself is clear).
    let s = scene("start: [0.207, 0.1, 0.015]\ngoal: [0.096, -0.201, -0.14]\nobstacles: [{center: [0.15, 0.07, 0.10], radius: 0.02}]\n");
    let e = plan_whole_arm(&s, &WholeArmOptions::default()).unwrap_err();
    assert!(matches!(e, WholeArmError::Scene { key: "start", .. }), "{e}");
    let text = e.to_string();
    assert!(
        text.starts_with("scene key `start`: the arm collides at the start pose")
            && text.contains("inside obstacles[0]"),
        "{text}"
    );
    // The same sphere over the goal's forearm.
    let s = scene("start: [0.096, -0.201, -0.14]\ngoal: [0.207, 0.1, 0.015]\nobstacles: [{center: [0.15, 0.07, 0.10], radius: 0.02}]\n");
    let e = plan_whole_arm(&s, &WholeArmOptions::default()).unwrap_err().to_string();
    assert!(e.starts_with("scene key `goal`: the arm collides at the goal pose"), "{e}");
    // Within the margin but not inside: still the start key, and the margin named.
    let s = scene("start: [0.207, 0.1, 0.015]\ngoal: [0.096, -0.201, -0.14]\nobstacles: [{center: [0.15, 0.07, 0.10], radius: 0.02}]\n");
    let model = ArmModel::for_scene(&s, DEFAULT_BASE_COLUMN_RADIUS_M).unwrap();
    let q = ik(model.chain(), &tool_down_pose(&s.start_m), &JointVector::zeros(), &IkOptions::default()).unwrap().q_rad;
    let c = configuration_clearance(&model, &q, &s.obstacles);
    let mut near = s.clone();
    near.obstacles[0].radius_m = 0.02 + c.clearance_m - 0.002; // 2 mm from the link
    let e = plan_whole_arm(&near, &WholeArmOptions::default()).unwrap_err().to_string();
    assert!(
        e.starts_with("scene key `start`")
            && e.contains("within the margin 8.00 mm (`arm.min_clearance_m` plus the tracking allowance)"),
        "{e}"
    );
}

#[test]
fn an_unreachable_tool_orientation_is_an_error_naming_arm_tool_rpy() {
    // The tool pointing straight up at the paper's start: beyond joint 5's range there.
    let mut s = paper();
    s.arm.tool_rpy = [0.0, 0.0, 0.0];
    let e = plan_whole_arm(&s, &WholeArmOptions::default()).unwrap_err();
    assert!(matches!(e, WholeArmError::Scene { key: "arm.tool_rpy", .. }), "{e}");
    assert!(e.to_string().contains("is not reachable at `start`"), "{e}");
    // A point out of reach names the point's key.
    let s = scene("start: [0.2, 0.0, 0.0]\ngoal: [0.6, 0.0, 0.0]\nobstacles: []\n");
    let e = plan_whole_arm(&s, &WholeArmOptions::default()).unwrap_err().to_string();
    assert!(
        e.starts_with("scene key `goal`: [0.6000, 0.0000, 0.0000] m is") && e.contains("beyond the arm's reach"),
        "{e}"
    );
}

#[test]
fn arm_keys_out_of_range_are_scene_errors_naming_the_key() {
    let base = "start: [0.207, 0.1, 0.015]\ngoal: [0.096, -0.201, -0.14]\nobstacles: []\n";
    for (arm, key, what) in [
        ("{tool_tilt_max_deg: -1}", "arm.tool_tilt_max_deg", "out of range"),
        ("{tool_tilt_max_deg: 90.5}", "arm.tool_tilt_max_deg", "out of range"),
        ("{tool_tilt_max_deg: .nan}", "arm.tool_tilt_max_deg", "not a finite number"),
        ("{tool_tilt_max_deg: .inf}", "arm.tool_tilt_max_deg", "not a finite number"),
        ("{min_clearance_m: -0.001}", "arm.min_clearance_m", "must be >= 0"),
        ("{base_column_radius_m: .nan}", "arm.base_column_radius_m", "not a finite number"),
    ] {
        let e = Scene::parse(&format!("{base}arm: {arm}\n"), "s.yaml").unwrap_err().to_string();
        assert!(e.starts_with(&format!("s.yaml: key `{key}`:")) && e.contains(what), "{arm}: {e}");
    }
    let e = Scene::parse(&format!("{base}arm: {{tool_yaw: loose}}\n"), "s.yaml").unwrap_err().to_string();
    assert!(e.contains("tool_yaw") && e.contains("fixed") && e.contains("free"), "{e}");
    let s = Scene::parse(
        &format!("{base}arm: {{tool_yaw: free, tool_tilt_max_deg: 30, min_clearance_m: 0.01}}\n"),
        "s.yaml",
    )
    .unwrap();
    assert_eq!(s.arm.tool_yaw, motomini_dik::arm::scene::ToolYaw::Free);
    assert_eq!((s.arm.tool_tilt_max_deg, s.arm.min_clearance_m), (30.0, 0.01));
}

#[test]
fn options_out_of_range_are_errors_naming_the_field() {
    let s = paper();
    let e = plan_whole_arm(&s, &WholeArmOptions { joint_step_max_rad: -0.1, ..WholeArmOptions::default() })
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("whole-arm option `joint_step_max_rad`"), "{e}");
    let e =
        plan_whole_arm(&s, &WholeArmOptions { start_q_rad: Some(JointVector::zeros()), ..WholeArmOptions::default() })
            .unwrap_err()
            .to_string();
    assert!(e.starts_with("whole-arm option `start_q_rad`: puts the tool"), "{e}");
}

#[test]
fn a_given_start_configuration_is_the_first_sample() {
    let s = paper();
    let chain = Chain::motomini().unwrap();
    let q0 = ik(&chain, &tool_down_pose(&s.start_m), &JointVector::zeros(), &IkOptions::default()).unwrap().q_rad;
    let plan = plan_whole_arm(&s, &WholeArmOptions { start_q_rad: Some(q0), ..WholeArmOptions::default() }).unwrap();
    assert!((plan.q_rad[0] - q0).amax() < 1e-9);
}

#[test]
fn an_unobstructed_scene_is_planned_by_the_field_on_the_straight_line() {
    let s = scene(
        "start: [0.22, 0.08, 0.0]\ngoal: [0.22, -0.08, 0.0]\nobstacles: [{center: [0.28, 0.0, -0.08], radius: 0.02}]\n",
    );
    let plan = plan_whole_arm(&s, &WholeArmOptions::default()).unwrap();
    check_plan(&s, &plan);
    assert_eq!(plan.stats.method, WholeArmMethod::Field);
    assert!(plan.path_length_m() < (s.goal_m - s.start_m).norm() * 1.01, "{}", plan.path_length_m());
    // About the output step apart, with the modified attraction's Δt (eq. 3): k_att α e^{α d}.
    let steps: Vec<f64> = plan.positions_m.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
    assert!(steps.iter().all(|d| *d <= 0.003 * 1.05), "{:?}", steps.iter().cloned().fold(0.0, f64::max));
    let m = &s.modified;
    let speed = steps[0] / plan.dt_s[0];
    let d = (plan.positions_m[0] - s.goal_m).norm();
    assert!((speed - m.k_att * m.alpha * (m.alpha * d).exp()).abs() < 1e-9, "{speed}");
}

#[test]
fn the_continuous_check_never_certifies_what_dense_sampling_finds_inside_the_margin() {
    let s = paper();
    let model = ArmModel::for_scene(&s, DEFAULT_BASE_COLUMN_RADIUS_M).unwrap();
    let chain = model.chain();
    let limits = chain.limits().clone();
    let mut rng = random::SplitMix64::new(11);
    let (mut certified, mut refused) = (0, 0);
    for _ in 0..400 {
        let q_a = JointVector::from_fn(|i, _| rng.range(limits[i].lower_rad * 0.6, limits[i].upper_rad * 0.6));
        let q_b = q_a + JointVector::from_fn(|_, _| rng.range(-0.15, 0.15));
        // Spheres around the arm's path, some touching it.
        let mid = model.capsules(&(0.5 * (q_a + q_b)));
        let spheres: Vec<Sphere> = (0..3)
            .map(|k| {
                let (a, b) = mid[1 + k];
                let dir = Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)).normalize();
                Sphere { center_m: 0.5 * (a + b) + dir * rng.range(0.05, 0.12), radius_m: rng.range(0.01, 0.03) }
            })
            .collect();
        let (dense, below) = dense_check(chain, &[q_a, q_b], &spheres, &radii(&s), MARGIN_M);
        match segment_clear(&model, &q_a, &q_b, &spheres, MARGIN_M) {
            Ok(lb) => {
                certified += 1;
                assert_eq!(below, 0, "certified ({lb}) but dense sampling finds {below} samples inside");
                assert!(lb <= dense + 1e-9, "bound {lb} above the dense minimum {dense}");
            }
            Err(c) => {
                refused += 1;
                // A refusal names a configuration inside the margin (or an undecidable piece).
                let at = independent_clearance(chain, &c.q_rad, &spheres, &radii(&s));
                assert!(c.unresolved || at < MARGIN_M, "{c}: {at}");
            }
        }
    }
    println!("continuous check on 400 random segments: {certified} certified, {refused} refused");
    assert!(certified > 50 && refused > 50);
}

#[test]
fn the_clearance_checks_do_not_allocate() {
    let s = paper();
    let model = ArmModel::for_scene(&s, DEFAULT_BASE_COLUMN_RADIUS_M).unwrap();
    let q_a = JointVector::new(0.45, 0.46, -0.14, 0.0, 0.6, -0.45);
    let q_b = JointVector::new(-1.1, 1.2, -0.06, 0.0, 1.27, 1.1);
    let probe = std::hint::black_box(vec![1u8; 16]);
    drop(probe);
    let v = Validity::for_scene(&s).unwrap();
    let q_c = JointVector::new(0.45, 0.5, -0.1, 0.0, 0.6, -0.45);
    let before = allocations();
    let c = configuration_clearance(&model, &q_a, &s.obstacles);
    let r = segment_clear(&model, &q_a, &q_b, &s.obstacles, MARGIN_M);
    let _ = std::hint::black_box((c, r));
    assert_eq!(allocations(), before);
    // The validity test's checks (the guard's clearance and swept check, the joint-1 sweep,
    // a configuration, a tracked segment) allocate nothing either.
    let before = allocations();
    let checks = (
        v.clearance(&q_a),
        v.check_motion_clearance(&q_a, &q_b),
        v.certify_clearance(&q_a, &q_c, 0.001),
        v.check_first_joint_sweep(-1.0, 1.0),
        v.check_configuration(&q_a, None),
        v.check_segment(&q_a, &q_c),
    );
    let _ = std::hint::black_box(checks);
    assert_eq!(allocations(), before);
}
