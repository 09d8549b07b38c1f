//! What the driver reports: a command's [`Outcome`], a controller's [`Refusal`], the
//! [`DriverEvent`]s a node publishes or logs, and what one [`Driver::pump`](super::Driver::pump) did.

use crate::motoros::wire::simple_message::ResultCode;

/// The `result` a [`DriverEvent::Interrupted`] is published with on `motion_refused`: not a
/// MotoROS result (those are 0..6) but "no valid reply: the link failed".
pub const LINK_FAULT_RESULT: i32 = -1;

/// What became of a command from ROS.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Taken (queued, started, stopped as asked).
    Accepted(String),
    /// Taken as a stop: the running motion was stopped because of this message.
    Stopped(String),
    /// Refused by the PC-side rules or by the controller; nothing of it was sent / moved.
    Rejected(String),
}

impl Outcome {
    pub fn is_accepted(&self) -> bool {
        matches!(self, Outcome::Accepted(_))
    }
    pub fn message(&self) -> &str {
        match self {
            Outcome::Accepted(m) | Outcome::Stopped(m) | Outcome::Rejected(m) => m,
        }
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Outcome::Accepted(m) => write!(f, "ACCEPTED: {m}"),
            Outcome::Stopped(m) => write!(f, "STOPPED: {m}"),
            Outcome::Rejected(m) => write!(f, "REJECTED: {m}"),
        }
    }
}

/// A request MotoROS answered with a result other than SUCCESS or BUSY.
#[derive(Clone, Debug, PartialEq)]
pub struct Refusal {
    /// What was refused: `joint_command point`, `joint_path_command point`, `START_TRAJ_MODE`, ...
    pub request: String,
    /// The point's sequence number (-1 for a control command).
    pub sequence: i32,
    pub result: ResultCode,
    pub subcode: i32,
    /// [`describe_result`](crate::motoros::wire::simple_message::describe_result): `INVALID (3) / 3011 DATA_START_POS: Trajectory start position ...`.
    pub text: String,
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.sequence >= 0 {
            write!(f, "MotoROS refused {} {}: {}", self.request, self.sequence, self.text)
        } else {
            write!(f, "MotoROS refused {}: {}", self.request, self.text)
        }
    }
}

/// Something the node must publish or log.
#[derive(Clone, Debug, PartialEq)]
pub enum DriverEvent {
    /// A point or command refused by the controller (published on `motion_refused`).
    Refused(Refusal),
    /// The motion link was lost (or could not be made); the text names address and port.
    LinkDown(String),
    /// The motion link is up (again).
    LinkUp(String),
    /// A stream or path ended other than by its last point (timeout, stop, lost link).
    StreamEnded(String),
    /// A link fault (no reply, a bad reply, a lost state or motion link, a status value that
    /// cannot be judged) while a stream or path ran or the arm moved: the motion is over.
    /// Published on `motion_refused` with result [`LINK_FAULT_RESULT`] so that a tracking
    /// node stops at once. `request` and `sequence` name what was running.
    Interrupted { request: String, sequence: i32, text: String },
    /// Worth a log line, no fault: a trajectory's first point answered slowly (the controller
    /// left energy saving), with the time it took.
    Note(String),
    /// A `robot_status` value outside its enum (rate-limited; the text names field and value).
    StatusInvalid(String),
}

/// What one [`Driver::pump`](super::Driver::pump) did.
#[derive(Clone, Debug, PartialEq)]
pub enum Pump {
    /// Nothing to send; call again after about `busy_retry_s`.
    Idle,
    /// A point was accepted (SUCCESS).
    Sent,
    /// MotoROS answered BUSY: resend after `busy_retry_s`.
    Busy,
    /// A point was refused: streaming stopped.
    Refused,
    /// No link: the next reconnect attempt is due at this time (s).
    Disconnected,
}
