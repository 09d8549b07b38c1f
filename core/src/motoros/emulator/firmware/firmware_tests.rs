//! Unit tests of the simulated MotoROS firmware: every rule of the fact sheet
//! (`/work/shared/motoros-simple-message.md`, "§n") the firmware implements, through messages.

use std::sync::{Arc, Mutex};

use super::*;
use crate::kinematics::Chain;
use crate::kinematics::DOF;
use crate::motoros::driver::link::{LinkError, MotionLink, StateSource};
use crate::motoros::emulator::sim_link::{Clock, SimIoLink, SimMotionLink, SimStateSource};
use crate::motoros::wire::simple_message::{
    io_address, not_ready, Body, CommType, Command, JointTrajPtFull, MotionCtrl, MotionReply, ReadSingleIo,
    ReadSingleIoReply, ReplyCode, ResultCode, RobotStatus, WriteSingleIo, WriteSingleIoReply, WIRE_JOINTS,
};

fn config() -> FirmwareConfig {
    FirmwareConfig::motomini(&Chain::motomini().unwrap())
}

fn q0() -> JointVector {
    JointVector::new(0.1, 0.2, -0.1, 0.0, 0.3, 0.0)
}

fn zero() -> JointVector {
    JointVector::zeros()
}

fn firmware() -> Firmware {
    Firmware::new(config(), q0(), 0.0).unwrap()
}

/// A firmware in trajectory mode (START_TRAJ_MODE succeeded at t = 0).
fn enabled() -> Firmware {
    let mut f = firmware();
    let r = ctrl(&mut f, 0.0, Command::START_TRAJ_MODE);
    assert_eq!((r.result, r.subcode), (ResultCode::SUCCESS, 0));
    f
}

fn motion_reply_of(out: MotionOutcome) -> MotionReply {
    match out {
        MotionOutcome::Reply(Message { body: Body::MotionReply(r), comm_type, reply_code }) => {
            assert_eq!(comm_type, CommType::ServiceReply);
            assert_eq!(reply_code, ReplyCode::Success, "motion replies always carry reply_code 1 (§1.4)");
            r
        }
        other => panic!("expected a MOTION_REPLY, got {other:?}"),
    }
}

fn ctrl_msg(c: Command) -> Message {
    Message::request(Body::MotionCtrl(MotionCtrl::new(c)))
}

fn ctrl(f: &mut Firmware, t: f64, c: Command) -> MotionReply {
    let r = motion_reply_of(f.motion_request(t, &ctrl_msg(c)));
    assert_eq!((r.robot_id, r.sequence, r.command), (0, 0, c.0), "1.9.11+ echo (§2.5)");
    r
}

fn wire(v: &JointVector) -> [f32; WIRE_JOINTS] {
    let mut out = [0.0; WIRE_JOINTS];
    for j in 0..DOF {
        out[j] = v[j] as f32;
    }
    out
}

fn point(seq: i32, time_s: f64, q: &JointVector, qd: &JointVector) -> JointTrajPtFull {
    JointTrajPtFull {
        robot_id: 0,
        sequence: seq,
        valid_fields: 7,
        time_s: time_s as f32,
        positions: wire(q),
        velocities: wire(qd),
        accelerations: [0.0; WIRE_JOINTS],
    }
}

fn send(f: &mut Firmware, t: f64, p: JointTrajPtFull) -> MotionReply {
    let r = motion_reply_of(f.motion_request(t, &Message::request(Body::JointTrajPtFull(p))));
    assert_eq!((r.robot_id, r.sequence, r.command), (p.robot_id, p.sequence, 14), "echo (§2.5)");
    r
}

fn result(r: &MotionReply) -> (ResultCode, i32) {
    (r.result, r.subcode)
}

const OK: (ResultCode, i32) = (ResultCode::SUCCESS, 0);

/// A raw frame: prefix with the right length, header, body words.
fn raw(ty: i32, comm: i32, reply: i32, body: &[u8]) -> Vec<u8> {
    let mut v = Vec::new();
    v.extend_from_slice(&((12 + body.len()) as i32).to_le_bytes());
    for x in [ty, comm, reply] {
        v.extend_from_slice(&x.to_le_bytes());
    }
    v.extend_from_slice(body);
    v
}

fn words(w: &[i32]) -> Vec<u8> {
    w.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A smooth move of every joint by `a` (rad) over `duration_s`, points every `dt_s`.
fn smooth_move(from: &JointVector, a: f64, duration_s: f64, dt_s: f64) -> Vec<(f64, JointVector, JointVector)> {
    let n = (duration_s / dt_s).round() as usize;
    (0..=n)
        .map(|k| {
            let t = k as f64 * dt_s;
            let s = std::f64::consts::PI * t / duration_s;
            let q = from + JointVector::repeat(a * (1.0 - s.cos()) / 2.0);
            let qd = JointVector::repeat(a * s.sin() * std::f64::consts::PI / (2.0 * duration_s));
            (t, q, qd)
        })
        .collect()
}

/// Streams `points` as motoman_driver does: one point per 5 ms, BUSY resent. Returns the time
/// after the last acknowledgement and the number of BUSY replies.
fn stream(f: &mut Firmware, mut t: f64, points: &[(f64, JointVector, JointVector)], step_s: f64) -> (f64, usize) {
    let mut busy = 0;
    for (i, (tp, q, qd)) in points.iter().enumerate() {
        loop {
            let r = send(f, t, point(i as i32, *tp, q, qd));
            t += step_s;
            if r.result == ResultCode::BUSY {
                busy += 1;
                assert!(busy < 100_000, "BUSY forever");
                continue;
            }
            assert_eq!(result(&r), OK, "point {i}");
            break;
        }
    }
    (t, busy)
}

fn status(f: &mut Firmware, t: f64) -> RobotStatus {
    f.state(t).expect("state not stale").1
}

// ---------------------------------------------------------------------------------------------
// readiness (§3.1, §3.4)

#[test]
fn power_up_is_servo_off_and_not_ready_subcodes_follow_the_order_of_3_4() {
    let mut f = firmware();
    assert_eq!(f.not_ready_subcode(), Some(not_ready::SERVO_OFF));
    let r = ctrl(&mut f, 0.0, Command::CHECK_MOTION_READY);
    assert_eq!(result(&r), (ResultCode::FAILURE, 5006), "CHECK_MOTION_READY: 2 FALSE + subcode");
    let s = status(&mut f, 0.0);
    assert_eq!((s.drives_powered, s.motion_possible, s.mode, s.e_stopped, s.in_error), (0, 0, 2, 0, 0));
    // Stack conditions from the back of the order to the front: each new one wins.
    f.set_hold(0.0, true);
    assert_eq!(f.not_ready_subcode(), Some(5006), "servo off comes before HOLD");
    f.set_remote(0.0, false);
    assert_eq!(f.not_ready_subcode(), Some(5005), "not REMOTE comes before servo off");
    f.set_play(0.0, false);
    assert_eq!(f.not_ready_subcode(), Some(5004));
    assert_eq!(status(&mut f, 0.0).mode, 1, "TEACH: mode MANUAL");
    f.set_estop(0.0, true);
    assert_eq!(f.not_ready_subcode(), Some(5003));
    f.set_error(0.0, true);
    assert_eq!(f.not_ready_subcode(), Some(5002));
    f.raise_alarm(0.0, 4107);
    assert_eq!(f.not_ready_subcode(), Some(5001));
    // The point check reports the same first subcode (§4.2 step 1).
    let r = send(&mut f, 0.0, point(0, 0.0, &q0(), &zero()));
    assert_eq!(result(&r), (ResultCode::NOT_READY, 5001));
}

#[test]
fn start_traj_mode_turns_servos_on_and_is_ready_then_again_success() {
    let mut f = firmware();
    assert_eq!(result(&ctrl(&mut f, 0.0, Command::START_TRAJ_MODE)), OK);
    assert!(f.motion_ready() && f.servo_on() && f.trajectory_mode());
    assert_eq!(result(&ctrl(&mut f, 0.01, Command::CHECK_MOTION_READY)), OK);
    let s = status(&mut f, 0.02);
    assert_eq!((s.drives_powered, s.motion_possible, s.in_motion, s.error_code), (1, 1, 0, 0));
    assert_eq!(f.read_io(io_address::INIT_ROS_WAITING), Some(1), "OT#889 on");
    assert_eq!(result(&ctrl(&mut f, 0.03, Command::START_TRAJ_MODE)), OK, "already ready: SUCCESS (§3.1 step 2)");
}

#[test]
fn start_traj_mode_refuses_each_operator_condition_with_its_subcode() {
    // (name, fault, subcode at power-up, subcode while enabled): at power-up the servos are
    // still off, and SERVO_OFF (5006) comes before HOLD (5007) in §3.4's order.
    type Case = (&'static str, fn(&mut Firmware), i32, i32);
    let cases: [Case; 4] = [
        ("e-stop", |f| f.set_estop(0.0, true), 5003, 5003),
        ("HOLD", |f| f.set_hold(0.0, true), 5006, 5007),
        ("not REMOTE", |f| f.set_remote(0.0, false), 5005, 5005),
        ("PLAY off", |f| f.set_play(0.0, false), 5004, 5004),
    ];
    for (name, fault, at_power_up, code) in cases {
        let mut f = firmware();
        fault(&mut f);
        let r = ctrl(&mut f, 0.0, Command::START_TRAJ_MODE);
        assert_eq!(result(&r), (ResultCode::NOT_READY, at_power_up), "{name}");
        assert!(!f.motion_ready(), "{name}");
        // The same fault, raised while enabled, stops trajectory mode.
        let mut f = enabled();
        fault(&mut f);
        assert_eq!(f.not_ready_subcode(), Some(code), "{name} while enabled");
    }
    // Released, START_TRAJ_MODE works again (the e-stop left the servos off).
    let mut f = firmware();
    f.set_estop(0.0, true);
    f.set_estop(0.1, false);
    assert_eq!(f.not_ready_subcode(), Some(5006));
    assert_eq!(result(&ctrl(&mut f, 0.2, Command::START_TRAJ_MODE)), OK);
}

#[test]
fn an_alarm_stops_everything_and_start_traj_mode_or_reset_alarm_resets_it() {
    let mut f = enabled();
    f.raise_alarm(0.1, 4107);
    let s = status(&mut f, 0.1);
    assert_eq!((s.in_error, s.error_code, s.drives_powered, s.motion_possible), (1, 4107, 0, 0));
    assert_eq!(
        result(&ctrl(&mut f, 0.2, Command::START_TRAJ_MODE)),
        OK,
        "START_TRAJ_MODE resets the alarm (§3.1 step 5)"
    );
    let s = status(&mut f, 0.2);
    assert_eq!((s.in_error, s.error_code, s.drives_powered, s.motion_possible), (0, 0, 1, 1));

    f.raise_alarm(0.3, 1234);
    assert_eq!(result(&ctrl(&mut f, 0.4, Command::RESET_ALARM)), OK);
    assert_eq!(f.alarm_code(), None);
    assert_eq!(f.not_ready_subcode(), Some(5006), "RESET_ALARM leaves the servos off");
    assert_eq!(result(&ctrl(&mut f, 0.5, Command::START_SERVOS)), OK);
    assert_eq!(f.not_ready_subcode(), Some(5008), "servos on, INIT_ROS not started");
    assert_eq!(result(&ctrl(&mut f, 0.6, Command::STOP_SERVOS)), OK);
    assert!(!f.servo_on());
    f.set_estop(0.7, true);
    assert_eq!(result(&ctrl(&mut f, 0.8, Command::START_SERVOS)), (ResultCode::FAILURE, 0), "no servo on under e-stop");
}

// ---------------------------------------------------------------------------------------------
// per-point checks (§4.2)

#[test]
fn first_point_tolerance_is_30_pulses_of_the_commanded_position() {
    let tol = config().start_tolerance_rad;
    for j in 0..DOF {
        let mut f = enabled();
        let mut q = q0();
        q[j] += 1.1 * tol[j];
        assert_eq!(
            result(&send(&mut f, 0.1, point(0, 0.0, &q, &zero()))),
            (ResultCode::INVALID, 3011),
            "axis {j} above"
        );
        let mut q = q0();
        q[j] -= 0.9 * tol[j];
        assert_eq!(result(&send(&mut f, 0.1, point(0, 0.0, &q, &zero()))), OK, "axis {j} below");
        assert!(!f.in_motion(), "sequence 0 makes no motion");
    }
    // NaN is never within tolerance.
    let mut f = enabled();
    let mut p = point(0, 0.0, &q0(), &zero());
    p.positions[2] = f32::NAN;
    assert_eq!(result(&send(&mut f, 0.1, p)), (ResultCode::INVALID, 3011));
}

#[test]
fn velocity_above_the_axis_max_speed_is_3013_for_first_and_later_points() {
    let max = config().max_speed_rad_s;
    let mut f = enabled();
    let mut qd = zero();
    qd[3] = max[3] * 1.01;
    assert_eq!(result(&send(&mut f, 0.1, point(0, 0.0, &q0(), &qd))), (ResultCode::INVALID, 3013));
    qd[3] = max[3] * 0.99;
    assert_eq!(result(&send(&mut f, 0.1, point(0, 0.0, &q0(), &qd))), OK, "start velocity within the max is allowed");
    qd[3] = -max[3] * 1.01;
    assert_eq!(result(&send(&mut f, 0.1, point(1, 0.5, &q0(), &qd))), (ResultCode::INVALID, 3013));
    let mut p = point(1, 0.5, &q0(), &zero());
    p.velocities[0] = f32::NAN;
    assert_eq!(result(&send(&mut f, 0.1, p)), (ResultCode::INVALID, 3013));
    assert!(!f.plant().is_busy(), "refused points make no motion");
}

#[test]
fn header_checks_come_in_the_order_of_4_2() {
    let mut f = enabled();
    let good = point(0, 0.0, &q0(), &zero());
    // groupNo before valid_fields before time before sequence.
    let all_bad = JointTrajPtFull { robot_id: 1, valid_fields: 6, time_s: 14400.0, sequence: -1, ..good };
    assert_eq!(result(&send(&mut f, 0.1, all_bad)), (ResultCode::INVALID, 3004));
    let p = JointTrajPtFull { robot_id: 0, ..all_bad };
    assert_eq!(result(&send(&mut f, 0.1, p)), (ResultCode::INVALID, 3015));
    let p = JointTrajPtFull { valid_fields: 7, ..p };
    assert_eq!(result(&send(&mut f, 0.1, p)), (ResultCode::INVALID, 3016));
    let p = JointTrajPtFull { time_s: 14399.0, ..p };
    assert_eq!(result(&send(&mut f, 0.1, p)), (ResultCode::INVALID, 3005));
    for vf in [3, 5, 6, 8, 0] {
        let p = JointTrajPtFull { valid_fields: vf, ..good };
        assert_eq!(result(&send(&mut f, 0.1, p)), (ResultCode::INVALID, 3015), "valid_fields {vf}");
    }
    let p = JointTrajPtFull { valid_fields: 15, ..good };
    assert_eq!(result(&send(&mut f, 0.1, p)), OK, "bit 8 is optional");
    let p = JointTrajPtFull { time_s: f32::NAN, ..good };
    assert_eq!(result(&send(&mut f, 0.1, p)), (ResultCode::INVALID, 3016));
}

// ---------------------------------------------------------------------------------------------
// motion, queue and BUSY (§4.3, §4.4)

#[test]
fn a_streamed_trajectory_moves_the_plant_to_its_last_point() {
    let mut f = enabled();
    let points = smooth_move(&q0(), 0.3, 2.0, 0.05);
    let (t, _) = stream(&mut f, 0.1, &points, 0.005);
    assert!(f.in_motion());
    assert_eq!(status(&mut f, t).in_motion, 1);
    let mut t = t;
    let mut moving_seen = false;
    while f.in_motion() {
        t += 0.025;
        moving_seen |= f.plant().qd().amax() > 0.1;
        f.state(t);
        assert!(t < 10.0, "never settles");
    }
    assert!(moving_seen);
    let last = points.last().unwrap().1;
    let last_wire = JointVector::from_fn(|j, _| f64::from(last[j] as f32));
    assert_eq!(f.plant().commanded_q(), last_wire, "the command ends exactly at the last point");
    let lag = (f.plant().q() - last_wire).abs();
    assert!((0..DOF).all(|j| lag[j] <= config().start_tolerance_rad[j]), "in_motion clears within 30 pulses");
    // About 2 s of motion after the transport latency.
    assert!(t > 2.1 && t < 2.6, "settled at {t}");
    let s = status(&mut f, t);
    assert_eq!((s.in_motion, s.motion_possible), (0, 1));
    // The next trajectory starts at the new commanded position.
    assert_eq!(result(&send(&mut f, t, point(0, 0.0, &last, &zero()))), OK);
}

#[test]
fn busy_while_a_point_is_pending_and_the_200_increment_queue_is_full() {
    let mut f = enabled();
    // 0.1 s segments sent every 1 ms: far faster than real time.
    let points = smooth_move(&q0(), 0.3, 3.0, 0.1);
    let mut t = 0.1;
    assert_eq!(result(&send(&mut f, t, point(0, 0.0, &points[0].1, &points[0].2))), OK);
    // Each point is pending until the next 4 ms tick picks it up (MotionServer.c ~1340-1362):
    // BUSY in between, resent every 1 ms, until the queue is full.
    let mut accepted_before_busy = 0;
    let mut busy_before_pickup = 0;
    let mut k = 1;
    loop {
        t += 0.001;
        let (tp, q, qd) = &points[k];
        let r = send(&mut f, t, point(k as i32, *tp, q, qd));
        if r.result == ResultCode::BUSY {
            if f.queue_count() == QUEUE_INCREMENTS {
                break;
            }
            busy_before_pickup += 1;
            continue;
        }
        assert_eq!(result(&r), OK);
        accepted_before_busy += 1;
        k += 1;
    }
    assert!(busy_before_pickup >= accepted_before_busy - 1, "BUSY until each pick-up: {busy_before_pickup}");
    // 25 entries a 0.1 s segment: 8 segments fill the 200 entries, the 9th is pending (partly
    // decomposed), the 10th is BUSY.
    assert_eq!(accepted_before_busy, 9);
    assert!(f.point_pending());
    let r = ctrl(&mut f, t, Command::CHECK_QUEUE_CNT);
    assert_eq!(result(&r), (ResultCode::SUCCESS, 200), "queue full");
    // BUSY is not stored: the same point is accepted once the queue drains (~0.1 s after the
    // first segment arrived at 0.1 s: the queue feeds the interpolation tick at once, the dead
    // time comes after it).
    let (tp, q, qd) = &points[k];
    let mut busy = 0;
    loop {
        t += 0.005;
        let r = send(&mut f, t, point(k as i32, *tp, q, qd));
        if r.result != ResultCode::BUSY {
            assert_eq!(result(&r), OK);
            break;
        }
        busy += 1;
    }
    assert!(busy > 10, "busy {busy}");
    assert!(t > 0.1 + 0.09 && t < 0.3, "accepted at {t}");
    // The rest streams with back-pressure and the plant follows to the end.
    let (t, busy) = stream_from(&mut f, t, &points, k + 1);
    assert!(busy > 0);
    let mut t = t;
    while f.in_motion() {
        t += 0.05;
        f.state(t);
    }
    f.state(t + 0.5);
    let last = points.last().unwrap().1;
    assert!((f.plant().q() - last).amax() < 1e-6);
    let r = ctrl(&mut f, t, Command::CHECK_QUEUE_CNT);
    assert_eq!(result(&r), OK, "empty queue");
}

/// [`stream`] from point `first` on (points before it already acknowledged).
fn stream_from(f: &mut Firmware, mut t: f64, points: &[(f64, JointVector, JointVector)], first: usize) -> (f64, usize) {
    let mut busy = 0;
    for (i, (tp, q, qd)) in points.iter().enumerate().skip(first) {
        loop {
            let r = send(f, t, point(i as i32, *tp, q, qd));
            t += 0.005;
            if r.result == ResultCode::BUSY {
                busy += 1;
                continue;
            }
            assert_eq!(result(&r), OK, "point {i}");
            break;
        }
    }
    (t, busy)
}

#[test]
fn a_point_at_or_before_the_previous_time_is_success_without_motion() {
    let mut f = enabled();
    assert_eq!(result(&send(&mut f, 0.1, point(0, 0.0, &q0(), &zero()))), OK);
    let target = q0() + JointVector::repeat(0.05);
    assert_eq!(result(&send(&mut f, 0.1, point(1, 0.0, &target, &zero()))), OK);
    assert!(!f.plant().is_busy(), "no segment for a zero duration");
    assert_eq!(result(&send(&mut f, 0.11, point(2, 0.5, &target, &zero()))), OK);
    assert!(f.plant().is_busy());
    let mut t = 0.11;
    while f.in_motion() {
        t += 0.05;
        f.state(t);
    }
    assert!((f.plant().commanded_q() - target).amax() < 1e-6);
    assert!(t > 0.11 + 0.18 + 0.5 - 0.05 && t < 1.2, "a 0.5 s segment after the latency: {t}");
}

#[test]
fn stop_motion_empties_the_queue_and_trajectory_mode_stays_on() {
    let mut f = enabled();
    let points = smooth_move(&q0(), 0.4, 2.0, 0.1);
    let (t, _) = stream(&mut f, 0.1, &points[..12], 0.005);
    f.state(t + 0.6);
    let t = t + 0.6;
    assert!(f.plant().qd().amax() > 0.1, "moving");
    assert_eq!(result(&ctrl(&mut f, t, Command::STOP_MOTION)), OK);
    assert_eq!(result(&ctrl(&mut f, t, Command::CHECK_QUEUE_CNT)), OK);
    assert!(f.motion_ready(), "trajectory mode stays on");
    assert!(!f.point_pending());
    let held = f.plant().commanded_q();
    // The axes still lag the held command (> 30 pulses): in_motion with an empty queue (§5).
    assert_eq!(status(&mut f, t).in_motion, 1);
    f.state(t + 0.5);
    assert_eq!(f.plant().commanded_q(), held, "no motion after STOP_MOTION");
    assert_eq!(status(&mut f, t + 0.5).in_motion, 0);
    // Continuing the old trajectory is refused at its start; a new one from here is accepted.
    let (_, q11, qd11) = &points[11];
    let r = send(&mut f, t + 0.5, point(0, 0.0, q11, qd11));
    assert_eq!(result(&r), (ResultCode::INVALID, 3011));
    assert_eq!(result(&send(&mut f, t + 0.5, point(0, 0.0, &held, &zero()))), OK);
}

#[test]
fn stop_traj_mode_fails_while_the_queue_holds_data_then_ends_init_ros() {
    let mut f = enabled();
    let points = smooth_move(&q0(), 0.2, 1.0, 0.1);
    let (t, _) = stream(&mut f, 0.1, &points, 0.005);
    assert_eq!(result(&ctrl(&mut f, t, Command::STOP_TRAJ_MODE)), (ResultCode::FAILURE, 0));
    assert!(f.motion_ready());
    assert_eq!(result(&ctrl(&mut f, t, Command::STOP_MOTION)), OK);
    assert_eq!(result(&ctrl(&mut f, t, Command::STOP_TRAJ_MODE)), OK);
    assert_eq!(f.not_ready_subcode(), Some(5008));
    assert_eq!(result(&ctrl(&mut f, t, Command::CHECK_MOTION_READY)), (ResultCode::FAILURE, 5008));
    assert_eq!(status(&mut f, t).drives_powered, 1, "servos stay on");
}

#[test]
fn disconnect_fails_while_queued_and_closes_without_a_reply_when_idle() {
    let mut f = enabled();
    let points = smooth_move(&q0(), 0.2, 1.0, 0.1);
    let (t, _) = stream(&mut f, 0.1, &points, 0.005);
    assert_eq!(result(&ctrl(&mut f, t, Command::DISCONNECT)), (ResultCode::FAILURE, 0));
    assert_eq!(result(&ctrl(&mut f, t, Command::STOP_MOTION)), OK);
    assert_eq!(f.motion_request(t, &ctrl_msg(Command::DISCONNECT)), MotionOutcome::Close);
    assert_eq!(f.not_ready_subcode(), Some(5008));
}

// ---------------------------------------------------------------------------------------------
// faults mid-motion (§4.3, §4.6)

#[test]
fn e_stop_alarm_hold_leaving_remote_or_play_stop_the_motion() {
    type Fault = (&'static str, fn(&mut Firmware, f64), i32);
    let faults: [Fault; 6] = [
        ("e-stop", |f, t| f.set_estop(t, true), 5003),
        ("alarm", |f, t| f.raise_alarm(t, 4321), 5001),
        ("HOLD", |f, t| f.set_hold(t, true), 5007),
        ("leaving REMOTE", |f, t| f.set_remote(t, false), 5005),
        ("leaving PLAY", |f, t| f.set_play(t, false), 5004),
        ("servo off", |f, t| f.set_servo_power(t, false), 5006),
    ];
    for (name, fault, code) in faults {
        let mut f = enabled();
        let points = smooth_move(&q0(), 0.4, 2.0, 0.1);
        let (t, _) = stream(&mut f, 0.1, &points[..12], 0.005);
        let t = t + 0.6;
        f.state(t);
        assert!(f.plant().qd().amax() > 0.1, "{name}: moving");
        fault(&mut f, t);
        assert!(!f.plant().is_busy(), "{name}: queue emptied");
        let held = f.plant().commanded_q();
        f.state(t + 1.0);
        assert_eq!(f.plant().commanded_q(), held, "{name}: no more motion");
        assert!(f.plant().qd().amax() < 1e-6, "{name}: at rest");
        assert_eq!(f.not_ready_subcode(), Some(code), "{name}");
        let r = send(&mut f, t + 1.0, point(1, 3.0, &q0(), &zero()));
        assert_eq!(result(&r), (ResultCode::NOT_READY, code), "{name}: points refused");
        let s = status(&mut f, t + 1.0);
        assert_eq!((s.motion_possible, s.in_motion), (0, 0), "{name}");
    }
}

// ---------------------------------------------------------------------------------------------
// framing (§1.2, §1.4, §2.5, §3.1)

#[test]
fn a_short_frame_is_invalid_3001_with_minus_one_and_the_received_type() {
    let mut f = enabled();
    let r = motion_reply_of(f.motion_frame(0.1, &raw(2001, 2, 0, &[0; 20])));
    assert_eq!((r.robot_id, r.sequence, r.command, r.result, r.subcode), (-1, -1, 2001, ResultCode::INVALID, 3001));
    let r = motion_reply_of(f.motion_frame(0.1, &raw(14, 2, 0, &[0; 135])));
    assert_eq!((r.command, r.subcode), (14, 3001), "one byte short");
    // Fewer bytes than a header: the missing ones read as 0.
    let r = motion_reply_of(f.motion_frame(0.1, &[4, 0, 0, 0, 14, 0]));
    assert_eq!((r.robot_id, r.sequence, r.command, r.result, r.subcode), (-1, -1, 14, ResultCode::INVALID, 3001));
    let r = motion_reply_of(f.motion_frame(0.1, &[]));
    assert_eq!((r.command, r.subcode), (0, 3001));
    // A short 13 is answered (size first), a whole one closes the connection.
    let r = motion_reply_of(f.motion_frame(0.1, &raw(13, 1, 0, &[0; 8])));
    assert_eq!(r.subcode, 3001);
}

#[test]
fn an_unknown_type_is_3003_and_types_motoros_cannot_process_close() {
    let mut f = enabled();
    let r = motion_reply_of(f.motion_frame(0.1, &raw(999, 2, 0, &[0; 8])));
    assert_eq!((r.robot_id, r.sequence, r.command, r.result, r.subcode), (-1, -1, 999, ResultCode::INVALID, 3003));
    let r = motion_reply_of(f.motion_frame(0.1, &raw(11, 2, 0, &[0; 52])));
    assert_eq!((r.command, r.subcode), (11, 3003), "JOINT_TRAJ_PT (§2.1)");
    for (ty, len) in [(13, 28), (15, 132), (2002, 60), (2017, 532)] {
        let mut f = enabled();
        assert_eq!(f.motion_frame(0.1, &raw(ty, 2, 0, &vec![0; len])), MotionOutcome::Close, "type {ty}");
        assert!(!f.motion_connected(), "type {ty}: the connection and its increment tasks are gone");
        assert_eq!(f.not_ready_subcode(), None, "type {ty}: INIT_ROS stays (§1.1)");
    }
}

#[test]
fn comm_type_3_is_processed_but_not_answered() {
    let mut f = firmware();
    let mut frame = ctrl_msg(Command::START_TRAJ_MODE).encode();
    frame[8..12].copy_from_slice(&3i32.to_le_bytes());
    frame[12..16].copy_from_slice(&1i32.to_le_bytes());
    assert_eq!(f.motion_frame(0.0, &frame), MotionOutcome::NoReply);
    assert!(f.motion_ready(), "processed anyway");
    // Other header values are not checked (§1.4): comm 0 / reply 7 is answered normally.
    let mut frame = ctrl_msg(Command::CHECK_MOTION_READY).encode();
    frame[8..12].copy_from_slice(&0i32.to_le_bytes());
    frame[12..16].copy_from_slice(&7i32.to_le_bytes());
    assert_eq!(result(&motion_reply_of(f.motion_frame(0.1, &frame))), OK);
    // The length field is ignored (§1.2).
    let mut frame = ctrl_msg(Command::CHECK_MOTION_READY).encode();
    frame[0..4].copy_from_slice(&999i32.to_le_bytes());
    assert_eq!(result(&motion_reply_of(f.motion_frame(0.1, &frame))), OK);
}

#[test]
fn ping_is_answered_with_a_ping_reply() {
    let mut f = firmware();
    match f.motion_frame(0.0, &raw(1, 2, 0, &[])) {
        MotionOutcome::Reply(m) => {
            assert_eq!((m.body, m.comm_type, m.reply_code), (Body::Ping, CommType::ServiceReply, ReplyCode::Success));
            assert_eq!(m.encode().len(), 16);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn an_unknown_command_gets_the_previous_reply_again() {
    let mut f = firmware();
    let unknown = ctrl_msg(Command(200199));
    let r = motion_reply_of(f.motion_request(0.0, &unknown));
    assert_eq!(
        (r.command, r.result, r.subcode),
        (200199, ResultCode::INVALID, 3006),
        "no previous reply: documented choice"
    );
    let before = ctrl(&mut f, 0.0, Command::CHECK_MOTION_READY);
    let again = motion_reply_of(f.motion_request(0.0, &unknown));
    assert_eq!(again, before, "stale reply buffer (§3.1)");
    let r = send(&mut f, 0.0, point(0, 0.0, &q0(), &zero()));
    assert_eq!(motion_reply_of(f.motion_request(0.0, &unknown)), r);
}

#[test]
fn select_tool_and_a_one_group_joint_traj_pt_full_ex_are_handled() {
    let mut f = enabled();
    let r = motion_reply_of(f.motion_frame(0.1, &raw(2018, 2, 0, &words(&[0, 3, 0]))));
    assert_eq!((r.robot_id, r.command, r.result), (0, 2018, ResultCode::SUCCESS));
    let r = motion_reply_of(f.motion_frame(0.1, &raw(2018, 2, 0, &words(&[0, 64, 0]))));
    assert_eq!(result(&r), (ResultCode::INVALID, 3017));
    let r = motion_reply_of(f.motion_frame(0.1, &raw(2018, 2, 0, &words(&[1, 3, 0]))));
    assert_eq!(result(&r), (ResultCode::INVALID, 3004));
    // 2016 with N = 1: block = group, valid_fields, time, pos[10], vel[10], acc[10].
    let ex = |seq: i32, time_s: f32, q: &JointVector| {
        let mut body = words(&[1, seq, 0, 15]);
        body.extend_from_slice(&time_s.to_le_bytes());
        for x in wire(q).iter().chain([0.0f32; 20].iter()) {
            body.extend_from_slice(&x.to_le_bytes());
        }
        raw(2016, 2, 0, &body)
    };
    let r = motion_reply_of(f.motion_frame(0.1, &ex(0, 0.0, &q0())));
    assert_eq!((r.command, r.sequence, r.result), (2016, 0, ResultCode::SUCCESS));
    let target = q0() + JointVector::repeat(0.01);
    let r = motion_reply_of(f.motion_frame(0.1, &ex(1, 0.3, &target)));
    assert_eq!(result(&r), OK);
    assert!(f.plant().is_busy());
    let r = motion_reply_of(f.motion_frame(0.1, &ex(0, 0.0, &(q0() + JointVector::repeat(0.1)))));
    assert_eq!(result(&r), (ResultCode::INVALID, 3011));
}

// ---------------------------------------------------------------------------------------------
// state (§2.3, §4.8, §5)

#[test]
fn state_feedback_has_valid_fields_6_time_0_and_in_motion_follows_the_queue() {
    let mut f = enabled();
    let (fb, st) = f.state(0.1).unwrap();
    assert_eq!((fb.robot_id, fb.valid_fields, fb.time_s), (0, 6, 0.0));
    assert_eq!(fb.positions[..DOF], wire(&q0())[..DOF]);
    assert!(fb.positions[DOF..].iter().chain(&fb.velocities[DOF..]).all(|x| *x == 0.0));
    assert!(fb.accelerations.iter().all(|x| *x == 0.0));
    assert_eq!(st.in_motion, 0);
    assert_eq!(result(&send(&mut f, 0.1, point(0, 0.0, &q0(), &zero()))), OK);
    let target = q0() + JointVector::repeat(0.1);
    assert_eq!(result(&send(&mut f, 0.1, point(1, 1.0, &target, &zero()))), OK);
    // Queued but not moving yet (transport latency): in_motion already.
    let (fb, st) = f.state(0.15).unwrap();
    assert_eq!(st.in_motion, 1);
    assert_eq!(fb.positions[..DOF], wire(&q0())[..DOF]);
    let (fb, st) = f.state(0.8).unwrap();
    assert_eq!(st.in_motion, 1);
    assert!(fb.velocities[0] > 0.0, "velocity feedback");
    let (_, st) = f.state(2.0).unwrap();
    assert_eq!(st.in_motion, 0);
}

#[test]
fn measurement_noise_reaches_the_feedback_only() {
    let mut c = config();
    c.plant.position_noise_rad = 1e-4;
    let mut f = Firmware::new(c, q0(), 0.0).unwrap();
    let (fb, _) = f.state(0.0).unwrap();
    assert!((0..DOF).any(|j| f64::from(fb.positions[j]) != f64::from(q0()[j] as f32)));
    assert_eq!(f.plant().q(), q0());
}

#[test]
fn stale_state_gives_none_for_its_duration() {
    let mut f = enabled();
    f.inject_stale_state(1.0, 0.5);
    assert!(f.state(1.0).is_none());
    assert!(f.state(1.49).is_none());
    assert!(f.state(1.5).is_some());
}

// ---------------------------------------------------------------------------------------------
// I/O (§2.10)

fn io(f: &mut Firmware, body: Body) -> Message {
    f.io_request(0.0, &Message::request(body))
}

#[test]
fn single_io_reads_and_writes_with_the_yrc1000micro_address_rules() {
    let mut f = firmware();
    let w = io(&mut f, Body::WriteSingleIo(WriteSingleIo { address: 10010, value: 1 }));
    assert_eq!(
        (w.body, w.reply_code),
        (Body::WriteSingleIoReply(WriteSingleIoReply { result_code: 0 }), ReplyCode::Success)
    );
    let r = io(&mut f, Body::ReadSingleIo(ReadSingleIo { address: 10010 }));
    assert_eq!(
        (r.body, r.reply_code),
        (Body::ReadSingleIoReply(ReadSingleIoReply { value: 1, result_code: 0 }), ReplyCode::Success)
    );
    let r = io(&mut f, Body::ReadSingleIo(ReadSingleIo { address: 20010 }));
    assert_eq!(r.body, Body::ReadSingleIoReply(ReadSingleIoReply { value: 0, result_code: 0 }), "unwritten: 0");
    for address in [10018, 10019, 9, 6000, 1_001_000] {
        let r = io(&mut f, Body::ReadSingleIo(ReadSingleIo { address }));
        assert_eq!(
            (r.body, r.reply_code),
            (Body::ReadSingleIoReply(ReadSingleIoReply { value: 0, result_code: 1001 }), ReplyCode::Failure),
            "{address}"
        );
    }
    for address in [10, 20010, 50010, 10018, 1_000_560] {
        let w = io(&mut f, Body::WriteSingleIo(WriteSingleIo { address, value: 1 }));
        assert_eq!(
            (w.body, w.reply_code),
            (Body::WriteSingleIoReply(WriteSingleIoReply { result_code: 1002 }), ReplyCode::Failure),
            "{address}"
        );
    }
    let w = io(&mut f, Body::WriteSingleIo(WriteSingleIo { address: 27010, value: 2 }));
    assert_eq!(w.body, Body::WriteSingleIoReply(WriteSingleIoReply { result_code: 1003 }));
    let w = io(&mut f, Body::WriteSingleIo(WriteSingleIo { address: 5, value: 2 }));
    assert_eq!(w.body, Body::WriteSingleIoReply(WriteSingleIoReply { result_code: 1002 }), "address checked first");
    assert_eq!(f.write_io(1_000_557, 1), 0, "M register, last writable range");
    assert_eq!(f.read_io(1_000_557), Some(1));
    assert_eq!(f.write_io(1_000_559, 1), 1002, "the 8/9 rule applies to single-bit access");
    // Status signals read live.
    assert_eq!(f.read_io(io_address::SERVO_ON), Some(0));
    assert_eq!(f.read_io(io_address::ESTOP_PENDANT), Some(1));
    f.set_estop(0.0, true);
    assert_eq!(f.read_io(io_address::ESTOP_PENDANT), Some(0));
}

#[test]
fn the_io_port_error_reply_is_a_2002_with_result_and_subcode_first() {
    let mut f = firmware();
    let check = |m: Message, subcode: i32| {
        assert_eq!((m.comm_type, m.reply_code), (CommType::ServiceReply, ReplyCode::Success));
        let bytes = m.encode();
        assert_eq!(bytes.len(), 76);
        assert_eq!(&bytes[4..8], &2002i32.to_le_bytes());
        assert_eq!(&bytes[16..20], &3i32.to_le_bytes());
        assert_eq!(&bytes[20..24], &subcode.to_le_bytes());
        assert!(bytes[24..].iter().all(|b| *b == 0));
    };
    check(f.io_frame(0.0, &raw(2099, 2, 0, &[0; 4])), 3003);
    check(f.io_frame(0.0, &raw(2001, 2, 0, &[0; 52])), 3003);
    check(f.io_frame(0.0, &raw(2005, 2, 0, &[0; 4])), 3001);
    check(f.io_frame(0.0, &[1, 2, 3]), 3001);
    // comm 3 is still answered on the I/O port.
    let r = f.io_frame(0.0, &raw(2003, 3, 1, &words(&[10010])));
    assert_eq!(r.body, Body::ReadSingleIoReply(ReadSingleIoReply { value: 0, result_code: 0 }));
}

#[test]
fn single_io_is_also_accepted_on_the_motion_port() {
    let mut f = firmware();
    match f.motion_frame(0.0, &raw(2005, 2, 0, &words(&[10011, 1]))) {
        MotionOutcome::Reply(m) => assert_eq!(m.body, Body::WriteSingleIoReply(WriteSingleIoReply { result_code: 0 })),
        other => panic!("{other:?}"),
    }
    assert_eq!(f.read_io(10011), Some(1));
}

#[test]
fn config_validation_names_the_field_and_new_checks_q0() {
    let mut c = config();
    c.queue_increments = 0;
    assert_eq!(c.validate(), Err(FirmwareConfigError::QueueIncrements { queue_increments: 0 }));
    assert_eq!(c.validate().unwrap_err().to_string(), "queue_increments = 0 must be in 1..=1000000");
    let mut c = config();
    c.max_speed_rad_s[2] = f64::NAN;
    let e = c.validate().unwrap_err();
    let FirmwareConfigError::MaxSpeed { max_speed_rad_s } = e else { panic!("{e:?}") };
    assert!(max_speed_rad_s[2].is_nan());
    assert!(e.to_string().starts_with("max_speed_rad_s [") && e.to_string().contains(", NaN, "), "{e}");
    let mut c = config();
    c.limits[4].velocity_rad_s = 0.0;
    assert_eq!(c.validate(), Err(FirmwareConfigError::LimitVelocity { joint: 4, velocity_rad_s: 0.0 }));
    assert_eq!(c.validate().unwrap_err().to_string(), "limits[4].velocity_rad_s = 0 must be positive");
    let mut c = config();
    c.plant.interpolation_period_s = 0.0;
    let e = c.validate().unwrap_err();
    assert!(matches!(e, FirmwareConfigError::Plant(p) if p.field == "interpolation_period_s"), "{e:?}");
    assert_eq!(e.to_string(), "interpolation_period_s = 0 is out of range");
    let mut q = q0();
    q[1] = 3.0;
    let e = Firmware::new(config(), q, 0.0).err().unwrap();
    assert!(matches!(e, FirmwareError::StartPosition { joint: 1, q_rad, .. } if q_rad == 3.0), "{e:?}");
    assert!(e.to_string().starts_with("q0[1] = 3 rad is outside ["), "{e}");
    let e = Firmware::new(config(), q0(), f64::INFINITY).err().unwrap();
    assert_eq!(e, FirmwareError::StartTime { t0_s: f64::INFINITY });
    assert_eq!(e.to_string(), "t0_s = inf must be finite");
    let e = firmware().set_feedback_offset(JointVector::new(0.0, 0.2, 0.0, 0.0, 0.0, 0.0)).unwrap_err();
    assert_eq!(e, FeedbackOffsetError { offset_rad: [0.0, 0.2, 0.0, 0.0, 0.0, 0.0] });
    assert_eq!(e.to_string(), "feedback offset [0.0, 0.2, 0.0, 0.0, 0.0, 0.0]: each must be finite and below 0.1 rad");
    assert_eq!(config().queue_capacity_s(), 0.8);
}

#[test]
fn time_never_runs_backwards() {
    let mut f = enabled();
    f.state(1.0);
    f.state(0.5);
    f.state(f64::NAN);
    assert_eq!(f.time_s(), 1.0);
    assert!((f.plant().time_s() - 1.0).abs() < 1e-9);
}

// ---------------------------------------------------------------------------------------------
// in-process links

fn shared(f: Firmware) -> Arc<Mutex<Firmware>> {
    Arc::new(Mutex::new(f))
}

#[test]
fn sim_state_source_with_a_manual_clock_gives_15_then_13_every_25_ms() {
    let fw = shared(enabled());
    let clock = Clock::manual(0.0);
    let mut src = SimStateSource::new(fw.clone(), clock.clone());
    for k in 0..40 {
        match src.recv().unwrap() {
            Body::JointFeedback(fb) => assert_eq!(fb.valid_fields, 6),
            other => panic!("cycle {k}: {other:?}"),
        }
        assert!((clock.now_s() - 0.025 * k as f64).abs() < 1e-9, "cycle {k} at {}", clock.now_s());
        match src.recv().unwrap() {
            Body::RobotStatus(st) => assert_eq!(st.motion_possible, 1),
            other => panic!("cycle {k}: {other:?}"),
        }
    }
    // Stale state: the source keeps waiting, in simulated time.
    let now = clock.now_s();
    fw.lock().unwrap().inject_stale_state(now, 0.5);
    assert!(matches!(src.recv().unwrap(), Body::JointFeedback(_)));
    assert!(clock.now_s() >= now + 0.5 - 1e-9, "resumed at {}", clock.now_s());
    assert!(clock.now_s() < now + 0.5 + 0.025 + 1e-9);
}

#[test]
fn sim_state_source_with_the_wall_clock_paces_at_25_ms() {
    let fw = shared(firmware());
    let mut src = SimStateSource::new(fw, Clock::wall());
    let t0 = std::time::Instant::now();
    for _ in 0..5 {
        assert!(matches!(src.recv().unwrap(), Body::JointFeedback(_)));
        assert!(matches!(src.recv().unwrap(), Body::RobotStatus(_)));
    }
    let dt = t0.elapsed().as_secs_f64();
    assert!(dt > 0.09 && dt < 0.5, "5 cycles in {dt} s");
}

#[test]
fn sim_motion_link_goes_through_bytes_and_reports_no_reply_and_close() {
    let fw = shared(firmware());
    let clock = Clock::manual(0.0);
    let mut link = SimMotionLink::new(fw.clone(), clock.clone());
    let reply = link.exchange(&ctrl_msg(Command::START_TRAJ_MODE)).unwrap();
    assert_eq!(
        reply.body,
        Body::MotionReply(MotionReply::new(0, 0, Command::START_TRAJ_MODE.0, ResultCode::SUCCESS, 0))
    );
    let short = link.exchange_raw(&raw(2001, 2, 0, &[0; 8])).unwrap();
    assert!(matches!(short.body, Body::MotionReply(r) if r.subcode == 3001));
    let mut comm3 = ctrl_msg(Command::CHECK_MOTION_READY).encode();
    comm3[8..12].copy_from_slice(&3i32.to_le_bytes());
    comm3[12..16].copy_from_slice(&1i32.to_le_bytes());
    assert!(matches!(link.exchange_raw(&comm3), Err(LinkError::Timeout { .. })));
    assert!(matches!(link.exchange(&ctrl_msg(Command::DISCONNECT)), Err(LinkError::Closed { .. })));
    assert!(!link.is_open());
    assert!(matches!(link.exchange(&ctrl_msg(Command::CHECK_MOTION_READY)), Err(LinkError::Closed { .. })));
    link.reconnect();
    let r = link.exchange(&ctrl_msg(Command::CHECK_MOTION_READY)).unwrap();
    assert!(matches!(r.body, Body::MotionReply(r) if r.subcode == 5008));
    // Dropping an open link is the client going away.
    assert!(
        matches!(link.exchange(&ctrl_msg(Command::START_TRAJ_MODE)).unwrap().body, Body::MotionReply(r) if r.result == ResultCode::SUCCESS)
    );
    drop(link);
    let f = fw.lock().unwrap();
    assert!(!f.motion_connected());
    assert_eq!(f.not_ready_subcode(), None, "trajectory mode stays after the client goes (§1.1)");
}

#[test]
fn sim_io_link_round_trips() {
    let fw = shared(firmware());
    let mut link = SimIoLink::new(fw.clone(), Clock::wall());
    let w = link.exchange(&Message::request(Body::WriteSingleIo(WriteSingleIo { address: 10020, value: 1 }))).unwrap();
    assert_eq!(w.body, Body::WriteSingleIoReply(WriteSingleIoReply { result_code: 0 }));
    let r = link.exchange(&Message::request(Body::ReadSingleIo(ReadSingleIo { address: 10020 }))).unwrap();
    assert_eq!(r.body, Body::ReadSingleIoReply(ReadSingleIoReply { value: 1, result_code: 0 }));
    let e = link.exchange_raw(&raw(4242, 2, 0, &[])).unwrap();
    assert_eq!(e.body, Body::MotionReply(MotionReply::new(3, 3003, 0, ResultCode(0), 0)));
    assert_eq!(fw.lock().unwrap().read_io(10020), Some(1));
}

// ---------------------------------------------------------------------------------------------
// the motion connection (§1.1, Ros_MotionServer_StopConnection) and START_TRAJ_MODE's time

/// Enabled, streaming the first 12 points (0.1 s apart) of a 0.4 rad, 2 s move, and 0.6 s into
/// the motion: (firmware, time, the points).
fn moving() -> (Firmware, f64, Vec<(f64, JointVector, JointVector)>) {
    let mut f = enabled();
    let points = smooth_move(&q0(), 0.4, 2.0, 0.1);
    let (t, _) = stream(&mut f, 0.1, &points[..12], 0.005);
    let t = t + 0.6;
    f.state(t);
    assert!(f.plant().qd().amax() > 0.1, "moving");
    (f, t, points)
}

/// Advances in 25 ms state cycles until `until` holds (bounded); the time.
/// The motion connection closed at `t`, and the firmware on past the 50 ms hold in which the
/// ended connection's tasks still feed the arm (MotionServer.c ~415-418): the time then.
fn closed(f: &mut Firmware, t: f64) -> f64 {
    f.motion_connection_closed(t);
    let t = t + MOTION_SLOT_HOLD_S;
    f.state(t);
    t
}

fn run_until(f: &mut Firmware, mut t: f64, until: impl Fn(&Firmware) -> bool) -> f64 {
    let end = t + 30.0;
    while !until(f) {
        t += 0.025;
        f.state(t);
        assert!(t < end, "condition not reached");
    }
    t
}

#[test]
fn a_closed_connection_keeps_the_queue_and_trajectory_mode_and_nothing_moves_until_a_new_one() {
    let (mut f, t, points) = moving();
    f.motion_connection_closed(t);
    assert!(!f.motion_connected());
    // The ended connection's tasks feed the arm 50 ms more, then StopConnection deletes them
    // (MotionServer.c ~415-418); the committed rest counts those increments.
    let (at_close, rest) = (f.plant().commanded_q(), f.rest_q());
    let queued_at_close = f.queue_count();
    let t = t + MOTION_SLOT_HOLD_S;
    f.state(t);
    let held = f.plant().commanded_q();
    assert_eq!(held, rest, "rest_q at the close foresaw the hold's increments");
    assert!(held[0] > at_close[0] + 1e-4, "fed in the hold: {} rad", held[0] - at_close[0]);
    let fed = queued_at_close - f.queue_count();
    assert!((12..=13).contains(&fed), "{fed} entries of 4 ms fed in the 50 ms");
    let queued = f.queue_count();
    assert!(queued > 0 && queued <= QUEUE_INCREMENTS, "queue {queued}");
    assert!(f.trajectory_mode() && f.motion_ready(), "INIT_ROS and motion-ready stay");
    // 2 s without a connection: no increment reaches the arm; the queue is still there.
    f.state(t + 2.0);
    assert_eq!(f.plant().commanded_q(), held, "no increment fed while disconnected");
    assert!(f.plant().qd().amax() < 1e-9 && (f.plant().q() - held).amax() < 1e-9, "at rest at the held command");
    assert_eq!(f.queue_count(), queued);
    let s = status(&mut f, t + 2.0);
    assert_eq!((s.motion_possible, s.in_motion, s.drives_powered), (1, 1, 1), "in_motion: the queue holds data (§5)");
    // A STOP_TRAJ_MODE is refused while the queue holds data (§3.1), so nobody can end it.
    // A new connection plays the rest of the queue with no point sent.
    let t_open = t + 2.0;
    f.motion_connection_opened(t_open);
    let t_empty = run_until(&mut f, t_open, |f| !f.queue_has_data());
    let played = f.plant().commanded_q() - held;
    assert!(played[0] > 0.01, "the leftover queue moved the arm by {} rad", played[0]);
    // It plays at its own pace: `queued` increments of 4 ms (to the state cycle).
    let expected_s = queued as f64 * 0.004;
    assert!((t_empty - t_open - expected_s).abs() <= 0.03, "played {} s, queue held {expected_s} s", t_empty - t_open);
    // ...and it is the trajectory's own path: short of the last point sent, past the held one.
    let (last_sent, end) = (points[11].1[0], f.plant().commanded_q()[0]);
    assert!(end <= last_sent + 1e-6 && end > held[0], "ended at {end}, last point sent {last_sent}, held {}", held[0]);
}

#[test]
fn stop_motion_first_on_a_new_connection_plays_nothing_of_the_kept_queue() {
    let (mut f, t, _) = moving();
    let q_at_close = f.plant().q();
    let t = closed(&mut f, t);
    let held = f.plant().commanded_q();
    f.motion_connection_opened(t + 0.5);
    assert_eq!(result(&ctrl(&mut f, t + 0.5, Command::STOP_MOTION)), OK);
    assert_eq!(f.queue_count(), 0);
    f.state(t + 2.0);
    assert_eq!(f.plant().commanded_q(), held, "nothing of the kept queue was played");
    // The arm only settled onto the command it had when the connection closed: the increments
    // then in the dead time and the servo lag (0.2 s at most 0.4 rad/s), which nothing cancels.
    let settled = (f.plant().q() - held).amax();
    assert!(settled < 1e-9, "{settled}");
    let committed = (held - q_at_close).amax();
    assert!(committed > 0.01 && committed < 0.1, "committed at the close {committed} rad");
    // Trajectory mode is still on: a new trajectory from here is accepted at once.
    assert_eq!(result(&send(&mut f, t + 2.0, point(0, 0.0, &held, &zero()))), OK);
}

#[test]
fn start_traj_mode_or_a_stop_condition_also_empties_the_kept_queue() {
    // A stop condition of §4.6 while disconnected.
    let (mut f, t, _) = moving();
    let t = closed(&mut f, t);
    let held = f.plant().commanded_q();
    f.set_hold(t + 0.1, true);
    f.set_hold(t + 0.2, false);
    assert_eq!(f.queue_count(), 0);
    f.motion_connection_opened(t + 0.3);
    f.state(t + 2.0);
    assert_eq!(f.plant().commanded_q(), held);
    // Servo off while disconnected.
    let (mut f, t, _) = moving();
    f.motion_connection_closed(t);
    f.set_servo_power(t, false);
    assert_eq!(f.queue_count(), 0, "servo off empties the queue (§4.6)");
    // STOP_MOTION then STOP_TRAJ_MODE on a new connection: what a client does to end it all.
    let (mut f, t, _) = moving();
    let t = closed(&mut f, t);
    let held = f.plant().commanded_q();
    f.motion_connection_opened(t + 0.1);
    assert_eq!(result(&ctrl(&mut f, t + 0.1, Command::STOP_MOTION)), OK);
    assert_eq!(result(&ctrl(&mut f, t + 0.1, Command::STOP_TRAJ_MODE)), OK, "empty queue: STOP_TRAJ_MODE works");
    assert!(!f.trajectory_mode());
    f.state(t + 1.0);
    assert!((f.plant().commanded_q() - held).amax() < 0.01);
}

#[test]
fn the_undecomposed_rest_of_a_pending_point_is_lost_on_close() {
    let mut f = enabled();
    // 0.5 s segments sent far faster than real time: the queue fills and a point is pending.
    let points = smooth_move(&q0(), 0.3, 5.0, 0.5);
    let mut t = 0.1;
    assert_eq!(result(&send(&mut f, t, point(0, 0.0, &points[0].1, &points[0].2))), OK);
    // Each point is pending until the next tick picks it up: resent on BUSY until one is
    // pending past the queue's 200 entries.
    let mut k = 1;
    while f.plant().queued_entries() <= QUEUE_INCREMENTS {
        t += 0.001;
        match result(&send(&mut f, t, point(k as i32, points[k].0, &points[k].1, &points[k].2))) {
            (ResultCode::BUSY, 0) => {}
            r => {
                assert_eq!(r, OK);
                k += 1;
            }
        }
    }
    f.state(t + 0.005);
    t += 0.005;
    assert!(f.point_pending(), "blocked on the full queue");
    assert!(f.plant().queued_motion_s() > f.config().queue_capacity_s() + 0.1);
    f.motion_connection_closed(t);
    assert!(f.point_pending(), "still decomposed in the 50 ms hold");
    let t = t + MOTION_SLOT_HOLD_S;
    f.state(t);
    assert!(!f.point_pending(), "hasDataToProcess = FALSE at StopConnection");
    assert_eq!(f.queue_count(), QUEUE_INCREMENTS, "the full queue is kept");
    assert!((f.plant().queued_motion_s() - f.config().queue_capacity_s()).abs() < 1e-9);
    // Played on a new connection: exactly the 0.8 s of the queue, then the arm stops short of
    // the pending point.
    f.motion_connection_opened(t);
    let t_end = run_until(&mut f, t, |f| !f.queue_has_data());
    assert!(t_end - t < 0.8 + 0.18 + 0.03 + 1e-9, "played {} s", t_end - t);
    assert!(f.plant().commanded_q()[0] < points[k - 1].1[0] - 1e-4, "the pending point was not reached");
}

#[test]
fn a_new_connection_takes_over_and_an_old_link_ending_later_changes_nothing() {
    let (mut f, t, _) = moving();
    let old = f.motion_connection_opened(t);
    let new = f.motion_connection_opened(t);
    assert_ne!(old, new);
    assert!(f.motion_connected());
    f.motion_connection_ended(t, old);
    assert!(f.motion_connected(), "the old connection was already gone");
    f.state(t + 0.1);
    assert!(f.plant().qd().amax() > 0.01, "still fed");
    f.motion_connection_ended(t + 0.1, new);
    assert!(!f.motion_connected());
}

/// MotionServer.c ~415-418: `Ros_Sleep(50)` before `Ros_MotionServer_StopConnection`, so the one
/// slot is held 50 ms after a close; ~103-110: a connection meanwhile, with data in the queue,
/// is closed at once (`mpClose(sd)`); ~111-116: with an empty queue the old slot is freed for it.
#[test]
fn the_slot_is_held_50_ms_after_a_close_and_a_connection_then_is_closed_at_once_while_the_queue_holds_data() {
    let (mut f, t, _) = moving();
    assert!(f.queue_has_data());
    f.motion_connection_closed(t);
    assert!(!f.motion_connected() && f.motion_slot_taken());
    let mut twin = f.clone();
    // The driver's reconnect 31 ms after the close: closed at once, nothing changes.
    assert_eq!(f.motion_connection_offered(t + 0.031), None, "inside the hold with data queued");
    assert_eq!(f.motion_connection_offered(t + 0.049), None);
    assert!(!f.motion_connected());
    f.state(t + 0.049);
    twin.state(t + 0.049);
    assert_eq!(f.queue_count(), twin.queue_count(), "the refused connections changed nothing");
    assert_eq!(f.plant().commanded_q(), twin.plant().commanded_q(), "and started no increment task");
    f.state(t + 0.050);
    let held = f.plant().commanded_q();
    // After the hold: accepted, and its increment tasks play the kept queue.
    assert!(f.motion_connection_offered(t + 0.051).is_some(), "the slot is free 50 ms after the close");
    assert!(f.motion_connected());
    f.state(t + 0.2);
    assert!(f.plant().commanded_q()[0] > held[0], "the kept queue plays on the new connection");
    // A connection that stands holds the slot too (§1.1, the second client).
    assert_eq!(f.motion_connection_offered(t + 0.2), None);
    // An empty queue refuses nothing, inside the hold or not.
    assert_eq!(result(&ctrl(&mut f, t + 0.2, Command::STOP_MOTION)), OK);
    f.motion_connection_closed(t + 0.3);
    assert!(f.motion_slot_taken());
    assert!(f.motion_connection_offered(t + 0.31).is_some(), "empty queue: the old slot is freed for the new one");
    // A connection the firmware closes itself (a type 13) holds the slot as well.
    let (mut f, t, _) = moving();
    assert_eq!(f.motion_frame(t, &raw(13, 1, 0, &[0; 28])), MotionOutcome::Close);
    assert_eq!(f.motion_connection_offered(t + 0.02), None);
    assert!(f.motion_connection_offered(t + 0.06).is_some());
}

/// In-process, [`SimMotionLink::offered`] applies the same rule: closed at once inside the hold.
#[test]
fn sim_motion_link_offered_inside_the_hold_is_closed_at_once() {
    let (mut f, t, _) = moving();
    f.motion_connection_closed(t);
    let fw = shared(f);
    let clock = Clock::manual(t + 0.1);
    let link = SimMotionLink::offered(fw.clone(), clock.clone());
    assert!(link.is_open(), "the slot was free");
    drop(link);
    clock.advance_to(t + 0.13);
    let mut refused = SimMotionLink::offered(fw.clone(), clock.clone());
    assert!(!refused.is_open());
    assert!(matches!(refused.exchange(&ctrl_msg(Command::STOP_MOTION)), Err(LinkError::Closed { .. })));
    drop(refused);
    assert!(fw.lock().unwrap().queue_has_data(), "the refused link changed nothing");
    clock.advance_to(t + 0.19);
    let mut link = SimMotionLink::offered(fw.clone(), clock.clone());
    assert!(link.is_open());
    assert!(link.exchange(&ctrl_msg(Command::STOP_MOTION)).is_ok());
}

fn slow_enable_config(s: f64) -> FirmwareConfig {
    FirmwareConfig { start_traj_mode_s: s, ..config() }
}

#[test]
fn start_traj_mode_takes_its_configured_time_and_the_port_is_busy_meanwhile() {
    let mut f = Firmware::new(slow_enable_config(1.5), q0(), 0.0).unwrap();
    let out = f.motion_request(0.0, &ctrl_msg(Command::START_TRAJ_MODE));
    assert_eq!(out, MotionOutcome::Deferred { ready_at_s: 1.5 });
    assert!(f.start_in_progress());
    // The servos come on in the first half (5006), then INIT_ROS is started at the end (5008).
    let s = status(&mut f, 0.5);
    assert_eq!((s.drives_powered, s.motion_possible), (0, 0));
    assert_eq!(f.not_ready_subcode(), Some(not_ready::SERVO_OFF));
    let s = status(&mut f, 1.0);
    assert_eq!((s.drives_powered, s.motion_possible), (1, 0));
    assert_eq!(f.not_ready_subcode(), Some(not_ready::NOT_STARTED));
    // The one handler is busy: nothing else is processed.
    assert_eq!(f.motion_request(1.1, &ctrl_msg(Command::STOP_SERVOS)), MotionOutcome::Deferred { ready_at_s: 1.5 });
    assert!(f.servo_on(), "STOP_SERVOS was not processed");
    assert_eq!(f.motion_deferred(1.499), None);
    let r = motion_reply_of(f.motion_deferred(1.5).expect("done at 1.5 s"));
    assert_eq!((r.command, r.result, r.subcode), (Command::START_TRAJ_MODE.0, ResultCode::SUCCESS, 0));
    assert!(f.motion_ready() && !f.start_in_progress());
    assert_eq!(f.motion_deferred(1.6), Some(MotionOutcome::NoReply), "nothing more is owed");
    // Already ready: SUCCESS at once (§3.1 step 2).
    assert_eq!(result(&ctrl(&mut f, 1.7, Command::START_TRAJ_MODE)), OK);
    // The time is configurable at run time, within [0, 60] s.
    let e = f.set_start_traj_mode_s(60.5).unwrap_err();
    assert_eq!(e, StartTrajModeError { start_traj_mode_s: 60.5 });
    assert_eq!(e.to_string(), "start_traj_mode_s = 60.5 must be seconds in [0, 60]");
    assert!(f.set_start_traj_mode_s(f64::NAN).is_err());
    f.set_start_traj_mode_s(14.0).unwrap();
    f.set_servo_power(2.0, false);
    assert_eq!(
        f.motion_request(2.0, &ctrl_msg(Command::START_TRAJ_MODE)),
        MotionOutcome::Deferred { ready_at_s: 16.0 }
    );
    assert!(matches!(f.motion_deferred(16.0), Some(MotionOutcome::Reply(_))));
    assert!(f.motion_ready());
    assert_eq!(
        slow_enable_config(61.0).validate(),
        Err(FirmwareConfigError::StartTrajMode(StartTrajModeError { start_traj_mode_s: 61.0 }))
    );
    // motoros_sim tells this case apart (its --enable-delay-s) by the variant.
    assert!(matches!(
        Firmware::new(slow_enable_config(61.0), q0(), 0.0).err(),
        Some(FirmwareError::Config(FirmwareConfigError::StartTrajMode(_)))
    ));
}

#[test]
fn a_connection_closed_during_start_traj_mode_gets_no_reply_and_a_new_one_is_served_at_once() {
    let mut f = Firmware::new(slow_enable_config(1.5), q0(), 0.0).unwrap();
    assert!(matches!(f.motion_request(0.0, &ctrl_msg(Command::START_TRAJ_MODE)), MotionOutcome::Deferred { .. }));
    f.motion_connection_closed(0.2);
    f.motion_connection_opened(0.3);
    let r = ctrl(&mut f, 0.4, Command::CHECK_MOTION_READY);
    assert_eq!(result(&r), (ResultCode::FAILURE, not_ready::SERVO_OFF), "served at once, the servos on their way");
    f.state(1.5);
    assert!(f.motion_ready(), "the started job reached its WAIT");
    assert_eq!(f.motion_deferred(1.6), Some(MotionOutcome::NoReply), "the closed connection's reply is not sent");
    assert_eq!(result(&ctrl(&mut f, 1.7, Command::CHECK_MOTION_READY)), OK);
}

#[test]
fn an_e_stop_during_start_traj_mode_ends_it_not_ready_5003() {
    let mut f = Firmware::new(slow_enable_config(1.0), q0(), 0.0).unwrap();
    assert!(matches!(f.motion_request(0.0, &ctrl_msg(Command::START_TRAJ_MODE)), MotionOutcome::Deferred { .. }));
    f.set_estop(0.4, true);
    let r = motion_reply_of(f.motion_deferred(1.0).unwrap());
    assert_eq!(result(&r), (ResultCode::NOT_READY, 5003));
    assert!(!f.trajectory_mode());
}

#[test]
fn with_init_ros_missing_start_traj_mode_switches_the_servos_on_and_answers_5008() {
    for delay in [0.0, 1.5] {
        let mut f = Firmware::new(slow_enable_config(delay), q0(), 0.0).unwrap();
        f.set_init_ros_job(false);
        let out = f.motion_request(0.0, &ctrl_msg(Command::START_TRAJ_MODE));
        let r = if delay > 0.0 {
            // mpStartJob fails right after the servo on (MotionServer.c ~1035): no motion-ready wait.
            assert_eq!(out, MotionOutcome::Deferred { ready_at_s: delay / 2.0 }, "answered after the servo on");
            assert_eq!(f.motion_deferred(delay / 2.0 - 0.01), None);
            motion_reply_of(f.motion_deferred(delay / 2.0).unwrap())
        } else {
            motion_reply_of(out)
        };
        assert_eq!(result(&r), (ResultCode::NOT_READY, not_ready::NOT_STARTED), "delay {delay}");
        assert!(f.servo_on(), "servo on was done as the controller does");
        assert!(!f.trajectory_mode());
        f.set_init_ros_job(true);
        let out = f.motion_request(delay + 0.1, &ctrl_msg(Command::START_TRAJ_MODE));
        let r = match out {
            MotionOutcome::Deferred { ready_at_s } => motion_reply_of(f.motion_deferred(ready_at_s).unwrap()),
            other => motion_reply_of(other),
        };
        assert_eq!(result(&r), OK);
    }
}

#[test]
fn reply_modes_send_a_bad_header_or_nothing_and_the_request_is_still_processed() {
    let mut f = firmware();
    f.set_reply_mode(ReplyMode::BadHeader);
    match f.motion_request(0.0, &ctrl_msg(Command::START_TRAJ_MODE)) {
        MotionOutcome::Reply(m) => {
            assert_eq!((m.comm_type, m.reply_code), (CommType::ServiceReply, ReplyCode::Unused));
            let bytes = m.encode();
            assert_eq!(&bytes[8..16], &[3, 0, 0, 0, 0, 0, 0, 0], "comm_type 3, reply_code 0 on the wire");
            assert!(matches!(
                Message::decode(&bytes),
                Err(crate::motoros::wire::simple_message::CodecError::BadHeader { comm_type: 3, reply_code: 0, .. })
            ));
            assert!(
                matches!(m.body, Body::MotionReply(r) if r.result == ResultCode::SUCCESS),
                "the body is the real one"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(f.motion_ready(), "processed");
    f.set_reply_mode(ReplyMode::Withheld);
    assert_eq!(f.motion_request(0.1, &ctrl_msg(Command::STOP_TRAJ_MODE)), MotionOutcome::NoReply);
    assert!(!f.trajectory_mode(), "processed without a reply");
    assert_eq!(f.motion_request(0.1, &Message::request(Body::Ping)), MotionOutcome::NoReply);
    f.set_reply_mode(ReplyMode::Normal);
    assert_eq!(result(&ctrl(&mut f, 0.2, Command::CHECK_MOTION_READY)), (ResultCode::FAILURE, 5008));
    // A deferred reply obeys the mode in force when it is sent.
    let mut f = Firmware::new(slow_enable_config(0.5), q0(), 0.0).unwrap();
    f.set_reply_mode(ReplyMode::Withheld);
    assert!(matches!(f.motion_request(0.0, &ctrl_msg(Command::START_TRAJ_MODE)), MotionOutcome::Deferred { .. }));
    assert_eq!(f.motion_deferred(0.5), Some(MotionOutcome::NoReply));
    assert!(f.motion_ready());
    assert_eq!(ReplyMode::parse("bad-header"), Some(ReplyMode::BadHeader));
    assert_eq!(ReplyMode::parse("none"), Some(ReplyMode::Withheld));
    assert_eq!(ReplyMode::parse("garbage"), None);
}

#[test]
fn wire_status_overrides_raw_fields_on_the_wire_only() {
    let mut f = enabled();
    f.set_wire_status(StatusField::EStopped, Some(7));
    f.set_wire_status(StatusField::InError, Some(-1));
    let s = status(&mut f, 0.1);
    assert_eq!((s.e_stopped, s.in_error, s.drives_powered, s.motion_possible), (7, -1, 1, 1));
    assert_eq!(f.robot_status().e_stopped, 0, "the firmware's own status is unchanged");
    assert_eq!(f.wire_status(), vec![(StatusField::EStopped, 7), (StatusField::InError, -1)]);
    for field in StatusField::ALL {
        assert_eq!(StatusField::parse(field.name()), Some(field));
        f.set_wire_status(field, Some(i32::MIN));
    }
    let s = status(&mut f, 0.2);
    assert!([s.drives_powered, s.e_stopped, s.error_code, s.in_error, s.in_motion, s.mode, s.motion_possible]
        .iter()
        .all(|v| *v == i32::MIN));
    f.clear_wire_status();
    assert_eq!(status(&mut f, 0.3), f.robot_status());
    assert_eq!(StatusField::parse("bogus"), None);
}

#[test]
fn sim_motion_link_waits_for_start_traj_mode_in_simulated_time() {
    let fw = shared(Firmware::new(slow_enable_config(1.5), q0(), 0.0).unwrap());
    let clock = Clock::manual(0.0);
    let mut link = SimMotionLink::new(fw.clone(), clock.clone());
    let r = link.exchange(&ctrl_msg(Command::START_TRAJ_MODE)).unwrap();
    assert!(matches!(r.body, Body::MotionReply(r) if r.result == ResultCode::SUCCESS));
    assert!((clock.now_s() - 1.5).abs() < 1e-9, "the link moved the clock to the reply: {}", clock.now_s());
    // A bad header reaches the link as the client codec sees it.
    fw.lock().unwrap().set_reply_mode(ReplyMode::BadHeader);
    assert!(matches!(link.exchange(&ctrl_msg(Command::CHECK_MOTION_READY)), Err(LinkError::Protocol { .. })));
    // A link made while another is open takes over; the old one going later stops nothing.
    let new = SimMotionLink::new(fw.clone(), clock.clone());
    drop(link);
    assert!(fw.lock().unwrap().motion_connected());
    drop(new);
    assert!(!fw.lock().unwrap().motion_connected());
}

// ---------------------------------------------------------------------------------------------
// refused increments (bMpIncMoveError, NOT_READY 5012)

#[test]
fn a_refused_increment_stops_the_arm_and_every_point_gets_5012_until_start_traj_mode() {
    let (mut f, t, points) = moving();
    let stops = f.last_stop().count;
    f.reject_next_increment(t);
    let t = run_until(&mut f, t, |f| f.not_ready_subcode().is_some());
    assert_eq!(f.not_ready_subcode(), Some(not_ready::INC_MOVE_ERROR));
    assert!(f.inc_move_error().is_some());
    assert!(!f.queue_has_data(), "StopMotion emptied the queue");
    assert_eq!(f.last_stop().count, stops + 1);
    let s = status(&mut f, t);
    assert_eq!((s.drives_powered, s.motion_possible, s.in_error), (1, 0, 0));
    // Every later point: NOT_READY 5012, nothing queued.
    let (tp, q, qd) = &points[12];
    assert_eq!(result(&send(&mut f, t, point(12, *tp, q, qd))), (ResultCode::NOT_READY, not_ready::INC_MOVE_ERROR));
    assert!(!f.queue_has_data());
    // The arm comes to rest where the stop record says (what was fed plays out).
    let t = run_until(&mut f, t, |f| !f.plant().in_motion());
    assert!((f.plant().q() - f.last_stop().rest_q).amax() < 1e-6);
    // START_TRAJ_MODE resets the flag; INIT_ROS still waits, so SUCCESS at once.
    assert_eq!(result(&ctrl(&mut f, t, Command::START_TRAJ_MODE)), OK);
    assert!(f.motion_ready() && f.inc_move_error().is_none());
    let here = f.plant().commanded_q();
    assert_eq!(result(&send(&mut f, t, point(0, 0.0, &here, &zero()))), OK);
}

#[test]
fn a_point_past_a_joint_limit_is_accepted_then_its_increment_refused_at_the_limit() {
    let mut f = enabled();
    let upper = config().limits[0].upper_rad;
    let start = q0();
    assert_eq!(result(&send(&mut f, 0.1, point(0, 0.0, &start, &zero()))), OK);
    // MotoROS checks a point's speed, not its position (§4.2): accepted.
    let mut past = start;
    past[0] = upper + 0.1;
    let duration_s = 4.0 * (past[0] - start[0]) / config().limits[0].velocity_rad_s;
    assert_eq!(result(&send(&mut f, 0.1, point(1, duration_s, &past, &zero()))), OK);
    let t = run_until(&mut f, 0.1, |f| f.inc_move_error().is_some());
    assert!(t < 0.1 + duration_s, "refused before the point's end");
    assert!(f.plant().commanded_q()[0] <= upper && f.plant().commanded_q()[0] > upper - 0.05);
    let t = run_until(&mut f, t, |f| !f.plant().in_motion());
    assert!(f.plant().q()[0] <= upper, "never past the limit");
    let s = status(&mut f, t);
    assert_eq!(s.motion_possible, 0);
    assert_eq!(f.not_ready_subcode(), Some(not_ready::INC_MOVE_ERROR));
}

// ---------------------------------------------------------------------------------------------
// energy saving (Controller.c ~504-532, MotionServer.c ~1146, ~2226-2243)

fn eco_config(idle_s: Option<f64>, wake_s: f64) -> FirmwareConfig {
    FirmwareConfig { energy_saving_s: idle_s, energy_saving_wake_s: wake_s, ..config() }
}

#[test]
fn energy_saving_cuts_drives_powered_keeps_motion_possible_and_sequence_0_wakes_slowly() {
    let mut f = Firmware::new(eco_config(None, 1.5), q0(), 0.0).unwrap();
    f.set_energy_saving(0.0, true);
    assert!(!f.energy_saving(), "no energy saving with the servos off");
    assert_eq!(result(&ctrl(&mut f, 0.0, Command::START_TRAJ_MODE)), OK);
    f.set_energy_saving(1.0, true);
    let s = status(&mut f, 1.1);
    assert_eq!((s.drives_powered, s.motion_possible), (0, 1), "IsServoOn false, IsMotionReady true");
    // Already in the proper mode: CHECK_MOTION_READY and START_TRAJ_MODE answer at once.
    assert_eq!(result(&ctrl(&mut f, 1.2, Command::CHECK_MOTION_READY)), OK);
    assert_eq!(result(&ctrl(&mut f, 1.2, Command::START_TRAJ_MODE)), OK);
    assert!(f.energy_saving(), "START_TRAJ_MODE when ready does not wake the servos");
    // Sequence 0: STOP_TRAJ_MODE + START_TRAJ_MODE inside the handler; the reply waits.
    let p0 = point(0, 0.0, &q0(), &zero());
    let out = f.motion_request(2.0, &Message::request(Body::JointTrajPtFull(p0)));
    assert_eq!(out, MotionOutcome::Deferred { ready_at_s: 3.5 });
    let s = status(&mut f, 2.5);
    assert_eq!((s.drives_powered, s.motion_possible), (0, 0), "trajectory mode restarting");
    assert_eq!(f.not_ready_subcode(), Some(not_ready::NOT_STARTED), "INIT_ROS ended, not yet restarted");
    let p1 = point(1, 0.1, &q0(), &zero());
    let busy = f.motion_request(3.0, &Message::request(Body::JointTrajPtFull(p1)));
    assert_eq!(busy, MotionOutcome::Deferred { ready_at_s: 3.5 }, "the handler is busy");
    assert_eq!(f.motion_deferred(3.49), None);
    let r = motion_reply_of(f.motion_deferred(3.5).expect("done at 3.5 s"));
    assert_eq!((r.command, r.sequence, r.result, r.subcode), (14, 0, ResultCode::SUCCESS, 0));
    assert!(!f.energy_saving());
    let s = status(&mut f, 3.5);
    assert_eq!((s.drives_powered, s.motion_possible), (1, 1));
    // The trajectory goes on as usual.
    let q1 = q0() + JointVector::repeat(0.001);
    assert_eq!(result(&send(&mut f, 3.5, point(1, 0.1, &q1, &zero()))), OK);
    f.state(4.5);
    assert!((f.plant().q() - q1).amax() < 1e-6, "the arm reached the point");
    // Without energy saving a sequence 0 answers at once.
    assert_eq!(result(&send(&mut f, 5.0, point(0, 0.0, &q1, &zero()))), OK);
}

#[test]
fn energy_saving_comes_after_the_idle_time_and_servo_commands_end_it() {
    let mut f = Firmware::new(eco_config(Some(2.0), 0.5), q0(), 0.0).unwrap();
    assert_eq!(result(&ctrl(&mut f, 0.0, Command::START_TRAJ_MODE)), OK);
    assert_eq!(result(&send(&mut f, 0.0, point(0, 0.0, &q0(), &zero()))), OK);
    let q1 = q0() + JointVector::repeat(0.01);
    assert_eq!(result(&send(&mut f, 0.0, point(1, 1.0, &q1, &zero()))), OK);
    // Moving until about 1.2 s (queue, dead time, lag): the idle clock starts after that.
    for k in 1..=25 {
        f.state(0.1 * k as f64);
    }
    assert!(!f.energy_saving(), "2.5 s: not yet 2 s idle");
    for k in 26..=40 {
        f.state(0.1 * k as f64);
    }
    assert!(f.energy_saving(), "4 s: more than 2 s idle");
    assert_eq!(status(&mut f, 4.0).drives_powered, 0);
    assert_eq!(result(&ctrl(&mut f, 4.1, Command::START_SERVOS)), OK);
    assert!(!f.energy_saving(), "START_SERVOS wakes the servos (ServoPower ~786)");
    f.state(6.2);
    assert!(f.energy_saving());
    assert_eq!(result(&ctrl(&mut f, 6.3, Command::STOP_SERVOS)), OK);
    assert!(!f.energy_saving());
    f.state(20.0);
    assert!(!f.energy_saving(), "never with the servos off");
    f.set_servo_power(20.0, true);
    f.set_energy_saving(20.0, true);
    f.set_energy_saving(20.1, false);
    assert!(!f.energy_saving());
    assert_eq!(status(&mut f, 20.1).drives_powered, 1);
}

#[test]
fn energy_saving_parameters_are_checked_and_named() {
    let e = eco_config(Some(0.0), 1.5).validate().unwrap_err();
    assert_eq!(e.to_string(), "energy_saving_s = 0 must be seconds > 0");
    assert!(eco_config(Some(f64::NAN), 1.5).validate().is_err());
    let e = eco_config(None, -1.0).validate().unwrap_err();
    assert_eq!(e.to_string(), "energy_saving_wake_s = -1 must be seconds in [0, 60]");
    assert!(eco_config(Some(600.0), 0.0).validate().is_ok());
}

// ---------------------------------------------------------------------------------------------
// queue entries as MotoROS counts them (MotionServer.c ~1372-1530, increments.rs)

/// 25 ms points streamed faster than real time: 7 entries a point (6 full, 1 partial), so the
/// 200-entry queue is full with 28 points and 4 entries, 0.714 s of motion, not 0.8 s; a
/// connection closed then keeps exactly those 200 entries.
#[test]
fn with_25_ms_points_the_full_queue_is_200_entries_and_0_714_s_of_motion() {
    let mut f = enabled();
    let points = smooth_move(&q0(), 0.3, 3.0, 0.025);
    let mut t = 0.1;
    assert_eq!(result(&send(&mut f, t, point(0, 0.0, &points[0].1, &points[0].2))), OK);
    let mut k = 1;
    loop {
        t += 0.001;
        match result(&send(&mut f, t, point(k as i32, points[k].0, &points[k].1, &points[k].2))) {
            OK => k += 1,
            _ if f.queue_count() == QUEUE_INCREMENTS => break,
            _ => {}
        }
    }
    assert!(f.point_pending(), "blocked on the full queue");
    assert!(f.plant().queued_entries() > QUEUE_INCREMENTS);
    let r = ctrl(&mut f, t, Command::CHECK_QUEUE_CNT);
    assert_eq!(result(&r), (ResultCode::SUCCESS, 200));
    let queued_s = f.plant().entries_keep_s(QUEUE_INCREMENTS);
    assert!((queued_s - 200.0 / 7.0 * 0.025).abs() < 0.004, "the queue's motion: {queued_s} s");
    // The hold's 50 ms feed 12-13 entries, which the pending point refills while it can.
    let t = closed(&mut f, t);
    assert!(!f.point_pending());
    let kept = f.queue_count();
    assert!((187..=200).contains(&kept), "kept {kept}");
    assert_eq!(f.plant().queued_entries(), kept, "no undecomposed rest left");
    let kept_s = f.plant().queued_motion_s();
    assert!((kept_s - kept as f64 / 7.0 * 0.025).abs() < 0.004, "kept {kept_s} s at {t}");
}

/// A point that arrives with the queue empty waits for the next tick to be picked up (BUSY for
/// the next point meanwhile) and its first increment is fed on the tick after that
/// (`Ros_MotionServer_AddToIncQueueProcess` polls once a period, MotionServer.c ~1340-1362).
#[test]
fn a_point_on_an_empty_queue_is_picked_up_on_the_next_tick_and_fed_on_the_one_after() {
    let mut f = enabled();
    let start = f.plant().commanded_q();
    let mut to = start;
    to[0] += 0.01;
    assert_eq!(result(&send(&mut f, 0.1001, point(0, 0.0, &start, &zero()))), OK);
    assert_eq!(result(&send(&mut f, 0.1002, point(1, 0.1, &to, &zero()))), OK);
    assert!(f.point_pending());
    assert_eq!(result(&send(&mut f, 0.1003, point(2, 0.2, &to, &zero()))), (ResultCode::BUSY, 0));
    f.state(0.104);
    assert!(!f.point_pending(), "picked up on the tick at 0.104");
    assert_eq!(f.plant().commanded_q(), start, "nothing fed on the pick-up tick");
    f.state(0.108);
    let (q, _) = crate::motoros::emulator::hermite::hermite(&start, &zero(), &to, &zero(), 0.1, 0.004);
    // (positions through the wire's float32)
    assert!((f.plant().commanded_q() - q).amax() < 1e-7, "the first entry, 4 ms into the segment");
    assert!(f.plant().commanded_q()[0] > start[0] + 1e-7, "moved");
}

#[path = "init_ros_tests.rs"]
mod init_ros_tests;
