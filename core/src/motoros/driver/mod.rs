//! # The PC-side driver: what runs on the PC next to ROS
//!
//! motoman_driver's rules (plus the point-streaming patch, `/work/shared/motoros-interface.md`)
//! as ROS-free product code: the link traits and their TCP implementation, the driver that
//! enables, stops, sends paths and streams points, the trajectory type and the
//! FollowJointTrajectory goal rules. The ROS nodes (`motoros_driver`, `mock_motoman_driver`)
//! are thin wrappers around it.
//!
//! | module | one idea |
//! |---|---|
//! | [`groups`] | control groups on the state port: the arm's group, `topic_list`'s other groups, JOINT_FEEDBACK_EX split per group |
//! | [`link`] | the transport traits under the driver (request/reply link, state source) and their errors |
//! | [`client`] | those traits over TCP (the motion, state and I/O ports of a controller) |
//! | [`motoman`] | the PC-side rules: enable/disable/stop, `joint_path_command`, `joint_command` streaming, BUSY resends, refusals, reconnects |
//! | [`streaming`] | the point-streaming state machine (IDLE / streaming, 20-point queue, 3.0 s timeout) |
//! | [`trajectory`] | a ROS-free joint trajectory, joint-name mapping, `joint_path_command` validation |
//! | [`trajectory_action`] | the FollowJointTrajectory goal rules of industrial_robot_client |
//!
//! Depends on [`wire`](super::wire) (and the ROS-free core: kinematics, the status rules of
//! `controller`). It never imports [`emulator`](super::emulator) outside its tests: the
//! driver must not know whether a real controller or the stand-in answers.

pub mod client;
pub mod groups;
pub mod link;
pub mod motoman;
pub mod streaming;
pub mod trajectory;
pub mod trajectory_action;

/// A setting that must be a positive (finite, > 0) number; `field` is its name.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("{field} = {value} must be a positive number")]
pub struct NotPositive {
    pub field: &'static str,
    pub value: f64,
}
