//! Closed-loop simulation of the tracking loop against a delayed plant (no ROS): the accuracy
//! goals of issue 5 on a paper-like path, and what the latency compensation buys.

mod common;

use common::*;
use motomini_dik::dik::{LatencyMode, TrackerConfig};
use motomini_dik::kinematics::JointVector;

#[test]
fn tracks_the_path_with_a_200ms_delay_from_the_path_start() {
    // 150 ms plant delay + 50 ms stream lead = 200 ms command-to-motion.
    let r = simulate(auto_config(), q_at_path_start(), 0.15, 0.0, 40.0);
    println!(
        "max {:.3} mm, final {:.4} mm, arrival {:?} s, latency {:?}",
        r.max_error_during_motion_m * 1e3,
        r.final_error_m * 1e3,
        r.arrival_delay_s,
        r.latency_estimate_s
    );
    assert!(r.done, "the run ends by itself");
    assert!(r.max_error_during_motion_m < 0.005, "max error {} m", r.max_error_during_motion_m);
    assert!(r.final_error_m < 0.0005, "final error {} m", r.final_error_m);
    let arrival = r.arrival_delay_s.expect("arrives");
    assert!(arrival.abs() < 0.5, "arrival {arrival} s from the planned time");
    let est = r.latency_estimate_s.expect("an estimate");
    assert!((est - 0.2).abs() < 0.015, "estimate {est} s for 0.2 s");
    assert!(r.max_velocity_ratio <= 0.9 + 1e-9);
}

#[test]
fn approaches_a_far_start_then_tracks() {
    let r = simulate(auto_config(), JointVector::zeros(), 0.2, 2e-5, 60.0);
    println!(
        "max {:.3} mm, final {:.4} mm, arrival {:?} s, latency {:?}",
        r.max_error_during_motion_m * 1e3,
        r.final_error_m * 1e3,
        r.arrival_delay_s,
        r.latency_estimate_s
    );
    assert!(r.done);
    assert!(r.max_error_during_motion_m < 0.005);
    assert!(r.final_error_m < 0.0005);
    assert!(r.arrival_delay_s.unwrap().abs() < 0.5);
    assert!((r.latency_estimate_s.unwrap() - 0.25).abs() < 0.015);
}

#[test]
fn without_compensation_the_arm_lags_the_plan() {
    let on = simulate(auto_config(), q_at_path_start(), 0.15, 0.0, 40.0);
    let off = simulate(
        TrackerConfig { latency: LatencyMode::Off, ..TrackerConfig::default() },
        q_at_path_start(),
        0.15,
        0.0,
        40.0,
    );
    println!("on {:.3} mm, off {:.3} mm", on.max_error_during_motion_m * 1e3, off.max_error_during_motion_m * 1e3);
    assert!(off.max_error_during_motion_m > 2.0 * on.max_error_during_motion_m);
}

#[test]
fn the_papers_law_without_feedforward_lags_more() {
    let mut cfg = auto_config();
    cfg.gains.feedforward = false;
    let paper = simulate(cfg, q_at_path_start(), 0.15, 0.0, 40.0);
    let ours = simulate(auto_config(), q_at_path_start(), 0.15, 0.0, 40.0);
    println!(
        "eq. 23 as printed {:.3} mm, with feedforward {:.3} mm",
        paper.max_error_during_motion_m * 1e3,
        ours.max_error_during_motion_m * 1e3
    );
    assert!(paper.max_error_during_motion_m > 2.0 * ours.max_error_during_motion_m);
}

/// The planner's modified-APF path on the paper scene, against the simple delayed plant at the
/// mock's defaults (0.18 s transport latency, 20 ms servo lag) plus the 50 ms stream lead.
#[test]
fn tracks_the_papers_modified_path_on_the_delayed_plant() {
    let path = paper_path();
    let r = simulate_path(&path, auto_config(), q_at(&path[0].position_m), 0.18, 0.02, 0.0, 60.0);
    println!(
        "paper path: max {:.3} mm, final {:.4} mm, arrival {:?} s, latency {:?}",
        r.max_error_during_motion_m * 1e3,
        r.final_error_m * 1e3,
        r.arrival_delay_s,
        r.latency_estimate_s
    );
    assert!(r.done);
    // Issue 5's goals are 5 mm, 0.5 mm and 0.5 s; the simulation must do clearly better.
    assert!(r.max_error_during_motion_m < 0.001, "max error {} m", r.max_error_during_motion_m);
    assert!(r.final_error_m < 0.0002, "final error {} m", r.final_error_m);
    assert!(r.arrival_delay_s.unwrap().abs() < 0.05, "arrival {:?}", r.arrival_delay_s);
    // The estimate lands between the pure delay (0.23 s) and delay + servo lag (0.25 s).
    let est = r.latency_estimate_s.unwrap();
    assert!((0.225..0.255).contains(&est), "estimate {est}");
}

/// Issue 11's goal on the paper path with the default configuration, on the mock's own plant
/// and firmware timing (`SimPlant::Mock`: Hermite interpolation of the streamed points at 4 ms,
/// the first segment starting at its arrival plus the transport latency, 20 ms servo lag,
/// joint states on their own 40 Hz clock, loop jitter): max position error in motion below
/// 1 mm at 0.18 s and 0.2 s transport latency, whatever the phase of the joint states against
/// the loop, and also over the whole run as the rostest peer measures it (past the plan's end
/// too); final error < 0.05 mm, arrival within 0.05 s of the plan, no joint above 0.9 of its
/// speed limit, the delay estimate the mock's whole command-to-motion delay (transport + the
/// 75 ms first segment (stream lead + one period) + ~18 ms of servo lag).
///
/// Before issue 11's fixes this plant gave 0.93 mm (0.18 s) in motion, and 1.0-1.5 mm over
/// the run, as the ROS mock did: the arm fell behind near the wrist singularity at 7.2 s (the
/// damping's bias with 2 refinement steps, σ_min 0.011-0.05), the first joint state that showed
/// motion was labelled reference time 0 although the arm had moved up to 1.3 mm, and with loop
/// jitter the last command before the goal carried the last segment's velocity past the goal
/// (1.4 mm at 8.84 s).
#[test]
fn the_papers_path_stays_within_a_millimetre_on_the_mocks_plant() {
    let path = paper_path();
    let q0 = q_at(&path[0].position_m);
    for transport_s in [0.18, 0.2] {
        for state_phase_s in [0.0, 0.005, 0.0125, 0.02] {
            let plant = match SimPlant::mock(transport_s) {
                SimPlant::Mock { servo_lag_s, loop_jitter_s, noise_rad, .. } => SimPlant::Mock {
                    transport_latency_s: transport_s,
                    servo_lag_s,
                    state_phase_s,
                    loop_jitter_s,
                    noise_rad,
                },
                other => other,
            };
            let r = simulate_on(&path, auto_config(), q0, plant, 60.0, None);
            let est = r.latency_estimate_s.expect("an estimate");
            println!(
                "mock plant, transport {transport_s} s, joint states at +{state_phase_s} s: max in motion {:.3} mm at {:.3} s, whole run {:.3} mm, final {:.4} mm, arrival {:+.4} s, estimate {est:.4} s",
                r.max_error_during_motion_m * 1e3,
                r.max_error_at_s,
                r.max_error_whole_run_m * 1e3,
                r.final_error_m * 1e3,
                r.arrival_delay_s.unwrap_or(f64::NAN)
            );
            assert!(r.done, "the run ends by itself");
            assert!(r.max_error_during_motion_m < 0.001, "max error in motion {} m", r.max_error_during_motion_m);
            assert!(r.max_error_whole_run_m < 0.001, "max error over the run {} m", r.max_error_whole_run_m);
            assert!(r.final_error_m < 0.00005, "final error {} m", r.final_error_m);
            let arrival = r.arrival_delay_s.expect("arrives");
            assert!(arrival.abs() < 0.05, "arrival {arrival} s from the plan");
            assert!((transport_s + 0.075..transport_s + 0.075 + 0.025).contains(&est), "estimate {est} s");
            assert!(r.max_velocity_ratio <= 0.9 + 1e-9);
        }
    }
}

/// A driver that stops executing the stream mid-path (the arm halts, commands continue): the
/// watchdog faults within half a second instead of streaming into the void.
#[test]
fn a_driver_that_stops_executing_is_detected() {
    use motomini_dik::arm::limits::JointLimiter;
    use motomini_dik::dik::modes::stream::PointClock;
    use motomini_dik::dik::{Tracker, TrackerError, TrackerFault};
    use motomini_dik::kinematics::{tool_down_rotation, Chain};
    use motomini_dik::reference::Reference;
    use motomini_dik::sim::DelayedPlant;
    let chain = Chain::motomini().unwrap();
    let path = paper_path();
    let reference = Reference::from_path(&path, 0.025).unwrap();
    let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
    let mut tracker = Tracker::new(chain, reference, *tool_down_rotation().matrix(), limiter, auto_config()).unwrap();
    let mut plant = DelayedPlant::new(q_at(&path[0].position_m), 0.2);
    let mut clock = PointClock::new(0.05, 0.5).unwrap();
    tracker.on_measurement(0.0, &plant.measure());
    plant.command(0.0, clock.start(0.0), &tracker.begin(0.0).unwrap());
    let stop_at = 3.0;
    for k in 1..400 {
        let t = k as f64 * 0.025;
        plant.advance(t);
        tracker.on_measurement(t, &plant.measure());
        let (tfs, dt) = clock.next(t).unwrap();
        match tracker.step(t, dt) {
            Ok(c) => {
                if t < stop_at {
                    plant.command(t, tfs, &c.q_rad);
                }
            }
            Err(TrackerError::Fault(m @ TrackerFault::NotFollowing { cycles, limit_rad, .. })) => {
                assert!(t > stop_at && t < stop_at + 1.0, "fault at {t} s: {m}");
                assert_eq!((cycles, limit_rad), (auto_config().deviation_cycles, auto_config().max_deviation_rad));
                assert!(m.to_string().starts_with("the arm does not follow the commands"), "{m}");
                return;
            }
            Err(e) => panic!("{e}"),
        }
    }
    panic!("no fault");
}

/// A driver that never executes anything (the start point lost, say): the watchdog faults
/// although no delay estimate can ever form.
#[test]
fn an_arm_that_never_responds_is_detected() {
    use motomini_dik::arm::limits::JointLimiter;
    use motomini_dik::dik::modes::stream::PointClock;
    use motomini_dik::dik::{Tracker, TrackerError, TrackerFault};
    use motomini_dik::kinematics::{tool_down_rotation, Chain};
    use motomini_dik::reference::Reference;
    let chain = Chain::motomini().unwrap();
    let path = paper_path();
    let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
    let mut tracker = Tracker::new(
        chain,
        Reference::from_path(&path, 0.025).unwrap(),
        *tool_down_rotation().matrix(),
        limiter,
        auto_config(),
    )
    .unwrap();
    let q0 = q_at(&path[0].position_m);
    let mut clock = PointClock::new(0.05, 0.5).unwrap();
    tracker.on_measurement(0.0, &q0);
    tracker.begin(0.0).unwrap();
    clock.start(0.0);
    for k in 1..400 {
        let t = k as f64 * 0.025;
        tracker.on_measurement(t, &q0);
        let (_, dt) = clock.next(t).unwrap();
        match tracker.step(t, dt) {
            Ok(_) => {}
            Err(TrackerError::Fault(m @ TrackerFault::NotFollowing { deviation_rad, limit_rad, .. })) => {
                assert!(t < 3.0, "fault only at {t} s");
                assert!(deviation_rad > limit_rad, "{m}");
                assert!(m.to_string().contains("does not follow"), "{m}");
                return;
            }
            Err(e) => panic!("{e}"),
        }
    }
    panic!("no fault");
}
