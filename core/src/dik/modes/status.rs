//! Status codes of the tracking loop, MoveIt Servo style (`moveit_servo::StatusCode` for 0-6),
//! extended with the phases and stop reasons of this node. The numbers are the constants of
//! `motomini_dik/TrackingStatus`.

/// What limits or stops the loop this cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(i8)]
pub enum StatusCode {
    NoWarning = 0,
    DecelerateForApproachingSingularity = 1,
    HaltForSingularity = 2,
    /// The whole-arm guard ([`crate::dik::guard`]) slows the approach to an obstacle, or lets the
    /// arm move away from inside the margin.
    DecelerateForCollision = 3,
    /// The whole-arm guard holds the arm: the next step would come within the margin.
    HaltForCollision = 4,
    JointBound = 5,
    VelocityLimit = 7,
    Waiting = 10,
    ApproachingStart = 11,
    HoldingGoal = 12,
    Done = 13,
    StoppedStaleState = 20,
    StoppedRobotError = 21,
    StoppedEStop = 22,
    StoppedDrivesOff = 23,
    StoppedShutdown = 24,
    StoppedFault = 25,
    StoppedRefused = 26,
    /// The whole-arm guard held the arm longer than `~collision_halt_timeout_s`, or the path
    /// would take a link within the margin (preflight): streaming stopped.
    StoppedCollision = 27,
}

impl StatusCode {
    /// The message constant.
    pub fn code(self) -> i8 {
        self as i8
    }

    /// True for the codes that mean streaming has been stopped.
    pub fn is_stop(self) -> bool {
        self.code() >= 20
    }

    /// Short name for logs.
    pub fn name(self) -> &'static str {
        match self {
            StatusCode::NoWarning => "NO_WARNING",
            StatusCode::DecelerateForApproachingSingularity => "DECELERATE_FOR_APPROACHING_SINGULARITY",
            StatusCode::HaltForSingularity => "HALT_FOR_SINGULARITY",
            StatusCode::DecelerateForCollision => "DECELERATE_FOR_COLLISION",
            StatusCode::HaltForCollision => "HALT_FOR_COLLISION",
            StatusCode::JointBound => "JOINT_BOUND",
            StatusCode::VelocityLimit => "VELOCITY_LIMIT",
            StatusCode::Waiting => "WAITING",
            StatusCode::ApproachingStart => "APPROACHING_START",
            StatusCode::HoldingGoal => "HOLDING_GOAL",
            StatusCode::Done => "DONE",
            StatusCode::StoppedStaleState => "STOPPED_STALE_STATE",
            StatusCode::StoppedRobotError => "STOPPED_ROBOT_ERROR",
            StatusCode::StoppedEStop => "STOPPED_E_STOP",
            StatusCode::StoppedDrivesOff => "STOPPED_DRIVES_OFF",
            StatusCode::StoppedShutdown => "STOPPED_SHUTDOWN",
            StatusCode::StoppedFault => "STOPPED_FAULT",
            StatusCode::StoppedRefused => "STOPPED_REFUSED",
            StatusCode::StoppedCollision => "STOPPED_COLLISION",
        }
    }
}
