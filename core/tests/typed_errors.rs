//! The core's refusals are typed values: each names the setting and the value refused, and its
//! message (what the nodes log and the rostests grep) is the one the variant's values give.

mod common;

use common::q_at;
use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::arm::link_volumes::ArmModelError;
use motomini_dik::arm::scene::Scene;
use motomini_dik::arm::singularity::{SingularityRule, SingularityRuleError};
use motomini_dik::arm::validity::{Validity, ValidityError};
use motomini_dik::dik::guard::{Guard, GuardConfig};
use motomini_dik::dik::law::latency::{EstimatorConfig, EstimatorConfigError};
use motomini_dik::dik::law::tracker::LatencyModeError;
use motomini_dik::dik::modes::stream::PointClockError;
use motomini_dik::dik::{
    CollisionHold, Gains, LatencyMode, SessionConfig, StreamingSession, Tracker, TrackerConfig, TrackerConfigError,
    TrackerError, TrackerFault,
};
use motomini_dik::kinematics::{tool_down_rotation, Chain, KinematicsError};
use motomini_dik::planner::approach::{ApproachMode, ApproachModeError};
use motomini_dik::reference::Reference;

fn paper_scene() -> Scene {
    Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap()
}

#[test]
fn a_latency_setting_that_is_no_mode_is_named() {
    assert_eq!(LatencyMode::parse(" auto ", 0.1), Ok(LatencyMode::Auto { prior_s: 0.1 }));
    assert_eq!(LatencyMode::parse("0.25", 0.1), Ok(LatencyMode::Fixed(0.25)));
    let e = LatencyMode::parse(" 1.5 ", 0.1).unwrap_err();
    assert_eq!(e, LatencyModeError { text: "1.5".into() });
    assert_eq!(e.to_string(), "`1.5`: expected `auto`, `off` or a delay in seconds in [0, 1]");
    assert_eq!(LatencyMode::parse("on", 0.1).unwrap_err().text, "on");
}

#[test]
fn an_approach_setting_that_is_no_mode_is_named() {
    assert_eq!(ApproachMode::parse("refuse"), Ok(ApproachMode::Refuse));
    let e = ApproachMode::parse("Plan").unwrap_err();
    assert_eq!(e, ApproachModeError { text: "Plan".into() });
    assert_eq!(e.to_string(), "`Plan`: expected `plan` or `refuse`");
}

#[test]
fn a_tracker_setting_refused_is_the_variant_of_its_part() {
    let d = TrackerConfig::default();
    assert_eq!(d.validate(), Ok(()));

    let bad_gain = TrackerConfig { gains: Gains { gain: 0.0, ..d.gains }, ..d.clone() };
    let e = bad_gain.validate().unwrap_err();
    assert!(matches!(e, TrackerConfigError::Gains(_)), "{e:?}");
    assert_eq!(e.to_string(), "gain 0 must be finite and > 0 (1/s)");

    let bad_rule = TrackerConfig { singularity: SingularityRule { halt: 0.03, ..d.singularity }, ..d.clone() };
    assert_eq!(
        bad_rule.validate(),
        Err(TrackerConfigError::Singularity(SingularityRuleError::Thresholds { halt: 0.03, warn: 0.02 }))
    );

    let estimator = EstimatorConfig { smoothing: 0.0, ..d.estimator };
    let e = TrackerConfig { estimator, ..d.clone() }.validate().unwrap_err();
    assert_eq!(e, TrackerConfigError::Estimator(EstimatorConfigError { settings: estimator }));
    assert_eq!(e.to_string(), format!("bad latency estimator settings {estimator:?}"));

    let e = TrackerConfig { latency: LatencyMode::Fixed(1.5), ..d.clone() }.validate().unwrap_err();
    assert_eq!(e, TrackerConfigError::Latency { prior_s: 1.5, max_s: 1.0 });
    assert_eq!(e.to_string(), "latency 1.5 s out of range [0, 1] s");

    let e = TrackerConfig { settle_s: -0.1, ..d.clone() }.validate().unwrap_err();
    assert_eq!(e, TrackerConfigError::NotPositive);
    assert_eq!(e.to_string(), "tolerances, caps and timeouts must be > 0 (settle time >= 0)");
}

#[test]
fn the_tracker_and_the_session_refuse_with_the_settings_error() {
    let chain = Chain::motomini().unwrap();
    let limiter = JointLimiter::with_defaults(&chain).unwrap();
    let path = motomini_dik::datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_path_modified.txt"));
    let reference = Reference::from_path(&path.unwrap(), 0.025).unwrap();
    let rd = *tool_down_rotation().matrix();
    let bad = TrackerConfig { goal_timeout_s: 0.0, ..TrackerConfig::default() };
    let e = Tracker::new(chain.clone(), reference.clone(), rd, limiter.clone(), bad).err().unwrap();
    assert_eq!(e, TrackerError::Config(TrackerConfigError::NotPositive));
    assert_eq!(e.to_string(), "bad configuration: tolerances, caps and timeouts must be > 0 (settle time >= 0)");

    let tracker = Tracker::new(chain, reference, rd, limiter, TrackerConfig::default()).unwrap();
    let config = SessionConfig { stream_lead_s: 0.5, ..SessionConfig::default() };
    let e = StreamingSession::new(tracker, config).err().unwrap();
    assert_eq!(e, PointClockError::Lead { lead_s: 0.5 });
    assert_eq!(e.setting(), "stream_lead_s");
    assert_eq!(e.to_string(), "stream_lead_s 0.5 must be >= 0 and below 0.5 s (the driver's queue)");
}

#[test]
fn a_scene_without_a_validity_test_says_why() {
    assert!(Validity::for_scene(&paper_scene()).is_ok());
    let mut scene = paper_scene();
    scene.frame = "nowhere".into();
    let e = Validity::for_scene(&scene).err().unwrap();
    assert!(
        matches!(e, ValidityError::Model(ArmModelError::Kinematics(KinematicsError::UnknownFrame { ref frame, .. })) if frame == "nowhere"),
        "{e:?}"
    );
    assert!(e.to_string().contains("frame `nowhere` is not a link of the URDF"), "{e}");
}

/// The tracker alone on an ideal plant (the arm at each command): the stop is the typed value.
fn run_ideal(
    tracker: &mut Tracker,
    q0: &motomini_dik::kinematics::JointVector,
    max_s: f64,
) -> Result<(), TrackerError> {
    const PERIOD_S: f64 = 0.025;
    tracker.on_measurement(0.0, q0);
    tracker.begin_at(0.0, q0)?;
    for k in 1..=(max_s / PERIOD_S) as usize {
        let t = k as f64 * PERIOD_S;
        let cycle = tracker.step(t, PERIOD_S)?;
        tracker.on_measurement(t, &cycle.q_rad);
    }
    Ok(())
}

#[test]
fn a_guard_hold_past_its_timeout_is_a_collision_hold_with_the_guards_verdict() {
    let scene = Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../test/data/guard_scene.yaml")).unwrap();
    let path =
        motomini_dik::datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../test/data/guard_into_obstacle.txt"))
            .unwrap();
    let chain = Chain::motomini().unwrap();
    let limiter = JointLimiter::with_defaults(&chain).unwrap();
    let config = TrackerConfig { latency: LatencyMode::Off, collision_halt_timeout_s: 1.0, ..TrackerConfig::default() };
    let reference = Reference::from_path(&path, 0.025).unwrap();
    let mut tracker = Tracker::new(chain, reference, *tool_down_rotation().matrix(), limiter, config).unwrap();
    tracker.set_guard(Guard::for_scene(&scene, GuardConfig::for_scene(&scene)).unwrap()).unwrap();
    let e = run_ideal(&mut tracker, &q_at(&path[0].position_m), 20.0).unwrap_err();
    let TrackerError::Collision(CollisionHold { held_s, timeout_s, step }) = &e else { panic!("{e:?}") };
    assert_eq!(*timeout_s, 1.0);
    assert!(*held_s > 1.0 && *held_s <= 1.0 + 0.025 + 1e-9, "held {held_s} s");
    assert!(step.action.is_halt(), "{step}");
    assert!(step.clearance_m >= scene.arm.min_clearance_m, "{step}");
    let text = e.to_string();
    assert!(text.starts_with("held 1.0 s by the clearance guard (~collision_halt_timeout_s 1 s): halted"), "{text}");
    assert!(text.ends_with(&step.to_string()), "{text}");
}

#[test]
fn a_start_outside_the_joint_limits_and_an_unreachable_goal_are_typed_faults() {
    let chain = Chain::motomini().unwrap();
    let limiter = JointLimiter::with_defaults(&chain).unwrap();
    let mut path =
        motomini_dik::datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_path_modified.txt"))
            .unwrap();
    let reference = Reference::from_path(&path, 0.025).unwrap();
    let rd = *tool_down_rotation().matrix();
    let config = TrackerConfig { latency: LatencyMode::Off, goal_timeout_s: 1.0, ..TrackerConfig::default() };

    let mut tracker = Tracker::new(chain.clone(), reference, rd, limiter.clone(), config.clone()).unwrap();
    let outside = motomini_dik::kinematics::JointVector::new(0.0, 0.0, 0.0, 0.0, 10.0, 0.0);
    let e = run_ideal(&mut tracker, &outside, 1.0).unwrap_err();
    assert_eq!(e, TrackerError::Fault(TrackerFault::OutsideLimits { q_rad: [0.0, 0.0, 0.0, 0.0, 10.0, 0.0] }));
    assert_eq!(e.to_string(), "the arm is outside its joint limits at [0.0, 0.0, 0.0, 0.0, 10.0, 0.0]");

    // The last point 2 m out: the arm stops at its reach and the goal times out.
    let q0 = q_at(&path[0].position_m);
    path.last_mut().unwrap().position_m.x += 2.0;
    let far = Reference::from_path(&path, 0.025).unwrap();
    let mut tracker = Tracker::new(chain, far, rd, limiter, config).unwrap();
    let e = run_ideal(&mut tracker, &q0, 120.0).unwrap_err();
    let TrackerError::Fault(TrackerFault::GoalNotReached { late_s, distance_m, tolerance_m, .. }) = e else {
        panic!("{e:?}")
    };
    assert!(late_s > 1.0 && late_s < 1.1, "{late_s}");
    assert!(distance_m > 1.0 && tolerance_m == 0.0002, "{distance_m}");
    assert!(e.to_string().starts_with(&format!("goal not reached {late_s:.1} s after the planned arrival: ")), "{e}");
}
