//! Control groups beyond the arm (§4.8): group 0 is the arm, every further group an external
//! axis (one linear axis, a track's carriage) that stays at
//! [`FirmwareConfig::external_axis_m`](super::FirmwareConfig::external_axis_m). One state cycle
//! is what MotoROS' `Ros_StateServer_SendState` sends (StateServer.c ~132-175): a JOINT_FEEDBACK
//! per group in group order (groupNo = the group's index, SimpleMessage.c ~51-85), then a
//! JOINT_FEEDBACK_EX carrying a copy of each (only with 2 or more groups, StateServer.c ~167;
//! SimpleMessage.c ~92-117), then ROBOT_STATUS.
//!
//! Motion requests name a group by its number, valid when 0 <= groupNo < `numGroup`
//! (`Ros_Controller_IsValidGroupNo`, Controller.c ~261). The emulator moves only the arm: a
//! trajectory point for an external axis group is answered like one for a group the
//! controller lacks (INVALID 3004; MotoROS would queue it, MotionServer.c ~1114), and its
//! CHECK_QUEUE_CNT counts the queue it never fills (0; MotionServer.c ~640, ~1610).

use super::Firmware;
use crate::motoros::wire::simple_message::{
    valid_fields, Body, JointFeedback, JointFeedbackEx, Message, ResultCode, RobotStatus, FEEDBACK_EX_GROUPS,
    WIRE_JOINTS,
};

/// One state cycle's messages, in MotoROS' order (module doc), without allocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateCycle {
    feedback: [JointFeedback; FEEDBACK_EX_GROUPS],
    groups: usize,
    status: RobotStatus,
}

impl StateCycle {
    /// The per-group JOINT_FEEDBACK bodies, group 0 (the arm) first.
    pub fn feedback(&self) -> &[JointFeedback] {
        &self.feedback[..self.groups]
    }

    /// The JOINT_FEEDBACK_EX MotoROS adds with 2 or more groups: `groups_number` = the group
    /// count, block k = group k's JOINT_FEEDBACK, the other blocks zero (§2.7).
    pub fn feedback_ex(&self) -> Option<JointFeedbackEx> {
        (self.groups >= 2).then(|| {
            let mut groups = [JointFeedback::ZERO; FEEDBACK_EX_GROUPS];
            groups[..self.groups].copy_from_slice(self.feedback());
            JointFeedbackEx { groups_number: self.groups as i32, groups }
        })
    }

    pub fn status(&self) -> &RobotStatus {
        &self.status
    }

    /// Messages in the cycle: one per group, the JOINT_FEEDBACK_EX, ROBOT_STATUS.
    pub fn len(&self) -> usize {
        self.groups + usize::from(self.groups >= 2) + 1
    }

    /// Always false: a cycle holds at least the arm's feedback and the status.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Message `k` of the cycle (0..[`Self::len`]), as a topic message; None past the end.
    pub fn message(&self, k: usize) -> Option<Message> {
        let body = if k < self.groups {
            Body::JointFeedback(self.feedback[k])
        } else if k + 1 < self.len() {
            Body::JointFeedbackEx(self.feedback_ex()?)
        } else if k + 1 == self.len() {
            Body::RobotStatus(self.status)
        } else {
            return None;
        };
        Some(Message::topic(body))
    }
}

impl Firmware {
    /// The control groups the controller has (`numGroup`): the arm and its external axes.
    pub fn control_groups(&self) -> usize {
        self.config.control_groups
    }

    /// Whether `group` names a control group of this controller (Controller.c ~261).
    pub(super) fn valid_group(&self, group: i32) -> bool {
        usize::try_from(group).is_ok_and(|g| g < self.config.control_groups)
    }

    /// JOINT_FEEDBACK of external axis group `group` (1..[`Self::control_groups`]): groupNo
    /// `group`, valid_fields 6, its one axis at `external_axis_m` at speed 0, the rest 0.
    pub fn external_axis_feedback(&self, group: usize) -> JointFeedback {
        let mut positions = [0.0; WIRE_JOINTS];
        positions[0] = self.config.external_axis_m as f32;
        JointFeedback {
            robot_id: group as i32,
            valid_fields: valid_fields::POSITION | valid_fields::VELOCITY,
            time_s: 0.0,
            positions,
            velocities: [0.0; WIRE_JOINTS],
            accelerations: [0.0; WIRE_JOINTS],
        }
    }

    /// One state cycle (§4.8): the arm's JOINT_FEEDBACK and ROBOT_STATUS of
    /// [`Firmware::state`], each external axis' JOINT_FEEDBACK, and the JOINT_FEEDBACK_EX with
    /// 2 or more groups. None while stale state is injected.
    pub fn state_cycle(&mut self, now_s: f64) -> Option<StateCycle> {
        let (arm, status) = self.state(now_s)?;
        let mut feedback = [JointFeedback::ZERO; FEEDBACK_EX_GROUPS];
        feedback[0] = arm;
        for (g, fb) in feedback.iter_mut().enumerate().take(self.config.control_groups).skip(1) {
            *fb = self.external_axis_feedback(g);
        }
        Some(StateCycle { feedback, groups: self.config.control_groups, status })
    }

    /// CHECK_QUEUE_CNT's (result, subcode) for `group` other than the arm's: the external axis'
    /// queue, always empty (SUCCESS, 0), or FAILURE -1 for a group the controller lacks
    /// (`Ros_MotionServer_GetQueueCnt`, MotionServer.c ~1610-1617).
    pub(super) fn external_queue_count(&self, group: i32) -> (ResultCode, i32) {
        if self.valid_group(group) {
            (ResultCode::SUCCESS, 0)
        } else {
            (ResultCode::FAILURE, -1)
        }
    }
}

#[cfg(test)]
#[path = "groups_tests.rs"]
mod tests;
