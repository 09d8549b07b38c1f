//! actionlib's goal bookkeeping as the action server keeps it: `GoalStatus` states, `GoalID`,
//! the status list's entries, results and control_msgs' error codes.

/// `actionlib_msgs/GoalStatus` states (values as the message defines them).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GoalState {
    Pending = 0,
    Active = 1,
    Preempted = 2,
    Succeeded = 3,
    Aborted = 4,
    Rejected = 5,
    Preempting = 6,
    Recalling = 7,
    Recalled = 8,
}

impl GoalState {
    /// The `uint8 status` value on the wire.
    pub fn code(self) -> u8 {
        self as u8
    }
    /// PREEMPTED, SUCCEEDED, ABORTED, REJECTED, RECALLED: nothing more will happen to the goal.
    pub fn is_terminal(self) -> bool {
        matches!(
            self,
            GoalState::Preempted
                | GoalState::Succeeded
                | GoalState::Aborted
                | GoalState::Rejected
                | GoalState::Recalled
        )
    }
}

/// `control_msgs/FollowJointTrajectoryResult` error codes (control_msgs 1.5).
pub mod error_code {
    pub const SUCCESSFUL: i32 = 0;
    pub const INVALID_GOAL: i32 = -1;
    pub const INVALID_JOINTS: i32 = -2;
    pub const OLD_HEADER_TIMESTAMP: i32 = -3;
    pub const PATH_TOLERANCE_VIOLATED: i32 = -4;
    pub const GOAL_TOLERANCE_VIOLATED: i32 = -5;
}

/// `actionlib_msgs/GoalID`: the client's id and its stamp (ns since the epoch; 0 = none).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GoalId {
    pub id: String,
    pub stamp_ns: i64,
}

/// `actionlib_msgs/GoalStatus`: one goal in the status list.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalStatus {
    pub goal_id: GoalId,
    pub state: GoalState,
    pub text: String,
}

/// A goal that reached a terminal state: publish it on `result`.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalResult {
    pub status: GoalStatus,
    /// One of [`error_code`].
    pub error_code: i32,
    pub error_string: String,
}
