//! config/smooth_trajectory_generation.yaml says what the node does when a parameter is not
//! set: every value it shares with the library must equal the library's one definition
//! (`TrackerConfig::default()`, `SessionConfig::default()`, the joint limiter's, the stream's,
//! the guard's and position mode's constants).
//! A default changed in one place and not the other fails here.

use motomini_dik::arm::limits::{
    DEFAULT_BRAKE_ACCEL_RAD_S2, DEFAULT_JOINT_LIMIT_MARGIN_RAD, DEFAULT_MAX_ACCEL_RAD_S2, DEFAULT_VELOCITY_FRACTION,
};
use motomini_dik::dik::guard::{
    DEFAULT_APPROACH_TIME_S, DEFAULT_CLOUD_MAX_VOLUMES, DEFAULT_CLOUD_MIN_POINTS, DEFAULT_CLOUD_SELF_PADDING_M,
    DEFAULT_CLOUD_VOXEL_M, DEFAULT_MAX_LIVE_SPHERES, DEFAULT_MAX_OBSTACLE_SPEED_M_S, DEFAULT_OBSTACLE_TIMEOUT_S,
    DEFAULT_SERVO_SETTLE_S, DEFAULT_SLOW_DISTANCE_M,
};
use motomini_dik::dik::modes::position_mode::{DEFAULT_POSITION_TIMEOUT_S, DEFAULT_POSITION_TOLERANCE_RAD};
use motomini_dik::dik::modes::session::SessionConfig;
use motomini_dik::dik::modes::stream::{DEFAULT_STREAM_LEAD_S, DEFAULT_STREAM_MAX_GAP_S};
use motomini_dik::dik::{LatencyMode, Preset, TrackerConfig};

fn yaml() -> serde_yaml::Mapping {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/smooth_trajectory_generation.yaml"))
            .unwrap();
    serde_yaml::from_str(&text).unwrap()
}

fn number(y: &serde_yaml::Mapping, key: &str) -> f64 {
    y.get(key)
        .and_then(|v| v.as_f64())
        .unwrap_or_else(|| panic!("config/smooth_trajectory_generation.yaml: `{key}` missing or not a number"))
}

#[test]
fn the_trajectory_nodes_yaml_equals_the_library_defaults() {
    let y = yaml();
    let d = TrackerConfig::default();
    let session = SessionConfig::default();
    let preset = y.get("preset").and_then(|v| v.as_str()).unwrap();
    assert_eq!(Preset::from_name(preset).unwrap().gains(), d.gains, "preset");
    assert_eq!(y.get("feedforward").and_then(|v| v.as_bool()), Some(d.gains.feedforward));
    let prior = match d.latency {
        LatencyMode::Auto { prior_s } => {
            assert_eq!(y.get("latency_compensation").and_then(|v| v.as_str()), Some("auto"));
            prior_s
        }
        other => panic!("the default latency mode is {other:?}"),
    };
    let pairs = [
        ("dls_refinement", d.dls_refinement as f64),
        ("max_correction_speed_m_s", d.max_correction.0),
        ("max_correction_rate_rad_s", d.max_correction.1),
        ("singularity_warn", d.singularity.warn),
        ("singularity_halt", d.singularity.halt),
        ("singularity_max_extra_damping", d.singularity.max_extra_damping),
        ("latency_prior_s", prior),
        ("latency_max_s", d.estimator.max_delay_s),
        ("latency_window_s", d.estimator.window_s),
        ("start_tolerance_m", d.start_tolerance.0),
        ("start_tolerance_rad", d.start_tolerance.1),
        ("goal_tolerance_m", d.goal_tolerance.0),
        ("goal_tolerance_rad", d.goal_tolerance.1),
        ("settle_time_s", d.settle_s),
        ("goal_timeout_s", d.goal_timeout_s),
        ("max_deviation_rad", d.max_deviation_rad),
        ("collision_halt_timeout_s", d.collision_halt_timeout_s),
        ("velocity_limit_fraction", DEFAULT_VELOCITY_FRACTION),
        ("joint_limit_margin_rad", DEFAULT_JOINT_LIMIT_MARGIN_RAD),
        ("brake_accel_rad_s2", DEFAULT_BRAKE_ACCEL_RAD_S2),
        ("max_accel_rad_s2", DEFAULT_MAX_ACCEL_RAD_S2),
        ("stream_lead_s", DEFAULT_STREAM_LEAD_S),
        ("stream_max_gap_s", DEFAULT_STREAM_MAX_GAP_S),
        ("collision_slow_distance_m", DEFAULT_SLOW_DISTANCE_M),
        ("collision_approach_time_s", DEFAULT_APPROACH_TIME_S),
        ("max_live_spheres", DEFAULT_MAX_LIVE_SPHERES as f64),
        ("max_obstacle_speed_m_s", DEFAULT_MAX_OBSTACLE_SPEED_M_S),
        ("obstacle_timeout_s", DEFAULT_OBSTACLE_TIMEOUT_S),
        ("servo_settle_s", DEFAULT_SERVO_SETTLE_S),
        ("cloud_voxel_m", DEFAULT_CLOUD_VOXEL_M),
        ("cloud_max_volumes", DEFAULT_CLOUD_MAX_VOLUMES as f64),
        ("cloud_min_points", DEFAULT_CLOUD_MIN_POINTS as f64),
        ("cloud_self_padding_m", DEFAULT_CLOUD_SELF_PADDING_M),
        ("period", session.period_s),
        ("stale_state_timeout_s", session.stale_state_s),
        ("arrival_tolerance_m", session.arrival_tolerance_m),
        ("position_mode_tolerance_rad", DEFAULT_POSITION_TOLERANCE_RAD),
        ("position_mode_timeout_s", DEFAULT_POSITION_TIMEOUT_S),
    ];
    assert_eq!(y.get("exit_when_done").and_then(|v| v.as_bool()), Some(session.exit_when_done), "exit_when_done");
    assert_eq!(y.get("on_fault").and_then(|v| v.as_str()), Some("exit"), "on_fault");
    assert_eq!(y.get("avoidance").and_then(|v| v.as_str()), Some("halt"), "avoidance");
    assert_eq!(d.avoidance, motomini_dik::dik::law::tracker::Avoidance::Halt);
    assert_eq!(session.on_fault, motomini_dik::dik::OnFault::Exit);
    assert_eq!((session.stream_lead_s, session.stream_max_gap_s), (DEFAULT_STREAM_LEAD_S, DEFAULT_STREAM_MAX_GAP_S));
    for (key, library) in pairs {
        assert_eq!(
            number(&y, key),
            library,
            "config/smooth_trajectory_generation.yaml `{key}` vs the library's default"
        );
    }
}
