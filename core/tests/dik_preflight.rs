//! The checks before anything moves as one verdict (`dik::checks::preflight::check`) on the project's
//! data files: the whole-arm path with the paper scene goes, clear by the validity test's
//! certified bound; the paper's own path with the paper scene is refused naming the line, the
//! link and the sphere (or, with `~on_path_collision: guard`, starts with the point reported);
//! a one-point path at the arm ends as "already at the goal", elsewhere it is refused; an
//! unreachable line is refused naming it; a path faster than the joints is re-timed; an unusable obstacles
//! input is refused as a collision stop.

use motomini_dik::arm::feasibility::{ArmSetup, FeasibilityOptions};
use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::arm::scene::Scene;
use motomini_dik::datafile;
use motomini_dik::dik::checks::preflight::{check, Clearance, Input, OnPathCollision, Refusal, Verdict, REFUSED};
use motomini_dik::dik::guard::{Guard, GuardConfig, LiveUpdate};
use motomini_dik::dik::StatusCode;
use motomini_dik::kinematics::{tool_down_rotation, Chain, JointVector};
use motomini_dik::reference::Reference;
use motomini_dik::robot::paper_start_q;
use nalgebra::{Matrix3, Vector3};

fn file(name: &str) -> String {
    format!("{}/../{name}", env!("CARGO_MANIFEST_DIR"))
}

struct Case {
    chain: Chain,
    limiter: JointLimiter,
    rd: Matrix3<f64>,
    points: Vec<datafile::PathPoint>,
    lines: Vec<usize>,
    reference: Reference,
    guard: Guard,
}

fn case(path: &str) -> Case {
    let chain = Chain::motomini().unwrap();
    let limiter = JointLimiter::with_defaults(&chain).unwrap();
    let n = datafile::read_numbered(file(path)).unwrap();
    let reference = Reference::from_path(&n.points, 0.025).unwrap().with_source_lines(&n.lines).unwrap();
    let scene = Scene::read(file("config/paper_scene.yaml")).unwrap();
    let guard = Guard::for_scene(&scene, GuardConfig::for_scene(&scene)).unwrap();
    Case { chain, limiter, rd: *tool_down_rotation().matrix(), points: n.points, lines: n.lines, reference, guard }
}

impl Case {
    fn input(&self, q_arm_rad: JointVector, on_path_collision: OnPathCollision) -> Input<'_> {
        Input {
            arm: ArmSetup::new(&self.chain, &self.rd, &self.limiter),
            reference: &self.reference,
            points: &self.points,
            lines: &self.lines,
            q_arm_rad,
            degenerate_path_m: 0.001,
            orientation_tolerance_rad: 0.01,
            options: FeasibilityOptions::default(),
            guard: &self.guard,
            on_path_collision,
        }
    }

    fn verdict(&self) -> Verdict {
        check(&self.input(paper_start_q(), OnPathCollision::Refuse))
    }
}

#[test]
fn the_whole_arm_path_goes_clear_of_the_paper_scene() {
    let c = case("config/paper_path_whole_arm.txt");
    let Verdict::Go(go) = c.verdict() else { panic!("{:?}", c.verdict()) };
    assert_eq!(go.q_path.len(), c.reference.samples().len());
    let Clearance::Clear { lowest_m, spheres, margin_m } = go.clearance else { panic!("{:?}", go.clearance) };
    assert_eq!(spheres, c.guard.spheres().len());
    assert!(spheres > 0);
    assert!(lowest_m >= margin_m, "{lowest_m} < {margin_m}");
    // The same path, joint path and spheres by the guard's own check: both certify it clear.
    assert!(c.guard.check_path(&go.q_path).is_ok());
}

#[test]
fn the_paper_path_into_the_scene_is_refused_naming_line_link_and_sphere() {
    let c = case("config/paper_path_modified.txt");
    let Verdict::Refuse(r) = c.verdict() else { panic!("{:?}", c.verdict()) };
    assert_eq!(r.code(), StatusCode::StoppedCollision);
    let Refusal::Clearance(b) = &r else { panic!("{r:?}") };
    let text = r.to_string();
    assert!(b.at.as_deref().is_some_and(|a| a.starts_with("line ")), "{b:?}");
    assert!(text.contains("link `"), "{text}");
    assert!(text.contains("obstacles["), "{text}");
    assert!(text.contains(REFUSED), "{text}");
    assert!((b.time_s - b.sample as f64 * 0.025).abs() < 1e-12);
    // ~on_path_collision: guard: the same point, reported, and the run goes.
    let Verdict::Go(go) = check(&c.input(paper_start_q(), OnPathCollision::Guard)) else { panic!() };
    assert_eq!(go.clearance, Clearance::Blocked(b.clone()));
}

#[test]
fn a_one_point_path_ends_at_the_arm_and_is_refused_elsewhere() {
    let c = case("test/data/refuse_one_point.txt");
    assert!(matches!(c.verdict(), Verdict::AlreadyAtGoal { points: 1, .. }), "{:?}", c.verdict());
    let away = paper_start_q() + JointVector::repeat(0.05);
    let Verdict::Refuse(r) = check(&c.input(away, OnPathCollision::Refuse)) else { panic!() };
    assert!(matches!(r, Refusal::Degenerate { points: 1, .. }), "{r:?}");
    assert_eq!(r.code(), StatusCode::StoppedFault);
    assert!(r.to_string().contains("give a path from the arm's position"));
}

#[test]
fn an_unreachable_line_is_refused_naming_it() {
    let c = case("test/data/refuse_reach_path.txt");
    let Verdict::Refuse(Refusal::Infeasible(e)) = c.verdict() else { panic!("{:?}", c.verdict()) };
    assert_eq!(e.line(), Some(61));
}

#[test]
fn a_path_faster_than_the_joints_is_retimed_along_it() {
    let mut c = case("config/paper_path_whole_arm.txt");
    // The paper's start to a point 0.3 m away, then back part way, in 0.1 s each; no spheres.
    let pt = |x, y, z| datafile::PathPoint { position_m: Vector3::new(x, y, z), rpy_rad: None, dt_s: 0.1 };
    c.points = vec![pt(0.207, 0.1, 0.015), pt(0.1, -0.15, 0.015), pt(0.15, -0.1, 0.05)];
    c.lines = vec![1, 2, 3];
    c.reference = Reference::from_path(&c.points, 0.025).unwrap().with_source_lines(&c.lines).unwrap();
    c.guard = Guard::without_scene("base", GuardConfig::default()).unwrap();
    let Verdict::Go(go) = c.verdict() else { panic!("{:?}", c.verdict()) };
    let (r, t) = go.retimed.as_ref().expect("re-timed");
    assert!(t.rounds >= 1 && (t.planned_s - 0.2).abs() < 1e-12, "{t:?}");
    assert!(t.delay_s > 0.2 && (t.duration_s - r.duration_s()).abs() < 1e-12, "{t:?}");
    assert_eq!(go.q_path.len(), r.samples().len());
    assert!(go.timing_warning.is_some());
    assert_eq!(go.clearance, Clearance::NoSpheres);
}

#[test]
fn an_unusable_obstacles_input_is_refused_as_a_collision_stop() {
    let mut c = case("config/paper_path_whole_arm.txt");
    c.guard
        .apply_update(LiveUpdate { spheres: vec![], shapes: vec![], hold: Some("markers[0]: frame `world`".into()) })
        .unwrap();
    let Verdict::Refuse(r) = c.verdict() else { panic!() };
    assert_eq!(r, Refusal::ObstaclesUnusable("markers[0]: frame `world`".into()));
    assert_eq!(r.code(), StatusCode::StoppedCollision);
}
