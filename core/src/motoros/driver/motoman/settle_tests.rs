//! The first point after `robot_enable` waits for a stable motion-ready ([`super::super::settle`]):
//! against a firmware whose INIT_ROS pulses OT#889 (a re-enable answers SUCCESS before it).

use super::*;
use crate::motoros::emulator::firmware::MotionOutcome;
use crate::motoros::wire::simple_message::not_ready;

/// A bench whose firmware's INIT_ROS pulses OT#889 20 ms after its start.
fn pulsing_bench() -> Bench {
    let chain = Chain::motomini().unwrap();
    let config = FirmwareConfig { init_ros_pulse_delay_s: Some(0.02), ..FirmwareConfig::motomini(&chain) };
    let fw = Arc::new(Mutex::new(Firmware::new(config, paper_start_q(), 0.0).unwrap()));
    let clock = Clock::manual(0.0);
    let (f, c) = (fw.clone(), clock.clone());
    let connector: Connector =
        Box::new(move |_| Ok(Box::new(SimMotionLink::new(f.clone(), c.clone())) as Box<dyn MotionLink>));
    let driver = Driver::new(DriverConfig::motomini(chain.limits().clone()), "in-process firmware", connector).unwrap();
    Bench { fw, clock, driver }
}

/// Enabled, disabled and enabled again: the second START_TRAJ_MODE answered before the pulse.
fn re_enabled() -> Bench {
    let b = pulsing_bench();
    assert!(b.driver.enable(b.now()).0);
    b.advance(0.5);
    assert!(b.driver.disable(b.now()).0);
    b.advance(0.5);
    assert!(b.driver.enable(b.now()).0);
    assert!(b.fw.lock().unwrap().motion_ready(), "SUCCESS before INIT_ROS' pulse");
    b
}

#[test]
fn a_path_sent_at_once_after_a_re_enable_waits_out_the_ot889_pulse_and_completes() {
    let b = re_enabled();
    let stops = b.fw.lock().unwrap().last_stop().count;
    b.advance(0.005);
    let q0 = b.q();
    let target = q0 + JointVector::new(0.0, 0.02, 0.0, 0.0, 0.0, 0.0);
    let point = |q: &JointVector, t: f64| TrajectoryPoint {
        positions: q.as_slice().to_vec(),
        velocities: vec![0.0; 6],
        time_from_start_s: t,
    };
    let path = Trajectory { joint_names: names(), points: vec![point(&q0, 0.0), point(&target, 0.5)] };
    assert!(b.driver.joint_path_command(b.now(), &path).is_accepted());
    let pumps = b.pump_all(3.0);
    assert_eq!(pumps.iter().filter(|p| **p == Pump::Sent).count(), 2, "{pumps:?}");
    assert!(refusals(&b.driver).is_empty(), "no refusal reaches the user");
    assert!(!b.driver.is_settling());
    b.advance(1.0);
    assert!((b.q() - target).amax() < 1e-4, "the path ran to its end (not emptied by the pulse)");
    assert_eq!(b.fw.lock().unwrap().last_stop().count, stops + 1, "the pulse's falling edge came first");
}

#[test]
fn without_the_wait_the_first_point_is_refused_5009_by_the_pulse() {
    let b = re_enabled();
    // What a point sent at once meets: the pulse 20 ms after the job's start.
    b.advance(0.03);
    let p0 = point_message(0, &JointPoint { q: b.q(), qd: JointVector::zeros(), time_from_start_s: 0.0 });
    let out = b.fw.lock().unwrap().motion_request(b.now(), &Message::request(Body::JointTrajPtFull(p0)));
    let MotionOutcome::Reply(Message { body: Body::MotionReply(r), .. }) = out else { panic!("{out:?}") };
    assert_eq!((r.result, r.subcode), (ResultCode::NOT_READY, not_ready::WAITING_ROS));
}

#[test]
fn a_false_motion_ready_check_after_enable_refuses_the_trajectory_by_name_and_nothing_moves() {
    let b = re_enabled();
    let q0 = b.q();
    assert!(b.stream(&q0, &JointVector::zeros(), 0.0).is_accepted());
    b.fw.lock().unwrap().set_estop(b.now(), true);
    let pumps = b.pump_all(1.0);
    assert_eq!(pumps.last(), Some(&Pump::Refused), "{pumps:?}");
    let r = refusals(&b.driver);
    assert_eq!(r.len(), 1, "{r:?}");
    assert_eq!(
        (r[0].request.as_str(), r[0].sequence, r[0].result, r[0].subcode),
        ("joint_command point", 0, ResultCode::FAILURE, 5003)
    );
    assert!(r[0].text.contains("CHECK_MOTION_READY after robot_enable answered"), "{}", r[0].text);
    assert!(!b.driver.is_streaming() && !b.driver.is_settling());
    b.advance(0.5);
    assert!((b.q() - q0).amax() < 1e-9, "nothing was sent");
}

#[test]
fn a_settle_timeout_not_longer_than_the_settle_is_refused_naming_both() {
    let chain = Chain::motomini().unwrap();
    let config = DriverConfig {
        enable_settle_s: 1.0,
        enable_settle_timeout_s: 1.0,
        ..DriverConfig::motomini(chain.limits().clone())
    };
    let e = config.validate().unwrap_err();
    assert_eq!(e.to_string(), "enable_settle_timeout_s = 1 s must be longer than enable_settle_s = 1 s");
    let config = DriverConfig { enable_settle_s: -1.0, ..DriverConfig::motomini(chain.limits().clone()) };
    assert!(config.validate().unwrap_err().to_string().contains("enable_settle_s"));
}

#[test]
fn a_disable_or_a_failed_enable_ends_the_wait_after_an_earlier_enable() {
    let b = pulsing_bench();
    assert!(b.driver.enable(b.now()).0);
    assert!(b.driver.is_settling());
    assert!(b.driver.disable(b.now()).0);
    assert!(!b.driver.is_settling(), "disabled: no enable to settle after");
    b.advance(0.5);
    assert!(b.driver.enable(b.now()).0);
    assert!(b.driver.is_settling());
    b.fw.lock().unwrap().set_estop(b.now(), true);
    b.advance(0.1);
    assert!(!b.driver.enable(b.now()).0, "refused under the E-stop");
    assert!(!b.driver.is_settling(), "a failed enable leaves nothing to settle after");
}
