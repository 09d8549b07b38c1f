//! A sphere that crosses the whole-arm paper path while the arm tracks it (the guard in its
//! halt mode), on the simulated plant of the mock (0.18 s transport delay, 20 ms servo lag):
//! 40 Hz stamped markers of a 20 mm sphere (10 mm radius) at 0.2 m/s, crossing where the tool is and 0.5 s
//! ahead of it. The guard certifies each command against where the sphere can be while the
//! command is carried out (its velocity from the stamped poses); the measured arm is judged
//! against the sphere's true positions, continuously (every cycle).

mod common;

use common::moving::{paper_scene, path_point, run_among, whole_arm_path, Motion, MovingSphere, Outcome};
use motomini_dik::dik::law::tracker::Avoidance;
use motomini_dik::dik::modes::session::Stop;
use motomini_dik::dik::StatusCode;
use nalgebra::Vector3;

const DELAY_S: f64 = 0.18;
const RADIUS_M: f64 = 0.01;
const SPEED_M_S: f64 = 0.2;
/// Half the crossing's length (m): the sphere starts this far on one side of the path.
const REACH_M: f64 = 0.25;
const MARGIN_M: f64 = 0.005;

/// A sphere falling (the path runs around the base, mostly level: a level crossing would run
/// into the base column or along the path) through the reference's point at reference time
/// `on_path_s`, passing it at `at_s` (the clock of the run starts at 0 with the stream).
fn falling(on_path_s: f64, at_s: f64, radius_m: f64, speed_m_s: f64) -> MovingSphere {
    let (through_m, _) = path_point(&whole_arm_path(), on_path_s);
    let motion = Motion::Line { through_m, velocity_m_s: -Vector3::z() * speed_m_s, at_s };
    let span_s = REACH_M / speed_m_s;
    MovingSphere::new(radius_m, motion, at_s - span_s, at_s + span_s)
}

/// Head-on along the path: through the reference's point at `on_path_s` at `at_s`, moving
/// back along the path's tangent there (towards the tool).
fn head_on(on_path_s: f64, at_s: f64) -> MovingSphere {
    let (through_m, tangent) = path_point(&whole_arm_path(), on_path_s);
    let motion = Motion::Line { through_m, velocity_m_s: -tangent * SPEED_M_S, at_s };
    let span_s = REACH_M / SPEED_M_S;
    MovingSphere::new(RADIUS_M, motion, at_s - span_s, at_s + span_s)
}

/// The whole-arm paper run among `sphere` (40 Hz markers, `stamped` or not), halt mode.
fn run_with(sphere: MovingSphere, stamped: bool) -> Outcome {
    run_among(&paper_scene(), &whole_arm_path(), &mut [sphere], (stamped, Avoidance::Halt), DELAY_S, 40.0)
}

/// The same in damp mode (stamped markers).
fn run_damped(sphere: MovingSphere) -> Outcome {
    run_among(&paper_scene(), &whole_arm_path(), &mut [sphere], (true, Avoidance::damp()), DELAY_S, 40.0)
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
    let at_tool = || falling(4.0, 4.0, RADIUS_M, SPEED_M_S);
    let o = run_with(at_tool(), true);
    print("at the tool, stamped", &o);
    assert_clear(&o);
    // The counterfactual: unstamped markers stand still where they are each cycle; judged so,
    // the arm runs into the falling sphere (the forearm), and the run ends as a contact.
    let o = run_with(at_tool(), false);
    print("at the tool, unstamped", &o);
    let why = contact_stop(&o);
    assert!(why.contains("(standing still)"), "{why}");
}

#[test]
fn a_sphere_falling_through_the_path_half_a_second_ahead_of_the_tool_is_waited_for() {
    let o = run_with(falling(4.0, 3.5, RADIUS_M, SPEED_M_S), true);
    print("0.5 s ahead, stamped", &o);
    assert_clear(&o);
}

#[test]
fn a_sphere_that_runs_into_the_halted_arm_ends_the_run_as_a_contact_naming_its_speed() {
    // Head-on along the path, and falling onto the forearm behind the tool: halting cannot
    // keep the margin (halt mode does not retreat).
    for (label, c) in [("head-on", head_on(4.0, 3.5)), ("onto the forearm", falling(4.0, 4.4, RADIUS_M, SPEED_M_S))] {
        let o = run_with(c, true);
        print(label, &o);
        let why = contact_stop(&o);
        assert!(why.contains("live sphere (ns \"moving\", id 0) (moving at 0.200 m/s)"), "{why}");
    }
}

#[test]
fn the_rostests_crossing_a_12_mm_sphere_at_0_1_m_s_is_waited_for() {
    // test/e2e_tcp_guard_crossing.test on the simulated plant: a 12 mm sphere falling at
    // 0.1 m/s through the path where the reference is when it passes.
    let o = run_with(falling(4.0, 4.0, 0.012, 0.1), true);
    print("12 mm at 0.1 m/s, at the tool", &o);
    assert_clear(&o);
}

#[test]
fn in_damp_mode_the_arm_steers_around_every_crossing_keeps_the_margin_and_completes() {
    // The crossings of the tests above, halt mode's contacts among them: the dampers steer the
    // arm around the sphere, the path waits, and the arm returns to it.
    for (label, c) in [
        ("damp: at the tool", falling(4.0, 4.0, RADIUS_M, SPEED_M_S)),
        ("damp: 0.5 s ahead", falling(4.0, 3.5, RADIUS_M, SPEED_M_S)),
        ("damp: head-on", head_on(4.0, 3.5)),
        ("damp: onto the forearm", falling(4.0, 4.4, RADIUS_M, SPEED_M_S)),
        ("damp: 12 mm at 0.1 m/s", falling(4.0, 4.0, 0.012, 0.1)),
    ] {
        let o = run_damped(c);
        print(label, &o);
        assert!(o.run.done, "{label}: {:?}", o.run.stopped);
        assert!(o.min_clearance_m >= MARGIN_M, "{label}: {:.3} mm", o.min_clearance_m * 1e3);
        assert!(o.run.slowed_cycles > 0, "{label}: the dampers did not act");
        assert!(o.run.final_error_m < 0.001, "{label}");
    }
}

#[test]
fn in_scale_mode_the_arm_slows_past_a_near_sphere_keeps_the_margin_and_completes_later() {
    use common::moving::planned_q;
    use motomini_dik::arm::model::obstacle_clearance;
    use motomini_dik::arm::sphere::Sphere;
    use motomini_dik::dik::guard::Guard;
    use motomini_dik::dik::law::proximity::DEFAULT_THRESHOLD_M;

    // A still sphere above the reference's point at 4 s, lifted until the planned arm passes it
    // `target_m` above the margin at its nearest: inside the scaling's threshold, outside the
    // guard's slowing of an approach.
    let scene = paper_scene();
    let model =
        Guard::for_scene(&scene, motomini_dik::dik::guard::GuardConfig::for_scene(&scene)).unwrap().model().clone();
    let (through_m, _) = path_point(&whole_arm_path(), 4.0);
    let planned: Vec<_> = (0..=180).map(|i| planned_q(&whole_arm_path(), i as f64 * 0.05)).collect();
    let nearest_above_margin = |lift_m: f64| {
        let s = Sphere { center_m: through_m + Vector3::z() * lift_m, radius_m: RADIUS_M };
        planned.iter().map(|q| obstacle_clearance(&model, q, &[s], &[]).clearance_m).fold(f64::INFINITY, f64::min)
            - MARGIN_M
    };
    let target_m = 0.8 * DEFAULT_THRESHOLD_M;
    let (mut lo, mut hi) = (0.0, 0.3);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if nearest_above_margin(mid) < target_m {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    assert!((nearest_above_margin(hi) - target_m).abs() < 1e-3);
    let still = || {
        let motion =
            Motion::Line { through_m: through_m + Vector3::z() * hi, velocity_m_s: Vector3::zeros(), at_s: 0.0 };
        MovingSphere::new(RADIUS_M, motion, 0.0, 60.0)
    };
    let run = |avoidance| run_among(&scene, &whole_arm_path(), &mut [still()], (true, avoidance), DELAY_S, 40.0);
    let (halt, scale) = (run(Avoidance::Halt), run(Avoidance::scale()));
    print("still sphere, halt", &halt);
    print("still sphere, scale", &scale);
    for (label, o) in [("halt", &halt), ("scale", &scale)] {
        assert!(o.run.done, "{label}: {:?}", o.run.stopped);
        assert!(o.min_clearance_m >= MARGIN_M, "{label}: {:.3} mm", o.min_clearance_m * 1e3);
        assert!(o.run.final_error_m < 0.001, "{label}");
    }
    assert!(
        scale.run.slowed_cycles > halt.run.slowed_cycles,
        "{} vs {}",
        scale.run.slowed_cycles,
        halt.run.slowed_cycles
    );
    // The path waits for the slowed arm: the run (one session cycle per 25 ms) lasts longer.
    let (t_halt, t_scale) = (halt.run.cycle_times_s.len() as f64 * 0.025, scale.run.cycle_times_s.len() as f64 * 0.025);
    println!("run until DONE: halt {t_halt:.3} s, scale {t_scale:.3} s");
    assert!(t_scale > t_halt + 0.1, "scale mode did not slow the path: {t_scale:.3} s vs {t_halt:.3} s");
}
