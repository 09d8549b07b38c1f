//! Unit tests of the control groups: the state cycle per group count (StateServer.c ~132-175)
//! and the group checks of the motion port (Controller.c ~261, MotionServer.c ~640, ~1114,
//! ~1610, ~2221), through messages.

use super::*;
use crate::kinematics::{Chain, JointVector, DOF};
use crate::motoros::emulator::firmware::{FirmwareConfig, FirmwareConfigError, MotionOutcome};
use crate::motoros::wire::simple_message::{msg_type, Command, JointTrajPtFull, MotionCtrl, SelectTool};

fn config(control_groups: usize) -> FirmwareConfig {
    FirmwareConfig { control_groups, external_axis_m: 1.25, ..FirmwareConfig::motomini(&Chain::motomini().unwrap()) }
}

fn q0() -> JointVector {
    JointVector::new(0.1, 0.2, -0.1, 0.0, 0.3, 0.0)
}

/// A firmware of `control_groups` groups in trajectory mode.
fn enabled(control_groups: usize) -> Firmware {
    let mut f = Firmware::new(config(control_groups), q0(), 0.0).unwrap();
    assert_eq!(reply(&mut f, Body::MotionCtrl(MotionCtrl::new(Command::START_TRAJ_MODE))), (ResultCode::SUCCESS, 0));
    f
}

fn reply(f: &mut Firmware, body: Body) -> (ResultCode, i32) {
    match f.motion_request(0.1, &Message::request(body)) {
        MotionOutcome::Reply(Message { body: Body::MotionReply(r), .. }) => (r.result, r.subcode),
        other => panic!("expected a MOTION_REPLY, got {other:?}"),
    }
}

fn types(c: &StateCycle) -> Vec<i32> {
    (0..c.len()).map(|k| c.message(k).unwrap().msg_type()).collect()
}

#[test]
fn one_group_sends_joint_feedback_then_robot_status_and_no_ex() {
    let mut f = enabled(1);
    let c = f.state_cycle(0.2).unwrap();
    assert_eq!(types(&c), [msg_type::JOINT_FEEDBACK, msg_type::ROBOT_STATUS]);
    assert_eq!(c.feedback().len(), 1);
    assert_eq!(c.feedback_ex(), None, "2017 only with 2 or more groups (StateServer.c ~167)");
    assert_eq!(c.message(2), None);
}

#[test]
fn an_external_axis_adds_its_own_joint_feedback_and_a_joint_feedback_ex_before_the_status() {
    let mut f = enabled(2);
    let c = f.state_cycle(0.2).unwrap();
    assert_eq!(
        types(&c),
        [msg_type::JOINT_FEEDBACK, msg_type::JOINT_FEEDBACK, msg_type::JOINT_FEEDBACK_EX, msg_type::ROBOT_STATUS]
    );
    let (arm, axis) = (c.feedback()[0], c.feedback()[1]);
    assert_eq!((arm.robot_id, axis.robot_id), (0, 1), "groupNo is the group's index");
    assert!((f64::from(arm.positions[1]) - q0()[1]).abs() < 1e-6, "group 0 is the arm");
    assert_eq!((axis.valid_fields, axis.positions[0], axis.velocities[0]), (6, 1.25, 0.0));
    assert!(axis.positions[1..].iter().all(|x| *x == 0.0));
    let ex = c.feedback_ex().unwrap();
    assert_eq!(ex.groups_number, 2);
    assert_eq!((ex.groups[0], ex.groups[1]), (arm, axis), "each block a copy of that group's JOINT_FEEDBACK");
    assert_eq!(ex.groups[2..], [JointFeedback::ZERO; 2], "blocks of groups the controller lacks are zero");
    // The arm's feedback follows the arm; the status is the one state() gives.
    let (arm_again, status) = f.state(0.2).unwrap();
    assert_eq!(arm_again.positions[..DOF], arm.positions[..DOF]);
    assert_eq!(*c.status(), status);
    assert_eq!(c.message(c.len() - 1), Some(Message::topic(Body::RobotStatus(status))));
}

#[test]
fn a_point_or_a_queue_count_for_a_group_the_controller_lacks_gets_motoros_answer() {
    for groups in [1, 2] {
        let mut f = enabled(groups);
        let lacking = [groups as i32, 3, 4, -1, i32::MIN, i32::MAX];
        for group in lacking {
            let p = JointTrajPtFull {
                robot_id: group,
                sequence: 0,
                valid_fields: 7,
                time_s: 0.0,
                positions: [0.0; 10],
                velocities: [0.0; 10],
                accelerations: [0.0; 10],
            };
            assert_eq!(
                reply(&mut f, Body::JointTrajPtFull(p)),
                (ResultCode::INVALID, 3004),
                "{groups} groups, group {group}"
            );
            let mut c = MotionCtrl::new(Command::CHECK_QUEUE_CNT);
            c.robot_id = group;
            assert_eq!(reply(&mut f, Body::MotionCtrl(c)), (ResultCode::FAILURE, -1), "{groups} groups, group {group}");
            let t = SelectTool { group_number: group, tool_number: 0, sequence: 0 };
            assert_eq!(
                reply(&mut f, Body::SelectTool(t)),
                (ResultCode::INVALID, 3004),
                "{groups} groups, group {group}"
            );
        }
    }
    // The external axis is a group: its (never filled) queue counts 0, its tool is selectable.
    let mut f = enabled(2);
    let mut c = MotionCtrl::new(Command::CHECK_QUEUE_CNT);
    c.robot_id = 1;
    assert_eq!(reply(&mut f, Body::MotionCtrl(c)), (ResultCode::SUCCESS, 0));
    let t = SelectTool { group_number: 1, tool_number: 2, sequence: 0 };
    assert_eq!(reply(&mut f, Body::SelectTool(t)), (ResultCode::SUCCESS, 0));
}

#[test]
fn a_non_finite_external_axis_position_is_refused_by_name() {
    for external_axis_m in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let c = FirmwareConfig { external_axis_m, ..config(2) };
        assert!(matches!(c.validate(), Err(FirmwareConfigError::ExternalAxis { .. })), "{external_axis_m}");
        let text = c.validate().unwrap_err().to_string();
        assert!(text.contains("external_axis_m"), "{text}");
    }
    assert!(config(2).validate().is_ok());
}
