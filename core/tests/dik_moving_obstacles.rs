//! A sphere that crosses the whole-arm paper path while the arm tracks it (the guard in its
//! halt mode), on the simulated plant of the mock (0.18 s transport delay, 20 ms servo lag):
//! 40 Hz stamped markers of a 20 mm sphere (10 mm radius) at 0.2 m/s, crossing where the tool is and 0.5 s
//! ahead of it. The guard certifies each command against where the sphere can be while the
//! command is carried out (its velocity from the stamped poses); the measured arm is judged
//! against the sphere's true positions, continuously (every cycle).

mod common;

use common::*;
use motomini_dik::arm::model::obstacle_clearance;
use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::sphere::Sphere;
use motomini_dik::datafile::{self, PathPoint};
use motomini_dik::dik::guard::{
    Guard, GuardConfig, LiveSet, LiveUpdate, MarkerInput, MARKER_ADD, MARKER_DELETE, MARKER_SPHERE,
};
use motomini_dik::dik::modes::session::Stop;
use motomini_dik::dik::StatusCode;
use motomini_dik::kinematics::JointVector;
use motomini_dik::reference::Reference;
use nalgebra::{UnitQuaternion, Vector3};

const DELAY_S: f64 = 0.18;
const RADIUS_M: f64 = 0.01;
const SPEED_M_S: f64 = 0.2;
/// Half the crossing's length (m): the sphere starts this far on one side of the path.
const REACH_M: f64 = 0.25;

fn paper_scene() -> Scene {
    Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap()
}

fn whole_arm_path() -> Vec<PathPoint> {
    datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_path_whole_arm.txt")).unwrap()
}

fn start_q(path: &[PathPoint]) -> JointVector {
    match path[0].rpy_rad {
        Some(r) => q_at_pose(&path[0].position_m, &UnitQuaternion::from_euler_angles(r.x, r.y, r.z)),
        None => q_at(&path[0].position_m),
    }
}

/// A sphere on a straight line at constant velocity, through `through_m` at `at_s`.
struct Crossing {
    through_m: Vector3<f64>,
    velocity_m_s: Vector3<f64>,
    at_s: f64,
    radius_m: f64,
}

impl Crossing {
    fn center_at(&self, t_s: f64) -> Vector3<f64> {
        self.through_m + self.velocity_m_s * (t_s - self.at_s)
    }

    /// Down across the path (it runs around the base, mostly level: a level crossing would run
    /// into the base column or along the path) through the reference's point at reference time
    /// `on_path_s`, passing it at `at_s` (the clock of the run starts at 0 with the stream).
    fn across(path: &[PathPoint], on_path_s: f64, at_s: f64) -> Crossing {
        let reference = Reference::from_path(path, 0.025).unwrap();
        let through = reference.sample_at(on_path_s).position_m;
        Crossing { through_m: through, velocity_m_s: -Vector3::z() * SPEED_M_S, at_s, radius_m: RADIUS_M }
    }

    /// Head-on along the path: through the reference's point at `on_path_s` at `at_s`, moving
    /// back along the path's tangent there (towards the tool).
    fn head_on(path: &[PathPoint], on_path_s: f64, at_s: f64) -> Crossing {
        let reference = Reference::from_path(path, 0.025).unwrap();
        let through = reference.sample_at(on_path_s).position_m;
        let tangent =
            reference.sample_at(on_path_s + 0.05).position_m - reference.sample_at(on_path_s - 0.05).position_m;
        Crossing { through_m: through, velocity_m_s: -tangent.normalize() * SPEED_M_S, at_s, radius_m: RADIUS_M }
    }
}

/// What a run among the crossing sphere gave: the result, and the measured arm's smallest
/// clearance from the sphere's true positions (m).
struct Outcome {
    run: RunResult,
    min_clearance_m: f64,
}

/// The whole-arm paper run with the crossing sphere as 40 Hz markers (`stamped`: with their
/// time; else unstamped, each a still obstacle where it is).
fn run_among(crossing: &Crossing, stamped: bool) -> Outcome {
    let scene = paper_scene();
    let path = whole_arm_path();
    let config = GuardConfig::for_scene(&scene);
    let guard = Guard::for_scene(&scene, config.clone()).unwrap();
    let model = guard.model().clone();
    let mut set = LiveSet::new(config.max_live_spheres).with_motion_limits(config.motion_limits());
    let mut min_clearance = f64::INFINITY;
    let span_s = REACH_M / crossing.velocity_m_s.norm();
    let mut deleted = false;
    let mut obstacles = |t: f64, q: &JointVector| -> Option<LiveUpdate> {
        let c = crossing.center_at(t);
        let true_sphere = Sphere { center_m: c, radius_m: crossing.radius_m };
        min_clearance = min_clearance.min(obstacle_clearance(&model, q, &[true_sphere], &[]).clearance_m);
        if t < crossing.at_s - span_s || deleted {
            return None;
        }
        let mut marker = MarkerInput {
            frame_id: "base",
            stamp_s: if stamped { t } else { 0.0 },
            ns: "crossing",
            id: 1,
            kind: MARKER_SPHERE,
            action: MARKER_ADD,
            position_m: c.into(),
            orientation_xyzw: [0.0; 4],
            scale_m: [2.0 * crossing.radius_m; 3],
            points_m: &[],
        };
        if t > crossing.at_s + span_s {
            // Out of the cell: deleted (a detector that loses it would leave its motion
            // unknown, and the arm held).
            marker.action = MARKER_DELETE;
            deleted = true;
        }
        let report = set.apply("base", &[marker]);
        assert!(report.refused.is_empty() && report.unusable == 0, "{report:?}");
        Some(set.snapshot())
    };
    let run = simulate_among(
        &path,
        auto_config(),
        start_q(&path),
        SimPlant::mock(DELAY_S),
        40.0,
        Some(guard),
        &mut obstacles,
    );
    Outcome { run, min_clearance_m: min_clearance }
}

fn print(label: &str, o: &Outcome) {
    println!(
        "{label}: min measured clearance from the true sphere {:.2} mm, done {}, {} slowed / {} held cycles, final error {:.3} mm, stopped: {:?}",
        o.min_clearance_m * 1e3,
        o.run.done,
        o.run.slowed_cycles,
        o.run.halted_cycles,
        o.run.final_error_m * 1e3,
        o.run.stopped.as_ref().map(|s| &s.why)
    );
}

const MARGIN_M: f64 = 0.005;

/// The run is complete and the measured arm kept the margin from the sphere.
fn assert_clear(o: &Outcome) {
    assert!(o.run.done, "{:?}", o.run.stopped);
    assert!(o.min_clearance_m >= MARGIN_M, "{:.3} mm", o.min_clearance_m * 1e3);
    assert!(o.run.halted_cycles + o.run.slowed_cycles > 0, "the guard did not act");
    assert!(o.run.final_error_m < 0.001);
}

/// The run ended as a contact with the sphere, never DONE; the stop's text.
fn contact_stop(o: &Outcome) -> &str {
    assert!(!o.run.done);
    let Some(Stop { code: StatusCode::StoppedCollision, why, .. }) = &o.run.stopped else {
        panic!("no collision stop: {:?}", o.run.stopped)
    };
    assert!(why.contains("the measured arm came within the margin"), "{why}");
    assert!(o.min_clearance_m < MARGIN_M);
    why
}

#[test]
fn a_sphere_falling_through_the_path_where_the_tool_is_due_is_waited_for_and_the_run_completes_clear() {
    assert_eq!(paper_scene().arm.min_clearance_m, MARGIN_M);
    // The reference reaches the crossing point at 4 s, when the sphere passes it.
    let at_tool = Crossing::across(&whole_arm_path(), 4.0, 4.0);
    let o = run_among(&at_tool, true);
    print("at the tool, stamped", &o);
    assert_clear(&o);
    // The counterfactual: unstamped markers stand still where they are each cycle; judged so,
    // the arm runs into the falling sphere (the forearm), and the run ends as a contact.
    let o = run_among(&at_tool, false);
    print("at the tool, unstamped", &o);
    let why = contact_stop(&o);
    assert!(why.contains("(standing still)"), "{why}");
}

#[test]
fn a_sphere_falling_through_the_path_half_a_second_ahead_of_the_tool_is_waited_for() {
    let ahead = Crossing::across(&whole_arm_path(), 4.0, 3.5);
    let o = run_among(&ahead, true);
    print("0.5 s ahead, stamped", &o);
    assert_clear(&o);
}

#[test]
fn a_sphere_that_runs_into_the_halted_arm_ends_the_run_as_a_contact_naming_its_speed() {
    let path = whole_arm_path();
    // Head-on along the path, and falling onto the forearm behind the tool: halting cannot
    // keep the margin (halt mode does not retreat).
    for (label, c) in
        [("head-on", Crossing::head_on(&path, 4.0, 3.5)), ("onto the forearm", Crossing::across(&path, 4.0, 4.4))]
    {
        let o = run_among(&c, true);
        print(label, &o);
        let why = contact_stop(&o);
        assert!(why.contains("live sphere (ns \"crossing\", id 1) (moving at 0.200 m/s)"), "{why}");
    }
}

#[test]
fn the_rostests_crossing_a_12_mm_sphere_at_0_1_m_s_is_waited_for() {
    // test/e2e_tcp_guard_crossing.test on the simulated plant: a 12 mm sphere falling at
    // 0.1 m/s through the path where the reference is when it passes.
    let mut c = Crossing::across(&whole_arm_path(), 4.0, 4.0);
    c.velocity_m_s *= 0.5;
    c.radius_m = 0.012;
    let o = run_among(&c, true);
    print("12 mm at 0.1 m/s, at the tool", &o);
    assert_clear(&o);
}
