//! START_TRAJ_MODE's phases and INIT_ROS' OT#889 pulse (`super::super::init_ros`), in
//! simulated time.

use super::*;

/// START_TRAJ_MODE taking `start_s`, INIT_ROS pulsing OT#889 `pulse_delay_s` after its start.
fn pulsing(start_s: f64, pulse_delay_s: Option<f64>) -> Firmware {
    let config = FirmwareConfig { start_traj_mode_s: start_s, init_ros_pulse_delay_s: pulse_delay_s, ..config() };
    Firmware::new(config, q0(), 0.0).unwrap()
}

fn check(f: &mut Firmware, t: f64) -> (ResultCode, i32) {
    result(&ctrl(f, t, Command::CHECK_MOTION_READY))
}

fn io_bit(f: &mut Firmware, t: f64, address: u32) -> u32 {
    let frame = Message::request(Body::ReadSingleIo(ReadSingleIo { address }));
    let mut bytes = [0u8; crate::motoros::wire::simple_message::MAX_FRAME_LEN];
    let n = frame.encode_into(&mut bytes).unwrap();
    match f.io_frame(t, &bytes[..n]).body {
        Body::ReadSingleIoReply(ReadSingleIoReply { value, .. }) => value,
        other => panic!("expected a READ_SINGLE_IO reply, got {other:?}"),
    }
}

#[test]
fn start_traj_mode_from_servo_off_passes_5006_5008_5009_then_answers_after_ot889_rises() {
    let mut f = pulsing(1.0, Some(0.02));
    let out = f.motion_request(0.0, &ctrl_msg(Command::START_TRAJ_MODE));
    assert_eq!(out, MotionOutcome::Deferred { ready_at_s: 1.0 + 0.02 + INIT_ROS_TIMER_S });
    let phases = [(0.2, not_ready::SERVO_OFF), (0.7, not_ready::NOT_STARTED), (1.01, not_ready::WAITING_ROS)];
    for (t, sub) in phases {
        f.state(t);
        assert_eq!(f.not_ready_subcode(), Some(sub), "at {t} s");
    }
    assert_eq!((f.servo_on(), f.trajectory_mode(), f.ot889()), (true, true, false), "job started, OT#889 off");
    assert_eq!(io_bit(&mut f, 1.06, io_address::INIT_ROS_WAITING), 0);
    assert_eq!(f.motion_deferred(1.069), None);
    let r = motion_reply_of(f.motion_deferred(1.07).expect("answered at OT#889's rising edge"));
    assert_eq!(result(&r), OK);
    assert!(f.ot889() && f.job_ready());
    assert_eq!(io_bit(&mut f, 1.08, io_address::INIT_ROS_WAITING), 1);
}

#[test]
fn a_re_enable_answers_success_before_the_pulse_which_then_clears_the_queue_and_gives_5009() {
    let mut f = pulsing(0.0, Some(0.02));
    assert!(matches!(f.motion_request(0.0, &ctrl_msg(Command::START_TRAJ_MODE)), MotionOutcome::Deferred { .. }));
    assert_eq!(result(&motion_reply_of(f.motion_deferred(0.07).unwrap())), OK);
    // robot_disable: STOP_TRAJ_MODE ends INIT_ROS; OT#889 stays on, so bRobotJobReady stays TRUE.
    assert_eq!(result(&ctrl(&mut f, 1.0, Command::STOP_TRAJ_MODE)), OK);
    assert_eq!(check(&mut f, 1.0), (ResultCode::FAILURE, not_ready::NOT_STARTED));
    assert!(f.ot889() && f.job_ready());
    // robot_enable: the first poll after mpStartJob is motion-ready: SUCCESS at once.
    assert_eq!(result(&ctrl(&mut f, 2.0, Command::START_TRAJ_MODE)), OK);
    assert_eq!(check(&mut f, 2.0), OK);
    // A trajectory started at once: its first points are accepted ...
    let q1 = q0() + JointVector::repeat(0.002);
    assert_eq!(result(&send(&mut f, 2.0, point(0, 0.0, &q0(), &zero()))), OK);
    assert_eq!(result(&send(&mut f, 2.005, point(1, 0.5, &q1, &zero()))), OK);
    assert!(f.queue_has_data());
    let stops = f.last_stop().count;
    // ... then INIT_ROS pulses OT#889: the falling edge empties the queue, 5009 for 50 ms.
    assert_eq!(check(&mut f, 2.03), (ResultCode::FAILURE, not_ready::WAITING_ROS));
    assert!(!f.queue_has_data(), "ClearQ_All on OT#889's falling edge");
    assert_eq!(f.last_stop().count, stops + 1);
    let r = send(&mut f, 2.04, point(2, 1.0, &q1, &zero()));
    assert_eq!(result(&r), (ResultCode::NOT_READY, not_ready::WAITING_ROS));
    assert_eq!(check(&mut f, 2.07), OK, "the rising edge: ready again");
}

#[test]
fn without_the_pulse_a_re_enable_stays_ready() {
    let mut f = pulsing(0.0, None);
    assert_eq!(result(&ctrl(&mut f, 0.0, Command::START_TRAJ_MODE)), OK);
    assert_eq!(result(&ctrl(&mut f, 1.0, Command::STOP_TRAJ_MODE)), OK);
    assert_eq!(result(&ctrl(&mut f, 2.0, Command::START_TRAJ_MODE)), OK);
    for t in [2.0, 2.03, 2.06, 2.1] {
        assert_eq!(check(&mut f, t), OK, "at {t} s");
    }
}

#[test]
fn a_slow_re_enable_with_the_servos_on_answers_at_the_job_start_before_the_pulse() {
    let mut f = pulsing(1.0, Some(0.02));
    f.set_servo_power(0.0, true);
    assert!(matches!(f.motion_request(0.0, &ctrl_msg(Command::START_TRAJ_MODE)), MotionOutcome::Deferred { .. }));
    f.state(0.5);
    assert_eq!(f.not_ready_subcode(), Some(not_ready::NOT_STARTED), "servos already on: no 5006 phase");
    assert!(f.motion_deferred(1.07).is_some());
    assert_eq!(result(&ctrl(&mut f, 2.0, Command::STOP_TRAJ_MODE)), OK);
    let out = f.motion_request(3.0, &ctrl_msg(Command::START_TRAJ_MODE));
    assert_eq!(out, MotionOutcome::Deferred { ready_at_s: 4.0 }, "the reply at the job's start");
    assert_eq!(result(&motion_reply_of(f.motion_deferred(4.0).unwrap())), OK);
    assert_eq!(check(&mut f, 4.03), (ResultCode::FAILURE, not_ready::WAITING_ROS));
    assert_eq!(check(&mut f, 4.08), OK);
}

#[test]
fn an_e_stop_inside_the_pulse_leaves_ot889_off_and_the_next_enable_waits_for_its_rising_edge() {
    let mut f = pulsing(0.0, Some(0.02));
    assert!(matches!(f.motion_request(0.0, &ctrl_msg(Command::START_TRAJ_MODE)), MotionOutcome::Deferred { .. }));
    assert_eq!(result(&motion_reply_of(f.motion_deferred(0.07).unwrap())), OK);
    assert_eq!(result(&ctrl(&mut f, 1.0, Command::STOP_TRAJ_MODE)), OK);
    assert_eq!(result(&ctrl(&mut f, 2.0, Command::START_TRAJ_MODE)), OK);
    f.set_estop(2.03, true);
    f.set_estop(2.5, false);
    assert!(!f.ot889() && !f.job_ready(), "the job halted with OT#889 off");
    let out = f.motion_request(3.0, &ctrl_msg(Command::START_TRAJ_MODE));
    assert_eq!(out, MotionOutcome::Deferred { ready_at_s: 3.07 });
    assert_eq!(result(&motion_reply_of(f.motion_deferred(3.07).unwrap())), OK);
}

#[test]
fn a_pulse_delay_outside_0_to_60_s_is_refused_naming_the_field() {
    for d in [-0.1, 61.0, f64::NAN] {
        let config = FirmwareConfig { init_ros_pulse_delay_s: Some(d), ..config() };
        let e = config.validate().unwrap_err();
        assert!(matches!(e, FirmwareConfigError::InitRosPulseDelay { .. }), "{d}: {e:?}");
        assert!(e.to_string().starts_with("init_ros_pulse_delay_s = "), "{e}");
    }
}
