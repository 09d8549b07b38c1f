//! The PC-side driver against the emulated firmware, in simulated time (manual clock, no
//! threads, no sockets: [`SimMotionLink`] still goes through the encoded frames).

use std::sync::{Arc, Mutex};

use super::*;
use crate::kinematics::Chain;
use crate::motoros::driver::link::hex_words;
use crate::motoros::driver::trajectory::{Trajectory, TrajectoryPoint};
use crate::motoros::driver::NotPositive;
use crate::motoros::emulator::firmware::{Firmware, FirmwareConfig};
use crate::motoros::emulator::sim_link::{Clock, SimMotionLink};
use crate::motoros::wire::simple_message::{describe_result, valid_fields, MotionReply, ResultCode};
use crate::robot::{paper_start_q, MOTOMINI_JOINT_NAMES};

struct Bench {
    fw: Arc<Mutex<Firmware>>,
    clock: Clock,
    driver: Driver,
}

fn bench() -> Bench {
    bench_with(SimMotionLink::new)
}

/// A bench whose connector makes its links with `link` ([`SimMotionLink::new`] takes the
/// connection over; [`SimMotionLink::offered`] applies MotoROS' accept rule).
fn bench_with(link: fn(Arc<Mutex<Firmware>>, Clock) -> SimMotionLink) -> Bench {
    let chain = Chain::motomini().unwrap();
    let fw = Arc::new(Mutex::new(Firmware::new(FirmwareConfig::motomini(&chain), paper_start_q(), 0.0).unwrap()));
    let clock = Clock::manual(0.0);
    let (f, c) = (fw.clone(), clock.clone());
    let connector: Connector = Box::new(move |_| Ok(Box::new(link(f.clone(), c.clone())) as Box<dyn MotionLink>));
    let driver = Driver::new(DriverConfig::motomini(chain.limits().clone()), "in-process firmware", connector).unwrap();
    Bench { fw, clock, driver }
}

/// A bench with the driver enabled and streaming: its first point, at the arm, accepted.
fn streaming_bench() -> (Bench, JointVector) {
    let b = bench();
    assert!(b.driver.enable(b.now()).0);
    let q0 = b.q();
    assert!(b.stream(&q0, &JointVector::zeros(), 0.0).is_accepted());
    (b, q0)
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
    /// Pumps, advancing time, while the first point waits for a stable motion-ready after
    /// `robot_enable` (at most its timeout); the pumps' outcomes.
    fn settle(&self) -> Vec<Pump> {
        let end = self.now() + self.driver.config().enable_settle_timeout_s + 0.1;
        let mut seen = Vec::new();
        while self.driver.is_settling() && self.driver.is_streaming() && self.now() < end {
            let p = self.driver.pump(self.now());
            seen.push(p.clone());
            if p != Pump::Idle {
                break;
            }
            self.advance(0.005);
        }
        seen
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
    let (b, q0) = streaming_bench();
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
    let (b, q0) = streaming_bench();
    for k in 1..=20 {
        assert!(b.stream(&q0, &JointVector::zeros(), 0.1 * k as f64).is_accepted());
    }
    let o = b.stream(&q0, &JointVector::zeros(), 2.1);
    assert!(matches!(&o, Outcome::Stopped(m) if m.contains("max allowed elements")), "{o:?}");
    assert!(!b.driver.is_streaming());
}

#[test]
fn a_point_the_controller_would_play_too_fast_stops_the_stream_before_it_is_sent() {
    let (b, q0) = streaming_bench();
    let zero = JointVector::zeros();
    let step = JointVector::new(0.0, 0.0, 0.002, 0.0, 0.0, 0.0);
    // 2 mrad in 4 ms at rest at both ends: the cubic peaks at 0.75 rad/s, well within joint 3's.
    assert!(b.stream(&(q0 + step), &zero, 0.004).is_accepted());
    // 50 mrad more in the next 4 ms: 18.75 rad/s at the cubic's peak, above joint 3's maximum.
    let o = b.stream(&(q0 + step * 26.0), &zero, 0.008);
    let Outcome::Stopped(m) = &o else { panic!("{o:?}") };
    assert!(m.starts_with("point 2 joint 3: the motion from point 1 (time_from_start 0.004 s -> 0.008 s"), "{m}");
    assert!(m.contains("peaks at 18.75000 rad/s, above the controller's maximum"), "{m}");
    assert!(!b.driver.is_streaming());
    // A velocity above the maximum is named as such (a new stream).
    let q = b.q();
    assert!(b.stream(&q, &zero, 0.0).is_accepted());
    let fast = JointVector::new(0.0, 0.0, 0.0, 0.0, 0.0, 99.0);
    let o = b.stream(&q, &fast, 0.1);
    assert!(matches!(&o, Outcome::Stopped(m) if m.starts_with("point 1 joint 6: velocity 99.00000 rad/s")), "{o:?}");
    // Nothing but the accepted points reached the controller: the arm never went past 2 mrad.
    b.pump_all(1.0);
    b.advance(0.5);
    assert!((b.q() - q0).amax() < 0.0021, "{}", b.q() - q0);
    assert!(b.fw.lock().unwrap().inc_move_error().is_none());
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
    let (b, q0) = streaming_bench();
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
    let (b, q0) = streaming_bench();
    for k in 1..=5 {
        let q = q0 + JointVector::new(0.01 * k as f64, 0.0, 0.0, 0.0, 0.0, 0.0);
        assert!(b.stream(&q, &JointVector::new(0.1, 0.0, 0.0, 0.0, 0.0, 0.0), 0.1 * k as f64).is_accepted());
    }
    b.settle();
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
        Box::new(|_| Err(LinkError::Connect { peer: "10.0.0.9:50240".into(), why: "Connection refused".into() }));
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
fn select_tool_goes_out_on_the_motion_link_and_names_the_controllers_refusal() {
    let b = bench();
    let (ok, text) = b.driver.select_tool(b.now(), 0, 7);
    assert!(ok, "{text}");
    assert_eq!(text, "select_tool (group 0, tool 7): the controller selected tool 7");
    assert_eq!(b.fw.lock().unwrap().selected_tool(0), Some(7));
    let (ok, text) = b.driver.select_tool(b.now(), 1, 3);
    assert!(!ok);
    assert!(text.starts_with("select_tool (group 1, tool 3): MOTOMAN_SELECT_TOOL answered INVALID"), "{text}");
    assert!(text.contains("3004 GROUPNO"), "{text}");
    let (ok, text) = b.driver.select_tool(b.now(), 0, 64);
    assert!(!ok);
    assert!(text.contains("tool 64") && text.contains("3017 DATA_TOOLNO"), "{text}");
    // uint32 values past i32::MAX reach MotoROS as negative ints: refused, no panic.
    let (ok, text) = b.driver.select_tool(b.now(), u32::MAX, u32::MAX);
    assert!(!ok && text.contains("group 4294967295") && text.contains("3004"), "{text}");
    assert_eq!(b.fw.lock().unwrap().selected_tool(0), Some(7), "refusals change nothing");
    assert!(b.driver.is_connected(), "a refusal is an answer, not a link fault");
}

#[test]
fn paper_start_pose_is_the_default_initial_position() {
    use crate::kinematics::{orientation_error, tool_down_rotation};
    let chain = Chain::motomini().unwrap();
    let yaml: serde_yaml::Value = serde_yaml::from_str(include_str!("../../../../../config/mock_driver.yaml")).unwrap();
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
    let y: serde_yaml::Value = serde_yaml::from_str(include_str!("../../../../../config/mock_driver.yaml")).unwrap();
    let f = |k: &str| y[k].as_f64().unwrap_or_else(|| panic!("{k} missing or not a number"));
    let chain = Chain::motomini().unwrap();
    let fw = FirmwareConfig::motomini(&chain);
    let d = DriverConfig::mock(chain.limits().clone());
    assert_eq!(f("state_period"), crate::motoros::emulator::sim_link::STATE_PERIOD_S);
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

// ----- the link's rules against a hostile controller -----------------------------------------

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use crate::motoros::wire::simple_message::{ReplyCode, RobotStatus};

/// What a scripted controller does with one request.
#[derive(Clone, Debug, PartialEq)]
enum Fault {
    /// A MOTION_REPLY whose header has comm_type 3 and reply_code 0: bytes simple_message does
    /// not decode (the TCP link reports them as a protocol error, with the bytes).
    BadHeader,
    /// A MOTION_REPLY sent as a topic (comm_type 1, reply_code 0): it decodes, but is no reply.
    TopicReply,
    /// A ROBOT_STATUS instead of a reply.
    WrongType,
    /// Nothing within the request's bound.
    NoReply,
    /// The controller closes the connection.
    Close,
    /// The firmware's reply with this result instead.
    Result(ResultCode),
    /// Real time spent before the firmware answers (a slow START_TRAJ_MODE).
    Delay(Duration),
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum When {
    Point,
    Command(Command),
}

/// What every connection carried, and the faults still to play.
#[derive(Default)]
struct Script {
    /// (connection number from 1, request name, reply bound s).
    log: Vec<(usize, String, f64)>,
    /// (when, fault, how many more times).
    faults: VecDeque<(When, Fault, usize)>,
    connections: usize,
}

fn request_name(m: &Message) -> String {
    match &m.body {
        Body::MotionCtrl(c) => c.command.name().unwrap_or("?").to_string(),
        Body::JointTrajPtFull(p) => format!("POINT {}", p.sequence),
        other => format!("type {}", other.msg_type()),
    }
}

/// The firmware's motion port with a script in front of it.
struct HostileLink {
    inner: SimMotionLink,
    script: Arc<Mutex<Script>>,
    connection: usize,
}

impl MotionLink for HostileLink {
    fn exchange(&mut self, request: &Message) -> Result<Message, LinkError> {
        self.exchange_within(request, Duration::from_secs(1))
    }
    fn exchange_within(&mut self, request: &Message, timeout: Duration) -> Result<Message, LinkError> {
        let fault = {
            let mut sc = self.script.lock().unwrap();
            sc.log.push((self.connection, request_name(request), timeout.as_secs_f64()));
            let matches = |w: &When| match (w, &request.body) {
                (When::Point, Body::JointTrajPtFull(_)) => true,
                (When::Command(c), Body::MotionCtrl(m)) => m.command == *c,
                _ => false,
            };
            let hit = sc.faults.iter().position(|(w, _, n)| *n > 0 && matches(w));
            hit.map(|k| {
                sc.faults[k].2 -= 1;
                sc.faults[k].1.clone()
            })
        };
        let peer = self.peer();
        match fault {
            None => self.inner.exchange(request),
            Some(Fault::Delay(d)) => {
                std::thread::sleep(d.min(timeout));
                if d > timeout {
                    return Err(LinkError::Timeout { peer, after_s: timeout.as_secs_f64() });
                }
                self.inner.exchange(request)
            }
            Some(Fault::Result(r)) => {
                let reply = self.inner.exchange(request)?;
                match reply.body {
                    Body::MotionReply(mut m) => {
                        m.result = r;
                        Ok(Message::reply(Body::MotionReply(m), ReplyCode::Success))
                    }
                    _ => Ok(reply),
                }
            }
            Some(Fault::BadHeader) => {
                let mut frame = Message::reply(
                    Body::MotionReply(MotionReply::new(0, 0, 14, ResultCode::SUCCESS, 0)),
                    ReplyCode::Success,
                )
                .encode();
                frame[12..16].copy_from_slice(&0i32.to_le_bytes());
                let e = Message::decode(&frame).unwrap_err();
                Err(LinkError::Protocol { peer, why: format!("{e}; bytes: {}", hex_words(&frame)) })
            }
            Some(Fault::TopicReply) => {
                Ok(Message::topic(Body::MotionReply(MotionReply::new(0, 0, 14, ResultCode::SUCCESS, 0))))
            }
            Some(Fault::WrongType) => Ok(Message::topic(Body::RobotStatus(RobotStatus {
                drives_powered: 1,
                e_stopped: 0,
                error_code: 0,
                in_error: 0,
                in_motion: 0,
                mode: 2,
                motion_possible: 1,
            }))),
            Some(Fault::NoReply) => Err(LinkError::Timeout { peer, after_s: timeout.as_secs_f64() }),
            Some(Fault::Close) => Err(LinkError::Closed { peer }),
        }
    }
    fn peer(&self) -> String {
        "127.0.0.9:50240".into()
    }
}

fn hostile_bench() -> (Bench, Arc<Mutex<Script>>) {
    hostile_bench_with(|c| c)
}

fn hostile_bench_with(cfg: impl FnOnce(DriverConfig) -> DriverConfig) -> (Bench, Arc<Mutex<Script>>) {
    let chain = Chain::motomini().unwrap();
    let fw = Arc::new(Mutex::new(Firmware::new(FirmwareConfig::motomini(&chain), paper_start_q(), 0.0).unwrap()));
    let clock = Clock::manual(0.0);
    let script = Arc::new(Mutex::new(Script::default()));
    let (f, c, sc) = (fw.clone(), clock.clone(), script.clone());
    let connector: Connector = Box::new(move |_| {
        let connection = {
            let mut s = sc.lock().unwrap();
            s.connections += 1;
            s.connections
        };
        Ok(Box::new(HostileLink { inner: SimMotionLink::new(f.clone(), c.clone()), script: sc.clone(), connection })
            as Box<dyn MotionLink>)
    });
    let config = cfg(DriverConfig::motomini(chain.limits().clone()));
    let driver = Driver::new(config, "127.0.0.9:50240", connector).unwrap();
    (Bench { fw, clock, driver }, script)
}

fn fault(script: &Arc<Mutex<Script>>, when: When, f: Fault, times: usize) {
    script.lock().unwrap().faults.push_back((when, f, times));
}

/// The requests of connection `n`, in order.
fn requests_of(script: &Arc<Mutex<Script>>, n: usize) -> Vec<String> {
    script.lock().unwrap().log.iter().filter(|(c, _, _)| *c == n).map(|(_, r, _)| r.clone()).collect()
}

/// A slow move of joint 1 streamed: start point, then `n` points of 0.1 s.
fn stream_move(b: &Bench, n: usize) -> JointVector {
    let q0 = b.q();
    assert!(b.stream(&q0, &JointVector::zeros(), 0.0).is_accepted());
    for k in 1..=n {
        let q = q0 + JointVector::new(0.002 * k as f64, 0.0, 0.0, 0.0, 0.0, 0.0);
        let v = if k == n { 0.0 } else { 0.02 };
        assert!(b.stream(&q, &JointVector::new(v, 0.0, 0.0, 0.0, 0.0, 0.0), 0.1 * k as f64).is_accepted());
    }
    q0
}

#[test]
fn stop_motion_is_the_first_message_on_every_connection_and_answered_before_any_point() {
    let (b, script) = hostile_bench();
    assert!(b.driver.enable(b.now()).0);
    stream_move(&b, 10);
    b.settle();
    for _ in 0..3 {
        assert_eq!(b.driver.pump(b.now()), Pump::Sent);
    }
    fault(&script, When::Point, Fault::Close, 1);
    assert_eq!(b.driver.pump(b.now()), Pump::Disconnected);
    assert!(!b.driver.is_streaming(), "the stream ends with its link");
    // The connection stood less than 2 s: the next attempt waits the back-off.
    b.advance(0.3);
    assert!(b.driver.ensure_connected(b.now()));
    let first = requests_of(&script, 1);
    assert_eq!(first[..2], ["STOP_MOTION".to_string(), "START_TRAJ_MODE".to_string()], "{first:?}");
    assert_eq!(requests_of(&script, 2), vec!["STOP_MOTION".to_string()]);
    let events = b.driver.take_events();
    assert!(
        events.iter().any(|e| matches!(e, DriverEvent::LinkUp(m) if m.contains("STOP_MOTION confirmed"))),
        "{events:?}"
    );
}

/// MotoROS holds its motion slot 50 ms after a close (MotionServer.c ~415) and meanwhile closes
/// a new connection at once while its queue holds data (~103-110): the driver's reconnect 31 ms
/// after a loss mid-stream is retried 60 ms later and succeeds, with no fault and no back-off.
#[test]
fn a_reconnect_inside_the_controllers_slot_hold_is_retried_and_succeeds_without_a_fault() {
    let b = bench_with(SimMotionLink::offered);
    assert!(b.driver.enable(b.now()).0);
    stream_move(&b, 10);
    b.settle();
    for _ in 0..5 {
        assert_eq!(b.driver.pump(b.now()), Pump::Sent);
    }
    assert!(b.fw.lock().unwrap().queue_has_data());
    b.driver.link_failed(b.now(), &LinkError::Closed { peer: "in-process firmware".into() });
    let _ = b.driver.take_events();
    // The reconnect 31 ms later: the slot is still held and the queue holds data.
    b.advance(0.031);
    assert!(!b.driver.ensure_connected(b.now()), "closed at once inside the hold");
    let events = b.driver.take_events();
    assert!(events.iter().any(|e| matches!(e, DriverEvent::Note(m) if m.contains("motion slot"))), "{events:?}");
    assert!(
        !events.iter().any(|e| matches!(e, DriverEvent::LinkDown(_) | DriverEvent::Interrupted { .. })),
        "a normal retry, no fault: {events:?}"
    );
    assert_eq!(b.driver.state().backoff.failures(), 0, "no back-off counted");
    b.advance(0.05);
    assert!(!b.driver.ensure_connected(b.now()), "the retry waits 60 ms");
    // The retry, past the hold: accepted, STOP_MOTION first empties the kept queue.
    b.advance(0.02);
    assert!(b.driver.ensure_connected(b.now()), "the retry succeeds");
    let events = b.driver.take_events();
    assert!(
        events.iter().any(|e| matches!(e, DriverEvent::LinkUp(m) if m.contains("STOP_MOTION confirmed"))),
        "{events:?}"
    );
    assert!(!events.iter().any(|e| matches!(e, DriverEvent::LinkDown(_))), "{events:?}");
    assert!(!b.fw.lock().unwrap().queue_has_data(), "STOP_MOTION first emptied the kept queue");
}

#[test]
fn a_connection_whose_stop_motion_fails_is_not_used_for_points() {
    let (b, script) = hostile_bench();
    fault(&script, When::Command(Command::STOP_MOTION), Fault::Result(ResultCode::FAILURE), 1);
    assert!(!b.driver.ensure_connected(b.now()));
    assert!(!b.driver.is_connected());
    let down: Vec<String> = b
        .driver
        .take_events()
        .into_iter()
        .filter_map(|e| if let DriverEvent::LinkDown(m) = e { Some(m) } else { None })
        .collect();
    assert!(
        down.iter().any(|m| m.contains("STOP_MOTION answered FAILURE") && m.contains("not used for points")),
        "{down:?}"
    );
    assert_eq!(requests_of(&script, 1), vec!["STOP_MOTION".to_string()], "nothing else on that connection");
    // The next connection (after the back-off) confirms STOP_MOTION and is used.
    b.advance(0.3);
    assert!(b.driver.ensure_connected(b.now()));
    assert!(b.driver.enable(b.now()).0);
    assert_eq!(requests_of(&script, 2), vec!["STOP_MOTION".to_string(), "START_TRAJ_MODE".to_string()]);
}

#[test]
fn disable_and_shutdown_send_stop_motion_then_stop_traj_mode_only() {
    let (b, script) = hostile_bench();
    assert!(b.driver.enable(b.now()).0);
    assert_eq!(b.driver.disable(b.now()), (true, "Motoman robot was successfully disabled.".to_string()));
    assert_eq!(requests_of(&script, 1), ["STOP_MOTION", "START_TRAJ_MODE", "STOP_MOTION", "STOP_TRAJ_MODE"]);
    assert!(b.fw.lock().unwrap().servo_on(), "robot_disable leaves the servos on, as motoman_driver");
    assert!(b.driver.enable(b.now()).0);
    let (ok, text) = b.driver.shutdown(b.now());
    assert!(ok, "{text}");
    assert_eq!(requests_of(&script, 1)[4..], ["START_TRAJ_MODE", "STOP_MOTION", "STOP_TRAJ_MODE"]);
    // Servo off only when asked for by its own parameter.
    let (b, script) = hostile_bench_with(|c| DriverConfig { disable_servos_off: true, ..c });
    assert!(b.driver.disable(b.now()).0);
    assert_eq!(requests_of(&script, 1), ["STOP_MOTION", "STOP_MOTION", "STOP_TRAJ_MODE", "STOP_SERVOS"]);
}

/// Every bad reply to a streamed point: a link fault named with address, port, bytes and what
/// was expected; the stream ends (Interrupted, for the tracking node), the connection is
/// closed and the next one starts with STOP_MOTION; nothing more of the stream is sent.
#[test]
fn every_bad_reply_to_a_point_is_a_named_link_fault_that_ends_the_stream() {
    let cases = [
        (
            Fault::BadHeader,
            vec![
                "invalid header for type 2002 MOTOMAN_MOTION_REPLY: comm_type 3, reply_code 0",
                "bytes: 48000000 d2070000 03000000 00000000",
            ],
        ),
        (
            Fault::TopicReply,
            vec![
                "type 2002 MOTOMAN_MOTION_REPLY with comm_type 1 and reply_code 0",
                "bytes: 48000000 d2070000 01000000 00000000",
            ],
        ),
        (Fault::WrongType, vec!["type 13 ROBOT_STATUS", "bytes: 28000000 0d000000"]),
        (Fault::NoReply, vec!["no reply from 127.0.0.9:50240 within 0.5 s"]),
        (Fault::Close, vec!["127.0.0.9:50240 closed"]),
    ];
    for (f, wanted) in cases {
        let (b, script) = hostile_bench();
        assert!(b.driver.enable(b.now()).0);
        stream_move(&b, 10);
        b.settle();
        for _ in 0..4 {
            assert_eq!(b.driver.pump(b.now()), Pump::Sent);
        }
        fault(&script, When::Point, f.clone(), 1);
        assert_eq!(b.driver.pump(b.now()), Pump::Disconnected, "{f:?}");
        let events = b.driver.take_events();
        let down = events
            .iter()
            .find_map(|e| if let DriverEvent::LinkDown(m) = e { Some(m.clone()) } else { None })
            .unwrap_or_else(|| panic!("{f:?}: no LinkDown in {events:?}"));
        assert!(down.contains("link fault: JOINT_TRAJ_PT_FULL sequence 4 (joint_command point)"), "{down}");
        assert!(
            down.contains(
                "expected a MOTOMAN_MOTION_REPLY (2002, comm_type 3 SERVICE_REPLY, reply_code 1 SUCCESS) within 0.5 s"
            ),
            "{down}"
        );
        for w in &wanted {
            assert!(down.contains(w), "{f:?}: `{w}` missing in: {down}");
        }
        assert!(
            events.iter().any(|e| matches!(e, DriverEvent::Interrupted { request, sequence: 4, .. } if request == "joint_command point")),
            "{f:?}: {events:?}"
        );
        assert!(!b.driver.is_streaming());
        // The old stream's next point is refused by the driver: not ACCEPTED, never sent.
        let o = b.stream(
            &(b.q() + JointVector::new(0.01, 0.0, 0.0, 0.0, 0.0, 0.0)),
            &JointVector::new(0.02, 0.0, 0.0, 0.0, 0.0, 0.0),
            0.5,
        );
        assert!(!o.is_accepted(), "{f:?}: {o:?}");
        b.advance(0.3);
        assert_eq!(b.driver.pump(b.now()), Pump::Idle);
        assert_eq!(requests_of(&script, 2), vec!["STOP_MOTION".to_string()], "{f:?}: the fresh connection");
        // The reply bound each point was sent with: the first point's covers MotoROS' wake-up
        // from energy saving (16 s), every later one 0.5 s.
        let bounds: Vec<f64> =
            script.lock().unwrap().log.iter().filter(|(_, r, _)| r.starts_with("POINT")).map(|x| x.2).collect();
        assert_eq!(bounds.first(), Some(&FIRST_POINT_REPLY_TIMEOUT_S), "{bounds:?}");
        assert!(bounds.iter().skip(1).all(|t| *t == 0.5), "{bounds:?}");
    }
}

#[test]
fn a_bad_reply_to_check_motion_ready_refuses_the_path() {
    let (b, script) = hostile_bench();
    assert!(b.driver.enable(b.now()).0);
    b.advance(0.025);
    let q0 = b.q();
    let path = Trajectory {
        joint_names: names(),
        points: vec![
            TrajectoryPoint { positions: q0.as_slice().to_vec(), velocities: vec![0.0; 6], time_from_start_s: 0.0 },
            TrajectoryPoint {
                positions: (q0 + JointVector::repeat(0.01)).as_slice().to_vec(),
                velocities: vec![0.0; 6],
                time_from_start_s: 1.0,
            },
        ],
    };
    fault(&script, When::Command(Command::CHECK_MOTION_READY), Fault::BadHeader, 1);
    let o = b.driver.joint_path_command(b.now(), &path);
    assert!(
        matches!(&o, Outcome::Rejected(m) if m.contains("link fault: CHECK_MOTION_READY") && m.contains("bytes:")),
        "{o:?}"
    );
    assert!(!b.driver.is_streaming());
}

#[test]
fn a_controller_that_accepts_and_closes_is_retried_about_once_per_4_s_and_logged_rarely() {
    let (b, script) = hostile_bench();
    fault(&script, When::Command(Command::STOP_MOTION), Fault::Close, usize::MAX);
    let mut downs = 0;
    while b.now() < 45.0 {
        let _ = b.driver.pump(b.now());
        downs += b.driver.take_events().iter().filter(|e| matches!(e, DriverEvent::LinkDown(_))).count();
        b.clock.advance_to(b.now() + 0.005);
    }
    let attempts = script.lock().unwrap().connections;
    assert!((10..=16).contains(&attempts), "{attempts} connections in 45 s");
    assert!(downs <= 6, "{downs} LinkDown lines in 45 s");
}

#[test]
fn the_enable_reply_bound_covers_the_controllers_worst_case() {
    let (b, script) = hostile_bench();
    assert!(b.driver.enable(b.now()).0);
    let log = script.lock().unwrap().log.clone();
    let enable = log.iter().find(|(_, r, _)| r == "START_TRAJ_MODE").unwrap();
    assert!(enable.2 >= 20.0, "START_TRAJ_MODE awaited {} s", enable.2);
    let chain = Chain::motomini().unwrap();
    let short = DriverConfig { enable_timeout_s: 12.0, ..DriverConfig::motomini(chain.limits().clone()) };
    let e = short.validate().unwrap_err();
    assert_eq!(e, DriverConfigError::EnableTooShort { enable_timeout_s: 12.0 });
    assert!(e.to_string().contains("enable_timeout_s = 12 s must be at least 20 s"), "{e}");
    // No reply at all: named, and the connection is not used again.
    fault(&script, When::Command(Command::START_TRAJ_MODE), Fault::NoReply, 1);
    let (ok, text) = b.driver.enable(b.now());
    assert!(!ok && text.contains("START_TRAJ_MODE: no reply from 127.0.0.9:50240 within 25 s"), "{text}");
}

#[test]
fn not_ready_5008_points_at_the_init_ros_job_on_the_pendant() {
    let text = describe_result(ResultCode::NOT_READY, 5008);
    assert!(text.contains("INIT_ROS") && text.contains("pendant"), "{text}");
    assert!(!text.contains("robot_enable starts it"), "{text}");
}

#[test]
fn status_values_outside_the_enum_end_the_stream_naming_field_and_value() {
    let (b, script) = hostile_bench();
    assert!(b.driver.enable(b.now()).0);
    stream_move(&b, 10);
    b.settle();
    assert_eq!(b.driver.pump(b.now()), Pump::Sent);
    let ok = RobotStatus {
        drives_powered: 1,
        e_stopped: 0,
        error_code: 0,
        in_error: 0,
        in_motion: 1,
        mode: 2,
        motion_possible: 1,
    };
    b.driver.on_status(b.now(), "127.0.0.9:50241", &ok);
    assert!(b.driver.is_streaming());
    for _ in 0..50 {
        b.driver.on_status(b.now(), "127.0.0.9:50241", &RobotStatus { e_stopped: 7, ..ok });
    }
    assert!(!b.driver.is_streaming());
    let events = b.driver.take_events();
    let invalid: Vec<&String> =
        events.iter().filter_map(|e| if let DriverEvent::StatusInvalid(m) = e { Some(m) } else { None }).collect();
    assert_eq!(invalid.len(), 1, "rate-limited: {invalid:?}");
    assert!(invalid[0].contains("ROBOT_STATUS from 127.0.0.9:50241: e_stopped = 7, expected 0 or 1"), "{}", invalid[0]);
    assert!(events
        .iter()
        .any(|e| matches!(e, DriverEvent::Interrupted { text, .. } if text.contains("e_stopped = 7"))));
    assert_eq!(requests_of(&script, 1).last().map(String::as_str), Some("STOP_MOTION"));
    // UNKNOWN where a value is needed is as unsafe.
    b.driver.on_status(b.now(), "127.0.0.9:50241", &RobotStatus { in_error: -1, ..ok });
    assert!(b
        .driver
        .take_events()
        .iter()
        .any(|e| matches!(e, DriverEvent::StatusInvalid(m) if m.contains("in_error = -1 (UNKNOWN)"))));
}

#[test]
fn a_lost_state_link_while_the_arm_moves_interrupts_and_stops() {
    let (b, script) = hostile_bench();
    assert!(b.driver.enable(b.now()).0);
    let moving = RobotStatus {
        drives_powered: 1,
        e_stopped: 0,
        error_code: 0,
        in_error: 0,
        in_motion: 1,
        mode: 2,
        motion_possible: 1,
    };
    b.driver.on_status(b.now(), "127.0.0.9:50241", &moving);
    // No stream of ours runs (a path fully sent, the controller still executing it).
    b.driver.on_state_lost(b.now(), "no state from 127.0.0.9:50241 within 0.5 s");
    let events = b.driver.take_events();
    assert!(
        events
            .iter()
            .any(|e| matches!(e, DriverEvent::Interrupted { text, .. } if text.contains("state connection lost"))),
        "{events:?}"
    );
    assert_eq!(requests_of(&script, 1).last().map(String::as_str), Some("STOP_MOTION"));
}

/// A link whose START_TRAJ_MODE takes real seconds: stop_motion answers within 1 s all the
/// same, and its STOP_MOTION goes out before anything else once the link is free.
#[test]
fn stop_motion_answers_within_a_second_while_the_link_is_busy() {
    let (b, script) = hostile_bench();
    assert!(b.driver.ensure_connected(b.now()));
    fault(&script, When::Command(Command::START_TRAJ_MODE), Fault::Delay(Duration::from_secs(3)), 1);
    let b = Arc::new(b);
    let b2 = b.clone();
    let enable = std::thread::spawn(move || b2.driver.enable(b2.now()));
    std::thread::sleep(Duration::from_millis(200));
    let t0 = Instant::now();
    let o = b.driver.stop_motion(b.now());
    let took = t0.elapsed();
    assert!(took < Duration::from_secs(1), "stop_motion took {took:?}");
    assert!(matches!(&o, Outcome::Rejected(m) if m.contains("busy with START_TRAJ_MODE")), "{o:?}");
    assert!(enable.join().unwrap().0);
    // The simulated clock follows the real seconds START_TRAJ_MODE took.
    b.advance(3.0);
    assert!(b.stream(&b.q(), &JointVector::zeros(), 0.0).is_accepted());
    b.settle();
    assert_eq!(b.driver.pump(b.now()), Pump::Sent);
    let requests = requests_of(&script, 1);
    let (checks, others): (Vec<_>, Vec<_>) = requests.iter().partition(|r| r.as_str() == "CHECK_MOTION_READY");
    assert!(checks.len() >= 5, "the first point waited for a stable motion-ready: {requests:?}");
    assert_eq!(others, ["STOP_MOTION", "START_TRAJ_MODE", "STOP_MOTION", "POINT 0"]);
}

/// STOP_MOTION gets no reply: stop_motion still answers within 1 s (a fresh connection tried
/// with what time is left).
#[test]
fn stop_motion_answers_within_a_second_when_the_controller_does_not_reply() {
    let (b, script) = hostile_bench();
    assert!(b.driver.enable(b.now()).0);
    fault(&script, When::Command(Command::STOP_MOTION), Fault::Delay(Duration::from_secs(5)), 1);
    let t0 = Instant::now();
    let o = b.driver.stop_motion(b.now());
    let took = t0.elapsed();
    assert!(took < Duration::from_secs(1), "stop_motion took {took:?}");
    assert!(!o.is_accepted(), "{o:?}");
    assert!(matches!(&o, Outcome::Rejected(m) if m.contains("no reply from 127.0.0.9:50240")), "{o:?}");
    // Once the controller answers again, a fresh connection begins with STOP_MOTION.
    b.advance(0.3);
    assert!(b.driver.ensure_connected(b.now()));
    assert_eq!(requests_of(&script, 2), vec!["STOP_MOTION".to_string()]);
}

/// Over real TCP: a reply with a bad header is named with its bytes; no reply is a timeout
/// after the bound given (0.5 s), not the link's default; the link is unusable after either.
#[test]
fn tcp_link_names_bad_bytes_and_keeps_the_reply_bound() {
    use crate::motoros::driver::client::TcpMotionLink;
    use std::io::{Read, Write};
    use std::net::TcpListener;
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let server = std::thread::spawn(move || {
        // First client: answers its request with comm 3 / reply 0. Second: never answers.
        for k in 0..2 {
            let (mut s, _) = listener.accept().unwrap();
            let mut buf = [0u8; 68];
            s.read_exact(&mut buf).unwrap();
            if k == 0 {
                let mut frame = Message::reply(
                    Body::MotionReply(MotionReply::new(0, 0, 200111, ResultCode::SUCCESS, 0)),
                    ReplyCode::Success,
                )
                .encode();
                frame[12..16].copy_from_slice(&0i32.to_le_bytes());
                s.write_all(&frame).unwrap();
            }
            std::thread::sleep(Duration::from_millis(1500));
        }
    });
    let stop = ctrl(Command::STOP_MOTION);
    let mut l = TcpMotionLink::connect("127.0.0.1", port, Duration::from_secs(1), Duration::from_secs(12)).unwrap();
    let e = l.exchange_within(&stop, Duration::from_millis(500)).unwrap_err();
    let text = e.to_string();
    assert!(text.contains(&format!("127.0.0.1:{port}")) && text.contains("comm_type 3, reply_code 0"), "{text}");
    assert!(text.contains("bytes: 48000000 d2070000 03000000 00000000"), "{text}");
    assert!(l.exchange_within(&stop, Duration::from_millis(500)).is_err(), "unusable after a bad reply");
    let mut l = TcpMotionLink::connect("127.0.0.1", port, Duration::from_secs(1), Duration::from_secs(12)).unwrap();
    let t0 = Instant::now();
    let e = l.exchange_within(&stop, Duration::from_millis(500)).unwrap_err();
    let took = t0.elapsed();
    assert!(matches!(e, LinkError::Timeout { .. }), "{e}");
    assert!(took >= Duration::from_millis(480) && took < Duration::from_millis(900), "{took:?}");
    server.join().unwrap();
}

/// Over real TCP: a connection the controller closes mid-stream is noticed at the next point
/// and made again at once (it stood), beginning with STOP_MOTION.
#[test]
fn tcp_a_closed_connection_is_remade_at_once_with_stop_motion_first() {
    use crate::motoros::driver::client::TcpMotionLink;
    use std::io::{Read, Write};
    use std::net::TcpListener;
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let firsts = Arc::new(Mutex::new(Vec::new()));
    let f2 = firsts.clone();
    std::thread::spawn(move || {
        // Every connection: answer SUCCESS to 3 requests (recording the first), then close.
        for _ in 0..2 {
            let (mut s, _) = listener.accept().unwrap();
            for k in 0..3 {
                let mut head = [0u8; 4];
                if s.read_exact(&mut head).is_err() {
                    break;
                }
                let n = i32::from_le_bytes(head) as usize;
                let mut rest = vec![0u8; n];
                s.read_exact(&mut rest).unwrap();
                let mut frame = head.to_vec();
                frame.extend_from_slice(&rest);
                let m = Message::decode(&frame).unwrap();
                if k == 0 {
                    f2.lock().unwrap().push(request_name(&m));
                }
                let reply = Message::reply(
                    Body::MotionReply(MotionReply::new(0, 0, 0, ResultCode::SUCCESS, 0)),
                    ReplyCode::Success,
                );
                s.write_all(&reply.encode()).unwrap();
            }
        }
    });
    let connector: Connector = Box::new(move |t| {
        TcpMotionLink::connect("127.0.0.1", port, t, Duration::from_secs(1)).map(|l| Box::new(l) as Box<dyn MotionLink>)
    });
    let chain = Chain::motomini().unwrap();
    let d =
        Driver::new(DriverConfig::motomini(chain.limits().clone()), format!("127.0.0.1:{port}"), connector).unwrap();
    let t0 = Instant::now();
    let now = || t0.elapsed().as_secs_f64();
    assert!(d.ensure_connected(now()));
    std::thread::sleep(Duration::from_millis(2100));
    let q = paper_start_q();
    d.on_feedback(now(), q);
    assert!(d.joint_command(now(), &one(&q, &JointVector::zeros(), 0.0)).is_accepted());
    for k in 1..=10 {
        assert!(d.joint_command(now(), &one(&q, &JointVector::zeros(), 0.1 * k as f64)).is_accepted());
    }
    let mut seen = Vec::new();
    while now() < 4.0 && firsts.lock().unwrap().len() < 2 {
        seen.push(d.pump(now()));
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(*firsts.lock().unwrap(), ["STOP_MOTION", "STOP_MOTION"], "{seen:?} {:?}", d.take_events());
}

#[test]
fn a_bad_driver_config_field_is_named() {
    let chain = Chain::motomini().unwrap();
    let d = DriverConfig::motomini(chain.limits().clone());
    assert_eq!(d.validate(), Ok(()));
    let e = DriverConfig { connect_timeout_s: 0.0, ..d.clone() }.validate().unwrap_err();
    assert_eq!(e, DriverConfigError::NotPositive(NotPositive { field: "connect_timeout_s", value: 0.0 }));
    assert_eq!(e.to_string(), "connect_timeout_s = 0 must be a positive number");
    let e = DriverConfig { stop_answer_s: 1.5, ..d.clone() }.validate().unwrap_err();
    assert_eq!(e, DriverConfigError::TooLong { field: "stop_answer_s", value_s: 1.5, max_s: 1.0 });
    assert_eq!(e.to_string(), "stop_answer_s = 1.5 s must be at most 1 s");
    let e = DriverConfig { path_start_delay_s: -1.0, ..d.clone() }.validate().unwrap_err();
    assert_eq!(e.to_string(), "path_start_delay_s = -1 must be in [0, 10] s");
    let mut names = d.joint_names.clone();
    names[5] = names[0].clone();
    let e = DriverConfig { joint_names: names, ..d.clone() }.validate().unwrap_err();
    assert_eq!(e, DriverConfigError::JointName { name: "joint_1_s".into() });
    assert_eq!(e.to_string(), "controller_joint_names: empty or repeated name `joint_1_s`");
    let e = DriverConfig { stream_queue_size: 0, ..d.clone() }.validate().unwrap_err();
    assert_eq!(e, DriverConfigError::QueueSize);
    let connector: Connector = Box::new(|_| Err(LinkError::Closed { peer: "nowhere".into() }));
    let bad = DriverConfig { busy_retry_s: f64::NAN, ..d };
    assert!(matches!(
        Driver::new(bad, "nowhere", connector).err(),
        Some(DriverConfigError::NotPositive(NotPositive { field: "busy_retry_s", .. }))
    ));
}

#[test]
fn a_first_point_that_wakes_the_controller_from_energy_saving_is_awaited_and_logged() {
    let chain = Chain::motomini().unwrap();
    let config = FirmwareConfig { energy_saving_wake_s: 0.6, ..FirmwareConfig::motomini(&chain) };
    let clock = Clock::wall();
    let fw = Arc::new(Mutex::new(Firmware::new(config, paper_start_q(), clock.now_s()).unwrap()));
    let (f, c) = (fw.clone(), clock.clone());
    let connector: Connector =
        Box::new(move |_| Ok(Box::new(SimMotionLink::new(f.clone(), c.clone())) as Box<dyn MotionLink>));
    let driver = Driver::new(DriverConfig::motomini(chain.limits().clone()), "in-process firmware", connector).unwrap();
    assert!(driver.enable(clock.now_s()).0);
    fw.lock().unwrap().set_energy_saving(clock.now_s(), true);
    let status = fw.lock().unwrap().robot_status();
    assert_eq!((status.drives_powered, status.motion_possible), (0, 1));
    let q0 = paper_start_q();
    assert!(driver.joint_command(clock.now_s(), &one(&q0, &JointVector::zeros(), 0.0)).is_accepted());
    while driver.is_settling() {
        assert_eq!(driver.pump(clock.now_s()), Pump::Idle, "waiting for a stable motion-ready");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert_eq!(driver.pump(clock.now_s()), Pump::Sent, "0.6 s is past the 0.5 s bound of later points");
    let notes: Vec<String> = driver
        .take_events()
        .into_iter()
        .filter_map(|e| match e {
            DriverEvent::Note(t) => Some(t),
            _ => None,
        })
        .collect();
    assert_eq!(notes.len(), 1, "{notes:?}");
    let took_s: f64 = notes[0]
        .strip_prefix("joint_command point 0 answered after ")
        .and_then(|r| r.split(' ').next())
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("{}", notes[0]));
    assert!((0.6..1.5).contains(&took_s), "{took_s}");
    assert!(!fw.lock().unwrap().energy_saving());
    // Later points keep the short bound; the first point's covers MotoROS' three 5 s waits.
    let d = DriverConfig::motomini(chain.limits().clone());
    assert!(d.first_point_reply_timeout_s >= 15.2 && d.point_reply_timeout_s <= 0.5);
    let long = DriverConfig { first_point_reply_timeout_s: 61.0, ..d };
    assert!(long.validate().unwrap_err().to_string().contains("first_point_reply_timeout_s"));
}

#[path = "settle_tests.rs"]
mod settle_tests;
