//! What a session cycle reports: the status message and report, the loop's diagnostics.

use super::*;

/// The text of a `~status` message, formatted by the caller (no allocation in the session).
#[derive(Clone, Copy, Debug)]
pub enum StatusMessage<'a> {
    /// The code's name.
    Name(StatusCode),
    /// `NAME (joint <joint>)`: the joint that limits the velocity scale.
    Joint(StatusCode, &'a str),
    /// `NAME: <the guard's verdict>` (DECELERATE_FOR_COLLISION, HALT_FOR_COLLISION).
    Guard(StatusCode, &'a GuardStep),
    /// A given text (a stop's reason, "goal reached").
    Text(&'a str),
}

impl fmt::Display for StatusMessage<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StatusMessage::Name(code) => f.write_str(code.name()),
            StatusMessage::Joint(code, joint) => write!(f, "{} (joint {joint})", code.name()),
            StatusMessage::Guard(code, g) => write!(f, "{}: {g}", code.name()),
            StatusMessage::Text(text) => f.write_str(text),
        }
    }
}

/// One `~status` message (motomini_dik/TrackingStatus without its header).
#[derive(Clone, Copy, Debug)]
pub struct StatusReport<'a> {
    pub code: StatusCode,
    pub message: StatusMessage<'a>,
    pub velocity_scale: f64,
    pub min_singular_value: f64,
    pub damping: f64,
    /// Delay in use (s).
    pub latency_used_s: f64,
    /// The online estimate (s), if any.
    pub latency_estimate_s: Option<f64>,
    pub limiting_joint: Option<usize>,
    /// The guard's whole-arm clearance of the command (m; NaN without one).
    pub clearance_m: f64,
}

impl<'a> StatusReport<'a> {
    /// The status of a stopped (or finished) stream: velocity scale 0, no singular value,
    /// damping, joint or clearance.
    pub fn stopped(
        code: StatusCode,
        message: StatusMessage<'a>,
        latency_used_s: f64,
        latency_estimate_s: Option<f64>,
    ) -> StatusReport<'a> {
        StatusReport {
            code,
            message,
            velocity_scale: 0.0,
            min_singular_value: f64::NAN,
            damping: f64::NAN,
            latency_used_s,
            latency_estimate_s,
            limiting_joint: None,
            clearance_m: f64::NAN,
        }
    }
}

/// What one cycle leaves to publish, in this order: `status`, then `measured`, then `done`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Diagnostics<'a> {
    /// `~status` of the cycle: the streamed step's, a held fault's, or DONE while the goal is
    /// held; None on the cycle that opened a stream.
    pub status: Option<StatusReport<'a>>,
    /// The command streamed this cycle (None: no point but a start point, or none at all).
    pub cycle: Option<Cycle>,
    /// The arm against the reference (`~tracking_error`, `~desired_pose`) and the arm's
    /// rotation for `~actual_pose`, on a streamed cycle.
    pub measured: Option<(Measured, Matrix3<f64>)>,
    /// DONE "goal reached", on the cycle that reached the goal (after the step's status).
    pub done: Option<StatusReport<'a>>,
}

impl<'a> Diagnostics<'a> {
    pub(super) fn status(status: StatusReport<'a>) -> Diagnostics<'a> {
        Diagnostics { status: Some(status), ..Diagnostics::default() }
    }

    /// The `~status` messages of the cycle, in order.
    pub fn statuses(&self) -> impl Iterator<Item = &StatusReport<'a>> {
        self.status.iter().chain(self.done.iter())
    }
}
