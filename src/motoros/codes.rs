//! Firmware result codes and the outcome of one command.
//!
//! MotoROS answers a motion command with a result and a subcode; the codes below are the
//! subcodes of the invalid-data result the point-streaming rules produce. The mock raises
//! them as `robot_status.error_code` with `in_error` true (cleared by `robot_enable`).

use std::fmt;

/// "Trajectory start position doesn't match current robot position" (start point off by more
/// than 30 pulses on some axis).
pub const START_POSITION_MISMATCH: i32 = 3011;
/// A point's velocity is above an axis' maximum speed.
pub const VELOCITY_LIMIT: i32 = 3013;
/// A required field (positions, velocities, time) is missing.
pub const MISSING_FIELDS: i32 = 3015;
/// A point's time is at or above [`MAX_TIME_FROM_START_S`].
pub const INVALID_TIME: i32 = 3016;
/// The firmware refuses points whose time_from_start is this large or larger (s): 4 hours.
pub const MAX_TIME_FROM_START_S: f64 = 14400.0;

/// What became of one command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReportKind {
    /// Taken: queued, streaming started, trajectory started, or a stop carried out.
    Accepted,
    /// Motion was stopped because of this command (empty message, overflow, splicing, time order).
    Stopped,
    /// Refused; the robot state is unchanged except for `code` (non-zero: raised as an error).
    Rejected,
    /// Lost on purpose (fault injection: dropped commands).
    Dropped,
}

/// The outcome of one command: published by the mock on `~command_result` and logged.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    pub kind: ReportKind,
    /// Firmware code raised in `robot_status.error_code` (0: none).
    pub code: i32,
    pub message: String,
}

impl Report {
    pub fn accepted(message: impl Into<String>) -> Report {
        Report { kind: ReportKind::Accepted, code: 0, message: message.into() }
    }
    pub fn stopped(message: impl Into<String>) -> Report {
        Report { kind: ReportKind::Stopped, code: 0, message: message.into() }
    }
    pub fn rejected(message: impl Into<String>) -> Report {
        Report { kind: ReportKind::Rejected, code: 0, message: message.into() }
    }
    pub fn error(code: i32, message: impl Into<String>) -> Report {
        Report { kind: ReportKind::Rejected, code, message: message.into() }
    }
    pub fn dropped() -> Report {
        Report { kind: ReportKind::Dropped, code: 0, message: "dropped (fault injection)".into() }
    }
    pub fn is_accepted(&self) -> bool {
        self.kind == ReportKind::Accepted
    }
}

impl fmt::Display for Report {
    /// `ACCEPTED: text`, `STOPPED: text`, `REJECTED: text`, `REJECTED 3011: text`, `DROPPED: text`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let kind = match self.kind {
            ReportKind::Accepted => "ACCEPTED",
            ReportKind::Stopped => "STOPPED",
            ReportKind::Rejected => "REJECTED",
            ReportKind::Dropped => "DROPPED",
        };
        if self.code != 0 {
            write!(f, "{kind} {}: {}", self.code, self.message)
        } else {
            write!(f, "{kind}: {}", self.message)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_kind_and_code() {
        assert_eq!(Report::error(3011, "off").to_string(), "REJECTED 3011: off");
        assert_eq!(Report::stopped("empty").to_string(), "STOPPED: empty");
        assert!(Report::accepted("ok").is_accepted());
        assert!(!Report::rejected("no").is_accepted());
    }
}
