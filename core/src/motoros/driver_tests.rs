//! The PC-side driver against the emulated firmware, in simulated time (manual clock, no
//! threads, no sockets: [`SimMotionLink`] still goes through the encoded frames).

use std::sync::{Arc, Mutex};

use super::*;
use crate::kinematics::Chain;
use crate::motoros::firmware::{Firmware, FirmwareConfig};
use crate::motoros::sim_link::{Clock, SimMotionLink};
use crate::motoros::trajectory::TrajectoryPoint;
use crate::robot::{paper_start_q, MOTOMINI_JOINT_NAMES};

struct Bench {
    fw: Arc<Mutex<Firmware>>,
    clock: Clock,
    driver: Driver,
}

fn bench() -> Bench {
    let chain = Chain::motomini().unwrap();
    let fw = Arc::new(Mutex::new(Firmware::new(FirmwareConfig::motomini(&chain), paper_start_q(), 0.0).unwrap()));
    let clock = Clock::manual(0.0);
    let (f, c) = (fw.clone(), clock.clone());
    let connector: Connector =
        Box::new(move || Ok(Box::new(SimMotionLink::new(f.clone(), c.clone())) as Box<dyn MotionLink>));
    let driver = Driver::new(DriverConfig::motomini(chain.limits().clone()), "in-process firmware", connector).unwrap();
    Bench { fw, clock, driver }
}

impl Bench {
    fn now(&self) -> f64 {
        self.clock.now_s()
    }
    fn advance(&self, dt_s: f64) {
        self.clock.advance_to(self.now() + dt_s);
        let now = self.now();
        let q = {
            let mut fw = self.fw.lock().unwrap();
            fw.state(now).map(|(fb, _)| JointVector::from_fn(|j, _| f64::from(fb.positions[j])))
        };
        if let Some(q) = q {
            self.driver.on_feedback(now, q);
        }
    }
    /// Pumps until nothing is left to send (BUSY answered by advancing time), at most `max_s`.
    fn pump_all(&self, max_s: f64) -> Vec<Pump> {
        let end = self.now() + max_s;
        let mut seen = Vec::new();
        while self.now() < end {
            let p = self.driver.pump(self.now());
            seen.push(p.clone());
            match p {
                Pump::Sent => {}
                Pump::Refused => break,
                Pump::Idle if !self.driver.is_streaming() => break,
                _ => self.advance(0.005),
            }
        }
        seen
    }
    fn q(&self) -> JointVector {
        self.fw.lock().unwrap().plant().q()
    }
    fn stream(&self, q: &JointVector, qd: &JointVector, t_s: f64) -> Outcome {
        self.driver.joint_command(self.now(), &one(q, qd, t_s))
    }
}

fn names() -> Vec<String> {
    MOTOMINI_JOINT_NAMES.iter().map(|s| s.to_string()).collect()
}

fn one(q: &JointVector, qd: &JointVector, t_s: f64) -> Trajectory {
    Trajectory {
        joint_names: names(),
        points: vec![TrajectoryPoint {
            positions: q.as_slice().to_vec(),
            velocities: qd.as_slice().to_vec(),
            time_from_start_s: t_s,
        }],
    }
}

fn refusals(d: &Driver) -> Vec<Refusal> {
    d.take_events()
        .into_iter()
        .filter_map(|e| match e {
            DriverEvent::Refused(r) => Some(r),
            _ => None,
        })
        .collect()
}

#[test]
fn enable_then_a_streamed_move_reaches_its_last_point() {
    let b = bench();
    assert_eq!(b.driver.enable(b.now()), (true, "Motoman robot was successfully enabled.".to_string()));
    let q0 = b.q();
    let zero = JointVector::zeros();
    assert!(b.stream(&q0, &zero, 0.0).is_accepted());
    let target = q0 + JointVector::new(0.1, 0.0, 0.0, 0.0, 0.0, 0.0);
    // 20 points over 1 s, a smooth ramp, ending at rest.
    for k in 1..=20 {
        let s = k as f64 / 20.0;
        let blend = 3.0 * s * s - 2.0 * s * s * s;
        let speed = 6.0 * s * (1.0 - s) * 0.1;
        let q = q0 + (target - q0) * blend;
        let qd = JointVector::new(speed, 0.0, 0.0, 0.0, 0.0, 0.0);
        assert!(b.stream(&q, &qd, s).is_accepted(), "point {k}");
    }
    let pumps = b.pump_all(3.0);
    assert_eq!(pumps.iter().filter(|p| **p == Pump::Sent).count(), 21, "start point + 20: {pumps:?}");
    assert!(refusals(&b.driver).is_empty());
    b.advance(2.0);
    assert!((b.q() - target).amax() < 1e-4, "at {:?}", b.q().as_slice());
}

#[test]
fn a_start_point_off_the_commanded_position_is_refused_with_3011_by_name() {
    let b = bench();
    assert!(b.driver.enable(b.now()).0);
    let off = b.q() + JointVector::repeat(1e-3);
    assert!(b.stream(&off, &JointVector::zeros(), 0.0).is_accepted(), "the PC side cannot know the commanded position");
    assert_eq!(b.pump_all(1.0).last(), Some(&Pump::Refused));
    let r = refusals(&b.driver);
    assert_eq!(r.len(), 1, "{r:?}");
    assert_eq!((r[0].sequence, r[0].result, r[0].subcode), (0, ResultCode::INVALID, 3011));
    assert!(
        r[0].text.contains("3011 DATA_START_POS: Trajectory start position doesn't match current robot position"),
        "{}",
        r[0].text
    );
    assert!(!b.driver.is_streaming());
    // Back to IDLE: the next point must again be a zero-velocity start point.
    let moving = JointVector::repeat(0.1);
    let o = b.stream(&b.q(), &moving, 0.1);
    assert_eq!(o, Outcome::Rejected("Starting joint point must contain zero velocity".into()));
}

#[test]
fn enable_names_the_not_ready_subcode() {
    let b = bench();
    b.fw.lock().unwrap().set_remote(0.0, false);
    let (ok, message) = b.driver.enable(b.now());
    assert!(!ok);
    assert!(message.contains("5005 NOT_REMOTE"), "{message}");
    b.fw.lock().unwrap().set_remote(0.0, true);
    b.fw.lock().unwrap().set_estop(0.0, true);
    let (ok, message) = b.driver.enable(b.now());
    assert!(!ok && message.contains("5003 ESTOP"), "{message}");
}

#[test]
fn points_before_robot_enable_are_refused_not_ready() {
    let b = bench();
    assert!(b.stream(&b.q(), &JointVector::zeros(), 0.0).is_accepted());
    assert_eq!(b.pump_all(1.0).last(), Some(&Pump::Refused));
    let r = refusals(&b.driver);
    assert_eq!(r[0].result, ResultCode::NOT_READY, "{r:?}");
}

#[test]
fn busy_is_resent_until_the_firmware_takes_the_point() {
    let b = bench();
    assert!(b.driver.enable(b.now()).0);
    let q0 = b.q();
    assert!(b.stream(&q0, &JointVector::zeros(), 0.0).is_accepted());
    // 2 s of motion in 20 points of 0.1 s, all queued at once: more than the 0.8 s queue.
    for k in 1..=20 {
        let q = q0 + JointVector::new(0.005 * k as f64, 0.0, 0.0, 0.0, 0.0, 0.0);
        let v = if k == 20 { 0.0 } else { 0.05 };
        assert!(b.stream(&q, &JointVector::new(v, 0.0, 0.0, 0.0, 0.0, 0.0), 0.1 * k as f64).is_accepted());
    }
    let pumps = b.pump_all(5.0);
    assert!(pumps.contains(&Pump::Busy), "{pumps:?}");
    assert_eq!(pumps.iter().filter(|p| **p == Pump::Sent).count(), 21);
    assert!(refusals(&b.driver).is_empty());
}

#[test]
fn the_21st_queued_point_stops_streaming_and_the_arm() {
    let b = bench();
    assert!(b.driver.enable(b.now()).0);
    let q0 = b.q();
    assert!(b.stream(&q0, &JointVector::zeros(), 0.0).is_accepted());
    for k in 1..=20 {
        assert!(b.stream(&q0, &JointVector::zeros(), 0.1 * k as f64).is_accepted());
    }
    let o = b.stream(&q0, &JointVector::zeros(), 2.1);
    assert!(matches!(&o, Outcome::Stopped(m) if m.contains("max allowed elements")), "{o:?}");
    assert!(!b.driver.is_streaming());
}

#[test]
fn three_seconds_without_a_point_return_to_idle() {
    let b = bench();
    assert!(b.driver.enable(b.now()).0);
    assert!(b.stream(&b.q(), &JointVector::zeros(), 0.0).is_accepted());
    b.pump_all(0.1);
    b.advance(3.1);
    assert_eq!(b.driver.pump(b.now()), Pump::Idle);
    assert_eq!(b.driver.stream_state(), StreamState::Idle);
    assert!(b
        .driver
        .take_events()
        .iter()
        .any(|e| matches!(e, DriverEvent::StreamEnded(m) if m.contains("back to IDLE"))));
}

#[test]
fn time_must_increase_and_limits_are_kept() {
    let b = bench();
    assert!(b.driver.enable(b.now()).0);
    let q0 = b.q();
    assert!(b.stream(&q0, &JointVector::zeros(), 0.0).is_accepted());
    assert!(b.stream(&q0, &JointVector::zeros(), 0.5).is_accepted());
    assert!(matches!(b.stream(&q0, &JointVector::zeros(), 0.5), Outcome::Stopped(_)));
    // A point outside the joint limits is never sent.
    let mut wild = q0;
    wild[1] = 3.0;
    assert!(
        matches!(b.stream(&wild, &JointVector::zeros(), 0.0), Outcome::Rejected(m) if m.contains("outside its limits"))
    );
}

#[test]
fn joint_path_command_is_validated_then_sent_point_by_point() {
    let b = bench();
    let q0 = b.q();
    let path = |q1: JointVector| Trajectory {
        joint_names: names(),
        points: vec![
            TrajectoryPoint { positions: q0.as_slice().to_vec(), velocities: vec![0.0; 6], time_from_start_s: 0.0 },
            TrajectoryPoint { positions: q1.as_slice().to_vec(), velocities: vec![0.0; 6], time_from_start_s: 1.0 },
        ],
    };
    let target = q0 + JointVector::new(0.0, 0.05, 0.0, 0.0, 0.0, 0.0);
    assert!(
        matches!(b.driver.joint_path_command(b.now(), &path(target)), Outcome::Rejected(m) if m.contains("no joint feedback"))
    );
    b.advance(0.025);
    // Not enabled: CHECK_MOTION_READY is false.
    assert!(
        matches!(b.driver.joint_path_command(b.now(), &path(target)), Outcome::Rejected(m) if m.contains("robot_enable"))
    );
    assert!(b.driver.enable(b.now()).0);
    b.advance(0.025);
    assert!(b.driver.joint_path_command(b.now(), &path(target)).is_accepted());
    assert_eq!(b.pump_all(2.0).iter().filter(|p| **p == Pump::Sent).count(), 2);
    b.advance(2.0);
    assert!((b.q() - target).amax() < 1e-4);
    // Not starting at the current position.
    b.advance(0.025);
    let o = b.driver.joint_path_command(b.now(), &path(target + JointVector::repeat(0.01)));
    assert!(matches!(&o, Outcome::Rejected(m) if m.contains("start")), "{o:?}");
}

#[test]
fn stop_motion_ends_the_stream_and_nothing_more_is_sent() {
    let b = bench();
    assert!(b.driver.enable(b.now()).0);
    let q0 = b.q();
    assert!(b.stream(&q0, &JointVector::zeros(), 0.0).is_accepted());
    for k in 1..=5 {
        let q = q0 + JointVector::new(0.01 * k as f64, 0.0, 0.0, 0.0, 0.0, 0.0);
        assert!(b.stream(&q, &JointVector::new(0.1, 0.0, 0.0, 0.0, 0.0, 0.0), 0.1 * k as f64).is_accepted());
    }
    assert_eq!(b.driver.pump(b.now()), Pump::Sent);
    assert!(b.driver.stop_motion(b.now()).is_accepted());
    assert_eq!(b.driver.pump(b.now()), Pump::Idle);
    assert!(!b.driver.is_streaming());
    b.advance(1.0);
    assert!((b.q() - q0).amax() < 1e-9, "nothing moved");
}

#[test]
fn a_controller_that_cannot_be_reached_is_named_and_nothing_is_queued() {
    let connector: Connector =
        Box::new(|| Err(LinkError::Connect { peer: "10.0.0.9:50240".into(), why: "Connection refused".into() }));
    let chain = Chain::motomini().unwrap();
    let d = Driver::new(DriverConfig::motomini(chain.limits().clone()), "10.0.0.9:50240", connector).unwrap();
    let (ok, message) = d.enable(0.0);
    assert!(!ok && message.contains("10.0.0.9:50240") && message.contains("Connection refused"), "{message}");
    assert_eq!(d.pump(0.01), Pump::Disconnected, "back-off: no new attempt yet");
    let o = d.joint_command(0.02, &one(&paper_start_q(), &JointVector::zeros(), 0.0));
    assert!(matches!(&o, Outcome::Rejected(m) if m.contains("10.0.0.9:50240")), "{o:?}");
    assert!(d.take_events().iter().any(|e| matches!(e, DriverEvent::LinkDown(m) if m.contains("10.0.0.9:50240"))));
}

#[test]
fn a_lost_link_ends_the_stream_and_reconnects() {
    let b = bench();
    assert!(b.driver.enable(b.now()).0);
    assert!(b.stream(&b.q(), &JointVector::zeros(), 0.0).is_accepted());
    // The firmware closes the motion connection: DISCONNECT-like loss, seen at the next exchange.
    b.driver.link_failed(b.now(), &LinkError::Closed { peer: "in-process firmware".into() });
    assert!(!b.driver.is_streaming(), "a stream never survives its link");
    assert!(b.driver.take_events().iter().any(|e| matches!(e, DriverEvent::StreamEnded(_))));
    b.advance(0.3);
    assert!(b.driver.ensure_connected(b.now()), "reconnected after the back-off");
}

/// The default `~initial_positions` (library constant and config/mock_driver.yaml) put tool0 at
/// the paper's start (0.207, 0.1, 0.015) m in `base`, tool pointing straight down, in limits.
#[test]
fn paper_start_pose_is_the_default_initial_position() {
    use crate::kinematics::{orientation_error, tool_down_rotation};
    let chain = Chain::motomini().unwrap();
    let yaml: serde_yaml::Value = serde_yaml::from_str(include_str!("../../../config/mock_driver.yaml")).unwrap();
    let from_yaml: Vec<f64> = serde_yaml::from_value(yaml["initial_positions"].clone()).unwrap();
    assert_eq!(from_yaml.as_slice(), &crate::robot::PAPER_START_Q_RAD[..], "yaml and library default differ");
    let q = paper_start_q();
    assert!(chain.within_limits(&q));
    let pose = chain.forward(&q);
    let p = pose.translation.vector;
    assert!((p - nalgebra::Vector3::new(0.207, 0.1, 0.015)).norm() < 1e-9, "tool0 at {p:?}");
    assert!(orientation_error(&tool_down_rotation(), &pose.rotation).norm() < 1e-9);
}

/// config/mock_driver.yaml documents the built-in defaults of the mock (driver + firmware):
/// they must agree.
#[test]
fn mock_config_file_holds_the_built_in_defaults() {
    let y: serde_yaml::Value = serde_yaml::from_str(include_str!("../../../config/mock_driver.yaml")).unwrap();
    let f = |k: &str| y[k].as_f64().unwrap_or_else(|| panic!("{k} missing or not a number"));
    let chain = Chain::motomini().unwrap();
    let fw = FirmwareConfig::motomini(&chain);
    let d = DriverConfig::mock(chain.limits().clone());
    assert_eq!(f("state_period"), crate::motoros::sim_link::STATE_PERIOD_S);
    assert_eq!(f("interpolation_period_s"), fw.plant.interpolation_period_s);
    assert_eq!(f("transport_latency_s"), fw.plant.transport_latency_s);
    assert_eq!(f("servo_time_constant_s"), fw.plant.servo_time_constant_s);
    assert_eq!(f("position_noise_rad"), fw.plant.position_noise_rad);
    assert_eq!(f("velocity_noise_rad_s"), fw.plant.velocity_noise_rad_s);
    assert_eq!(f("firmware_queue_size") as usize, fw.queue_increments);
    assert_eq!(f("path_start_overhead_s"), d.path_start_delay_s);
    assert_eq!(f("stream_queue_size") as usize, d.stream_queue_size);
    assert_eq!(f("stream_timeout_s"), d.stream_timeout_s);
    assert_eq!(f("path_start_tolerance_rad"), d.path_start_tolerance_rad);
    assert_eq!(f("max_state_age_s"), d.max_state_age_s);
    assert_eq!(y["auto_mode"].as_bool(), Some(true));
    let tol: Vec<f64> = serde_yaml::from_value(y["stream_start_tolerance_rad"].clone()).unwrap();
    for j in 0..6 {
        let rel = (tol[j] - fw.start_tolerance_rad[j]).abs() / fw.start_tolerance_rad[j];
        assert!(rel < 1e-4, "stream_start_tolerance_rad[{j}]: file {} vs {}", tol[j], fw.start_tolerance_rad[j]);
    }
}

/// An encoder offset makes the PC-side start point (from feedback) miss the commanded position:
/// the firmware answers 3011 and the driver names it.
#[test]
fn a_feedback_offset_above_30_pulses_gives_3011() {
    let b = bench();
    assert!(b.driver.enable(b.now()).0);
    b.fw.lock().unwrap().set_feedback_offset(JointVector::new(1e-3, 0.0, 0.0, 0.0, 0.0, 0.0)).unwrap();
    b.advance(0.025);
    let seen = b.fw.lock().unwrap().state(b.now()).map(|(fb, _)| f64::from(fb.positions[0])).unwrap();
    assert!((seen - (b.q()[0] + 1e-3)).abs() < 1e-6);
    let start = JointVector::from_fn(|j, _| if j == 0 { seen } else { b.q()[j] });
    assert!(b.stream(&start, &JointVector::zeros(), 0.0).is_accepted());
    b.pump_all(0.5);
    let r = refusals(&b.driver);
    assert_eq!(r.first().map(|r| r.subcode), Some(3011), "{r:?}");
    assert!(b.fw.lock().unwrap().set_feedback_offset(JointVector::repeat(f64::NAN)).is_err());
}

/// A point without velocities is sent without the velocity bit (as motoman_driver does) and
/// MotoROS refuses it with 3015, a refusal by name, not a PC-side rejection.
#[test]
fn a_point_without_velocities_is_refused_3015_by_the_controller() {
    let b = bench();
    assert!(b.driver.enable(b.now()).0);
    let t = Trajectory {
        joint_names: names(),
        points: vec![TrajectoryPoint {
            positions: b.q().as_slice().to_vec(),
            velocities: vec![],
            time_from_start_s: 0.0,
        }],
    };
    assert!(b.driver.joint_command(b.now(), &t).is_accepted());
    b.pump_all(0.5);
    let r = refusals(&b.driver);
    assert_eq!(r.first().map(|r| (r.result, r.subcode)), Some((ResultCode::INVALID, 3015)), "{r:?}");
    let p = point_message(
        0,
        &JointPoint { q: JointVector::zeros(), qd: JointVector::repeat(f64::NAN), time_from_start_s: 0.0 },
    );
    assert_eq!(p.valid_fields, valid_fields::TIME | valid_fields::POSITION);
}

/// An idle link the controller closed is noticed without a request, and made again.
#[test]
fn an_idle_link_closed_by_the_controller_is_noticed_and_remade() {
    let b = bench();
    assert!(b.driver.enable(b.now()).0);
    // The controller closes the connection behind the driver's back (DISCONNECT closes
    // without a reply, §3.1): nothing is being sent.
    if let Some(l) = b.driver.link.lock().unwrap().as_mut() {
        let _ = l.exchange(&Message::request(Body::MotionCtrl(MotionCtrl::new(Command::DISCONNECT))));
    }
    b.advance(0.2);
    assert_eq!(b.driver.pump(b.now()), Pump::Disconnected);
    assert!(b.driver.take_events().iter().any(|e| matches!(e, DriverEvent::LinkDown(_))));
    b.advance(0.3);
    assert!(b.driver.ensure_connected(b.now()));
}
