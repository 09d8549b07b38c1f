//! Control groups on the state port: which group's JOINT_FEEDBACK feeds the arm's topics and
//! where the others go, by motoman_driver's `topic_list` (its multi-group mode).
//!
//! A controller with several control groups sends one JOINT_FEEDBACK per group each cycle
//! (groupNo = the group's index) and then a JOINT_FEEDBACK_EX carrying a copy of each
//! (StateServer.c ~132-175; fact sheet §2.7, §4.8). motoman_driver with `topic_list` publishes
//! each JOINT_FEEDBACK on its group's `<ns>/<name>/joint_states` (and `feedback_states`), by
//! its robot_id (joint_feedback_relay_handler.cpp ~88-131, joint_relay_handler.cpp ~56-68).
//! This driver keeps the arm's interface unchanged: group [`ARM_GROUP`] feeds `joint_states`,
//! `feedback_states` and the driver's own feedback; a `topic_list` entry of another group gets
//! that group's JOINT_FEEDBACK on `<ns>/<name>/joint_states`; any other group number is named
//! (throttled) and published nowhere. A JOINT_FEEDBACK_EX is split into its `groups_number`
//! blocks and each block's group checked the same way; its data is not published again: the
//! same cycle's per-group JOINT_FEEDBACK messages carried it already.

use super::link::REPEAT_LOG_PERIOD_S;
use crate::motoros::wire::simple_message::{JointFeedback, JointFeedbackEx, FEEDBACK_EX_GROUPS, WIRE_JOINTS};

/// The arm's control group: the MotoMINI's YRC1000micro has it alone, as group 0.
pub const ARM_GROUP: i32 = 0;

/// One `topic_list` entry (motoman_driver's multi-group parameter): a control group, the
/// topic namespace and name it is published under, and its joint names in controller order.
#[derive(Clone, Debug, PartialEq, Eq, serde::Deserialize)]
pub struct GroupTopic {
    pub name: String,
    pub ns: String,
    pub group: i32,
    pub joints: Vec<String>,
}

impl GroupTopic {
    /// `<ns>/<name>/joint_states`, as motoman_driver names it (joint_relay_handler.cpp ~65).
    pub fn joint_states_topic(&self) -> String {
        format!("{}/{}/joint_states", self.ns, self.name)
    }
}

/// Where one JOINT_FEEDBACK goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Route {
    /// The arm's group: `joint_states`, `feedback_states`, the driver.
    Arm,
    /// [`GroupMap::others`]`[k]`: its own `joint_states`.
    Other(usize),
    /// A group `topic_list` does not name: published nowhere.
    Unconfigured { group: i32 },
}

/// A `topic_list` the driver refuses; each names the entry, the field and the value.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum GroupMapError {
    #[error("topic_list[{index}].group = {group} must be a control group 0..={max}", max = FEEDBACK_EX_GROUPS - 1)]
    Group { index: usize, group: i32 },
    #[error("topic_list[{index}].group = {group} is listed twice (first at topic_list[{first}])")]
    Repeated { index: usize, group: i32, first: usize },
    #[error("topic_list[{index}].{field} = {value:?} must not be empty")]
    Empty { index: usize, field: &'static str, value: String },
    #[error("topic_list[{index}].joints has {count} names: 1..={max} expected (JOINT_FEEDBACK carries {max})", max = WIRE_JOINTS)]
    JointCount { index: usize, count: usize },
    #[error(
        "topic_list[{index}].joints = {joints:?} must be controller_joint_names {arm:?}: group {ARM_GROUP} is the arm"
    )]
    ArmJoints { index: usize, joints: Vec<String>, arm: Vec<String> },
}

/// The groups `topic_list` configures besides the arm's.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GroupMap {
    others: Vec<GroupTopic>,
}

impl GroupMap {
    /// The arm's group alone (no `topic_list`).
    pub fn arm_only() -> GroupMap {
        GroupMap::default()
    }

    /// From `topic_list`: every entry's group 0..=3 and listed once, its name and joints set;
    /// an entry for [`ARM_GROUP`] must list `arm_joints` (`controller_joint_names`), whose
    /// topics stay `joint_states` and `feedback_states`.
    pub fn new(arm_joints: &[String], topics: Vec<GroupTopic>) -> Result<GroupMap, GroupMapError> {
        for (index, t) in topics.iter().enumerate() {
            if !(0..FEEDBACK_EX_GROUPS as i32).contains(&t.group) {
                return Err(GroupMapError::Group { index, group: t.group });
            }
            if let Some(first) = topics[..index].iter().position(|o| o.group == t.group) {
                return Err(GroupMapError::Repeated { index, group: t.group, first });
            }
            if t.name.trim().is_empty() {
                return Err(GroupMapError::Empty { index, field: "name", value: t.name.clone() });
            }
            if let Some(bad) = t.joints.iter().find(|j| j.trim().is_empty()) {
                return Err(GroupMapError::Empty { index, field: "joints[]", value: bad.clone() });
            }
            if !(1..=WIRE_JOINTS).contains(&t.joints.len()) {
                return Err(GroupMapError::JointCount { index, count: t.joints.len() });
            }
            if t.group == ARM_GROUP && t.joints != arm_joints {
                return Err(GroupMapError::ArmJoints { index, joints: t.joints.clone(), arm: arm_joints.to_vec() });
            }
        }
        Ok(GroupMap { others: topics.into_iter().filter(|t| t.group != ARM_GROUP).collect() })
    }

    /// The configured groups other than the arm's, in `topic_list` order.
    pub fn others(&self) -> &[GroupTopic] {
        &self.others
    }

    /// Where a JOINT_FEEDBACK of group `robot_id` goes.
    pub fn route(&self, robot_id: i32) -> Route {
        if robot_id == ARM_GROUP {
            return Route::Arm;
        }
        match self.others.iter().position(|t| t.group == robot_id) {
            Some(k) => Route::Other(k),
            None => Route::Unconfigured { group: robot_id },
        }
    }

    /// The configured group numbers, the arm's first (for messages).
    pub fn groups(&self) -> Vec<i32> {
        std::iter::once(ARM_GROUP).chain(self.others.iter().map(|t| t.group)).collect()
    }
}

/// Rate limit of the line naming an unconfigured group: a group (or message kind) not seen
/// before is named at once, the same again only after [`REPEAT_LOG_PERIOD_S`], with how many
/// messages it stands for. No allocation: the state reader calls it every cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UnconfiguredLog {
    /// (message type, group, when last named (s), messages since then).
    last: Option<(i32, i32, f64, u64)>,
}

impl UnconfiguredLog {
    pub fn new() -> UnconfiguredLog {
        UnconfiguredLog::default()
    }

    /// Some(messages the line stands for, this one included) when a message of `msg_type` for
    /// unconfigured `group` at `now_s` is to be named; None while held back.
    pub fn admit(&mut self, now_s: f64, msg_type: i32, group: i32) -> Option<u64> {
        match &mut self.last {
            Some((t, g, at, n)) if *t == msg_type && *g == group && now_s - *at < REPEAT_LOG_PERIOD_S => {
                *n += 1;
                None
            }
            Some((t, g, at, n)) if *t == msg_type && *g == group => {
                let count = *n + 1;
                (*at, *n) = (now_s, 0);
                Some(count)
            }
            _ => {
                self.last = Some((msg_type, group, now_s, 0));
                Some(1)
            }
        }
    }
}

/// A JOINT_FEEDBACK_EX whose `groups_number` is outside 1..=4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("JOINT_FEEDBACK_EX groups_number = {groups_number} must be 1..={max}", max = FEEDBACK_EX_GROUPS)]
pub struct GroupsNumberError {
    pub groups_number: i32,
}

/// The blocks of a JOINT_FEEDBACK_EX that carry a group: the first `groups_number` (§2.7).
pub fn feedback_ex_blocks(ex: &JointFeedbackEx) -> Result<&[JointFeedback], GroupsNumberError> {
    match usize::try_from(ex.groups_number) {
        Ok(n @ 1..=FEEDBACK_EX_GROUPS) => Ok(&ex.groups[..n]),
        _ => Err(GroupsNumberError { groups_number: ex.groups_number }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> Vec<String> {
        (1..=6).map(|j| format!("joint_{j}")).collect()
    }

    fn topic(group: i32, name: &str, joints: &[&str]) -> GroupTopic {
        GroupTopic {
            name: name.into(),
            ns: "/motomini".into(),
            group,
            joints: joints.iter().map(|s| s.to_string()).collect(),
        }
    }

    #[test]
    fn without_topic_list_only_group_0_is_the_arm_and_every_other_group_is_named() {
        let m = GroupMap::arm_only();
        assert_eq!(m.route(0), Route::Arm);
        for group in [1, 2, 3, 4, -1, i32::MIN, i32::MAX] {
            assert_eq!(m.route(group), Route::Unconfigured { group }, "group {group}");
        }
        assert_eq!(m.groups(), [0]);
    }

    #[test]
    fn a_listed_external_axis_gets_its_own_topic_and_never_the_arms() {
        let arm_entry = GroupTopic { joints: arm(), ..topic(0, "arm", &[]) };
        let m = GroupMap::new(&arm(), vec![arm_entry, topic(1, "track", &["track_joint"])]).unwrap();
        assert_eq!(
            (m.route(0), m.route(1), m.route(2)),
            (Route::Arm, Route::Other(0), Route::Unconfigured { group: 2 })
        );
        assert_eq!(m.others().len(), 1, "the arm's entry keeps joint_states");
        assert_eq!(m.others()[0].joint_states_topic(), "/motomini/track/joint_states");
        assert_eq!(m.groups(), [0, 1]);
    }

    #[test]
    fn a_bad_topic_list_entry_is_named_by_field_and_value() {
        let arm = arm();
        let cases = [
            (vec![topic(4, "x", &["a"])], GroupMapError::Group { index: 0, group: 4 }),
            (vec![topic(-1, "x", &["a"])], GroupMapError::Group { index: 0, group: -1 }),
            (
                vec![topic(1, "x", &["a"]), topic(1, "y", &["b"])],
                GroupMapError::Repeated { index: 1, group: 1, first: 0 },
            ),
            (vec![topic(1, " ", &["a"])], GroupMapError::Empty { index: 0, field: "name", value: " ".into() }),
            (vec![topic(1, "x", &["a", ""])], GroupMapError::Empty { index: 0, field: "joints[]", value: "".into() }),
            (vec![topic(2, "x", &[])], GroupMapError::JointCount { index: 0, count: 0 }),
            (vec![topic(1, "x", &["a"; 11])], GroupMapError::JointCount { index: 0, count: 11 }),
            (
                vec![topic(0, "arm", &["a"])],
                GroupMapError::ArmJoints { index: 0, joints: vec!["a".into()], arm: arm.clone() },
            ),
        ];
        for (topics, want) in cases {
            let got = GroupMap::new(&arm, topics.clone()).unwrap_err();
            assert_eq!(got, want, "{topics:?}");
            assert!(got.to_string().starts_with("topic_list["), "{got}");
        }
        assert!(GroupMapError::Group { index: 0, group: 4 }.to_string().contains("group = 4"));
    }

    #[test]
    fn an_unconfigured_group_is_named_at_once_then_once_a_period_with_its_count() {
        let mut log = UnconfiguredLog::new();
        assert_eq!(log.admit(0.0, 15, 1), Some(1));
        assert_eq!(log.admit(0.025, 15, 1), None);
        assert_eq!(log.admit(0.05, 15, 1), None);
        assert_eq!(log.admit(REPEAT_LOG_PERIOD_S + 0.01, 15, 1), Some(3), "the two held back and this one");
        assert_eq!(log.admit(REPEAT_LOG_PERIOD_S + 0.02, 15, 2), Some(1), "another group: at once");
        assert_eq!(log.admit(REPEAT_LOG_PERIOD_S + 0.03, 2017, 2), Some(1), "another message type: at once");
    }

    #[test]
    fn a_joint_feedback_ex_is_split_into_its_groups_number_blocks() {
        let mut groups = [JointFeedback::ZERO; FEEDBACK_EX_GROUPS];
        groups[1].robot_id = 1;
        let ex = |n: i32| JointFeedbackEx { groups_number: n, groups };
        let two = ex(2);
        let blocks = feedback_ex_blocks(&two).unwrap();
        assert_eq!(blocks.iter().map(|b| b.robot_id).collect::<Vec<_>>(), [0, 1]);
        assert_eq!(feedback_ex_blocks(&ex(4)).unwrap().len(), 4);
        for n in [0, 5, -1, i32::MAX] {
            assert_eq!(feedback_ex_blocks(&ex(n)), Err(GroupsNumberError { groups_number: n }), "{n}");
        }
    }
}
