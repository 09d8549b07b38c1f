//! What the controller's status and rules mean for motion, for both sides of the link: the
//! PC-side driver (`motoros::driver`) and the DIK loop's modes (`dik`) import it; it imports
//! nothing of the crate.
//!
//! - [`robot_status_fault`]: the one rule on `robot_status` values (which TriState values
//!   leave the arm's state judgeable);
//! - [`PATH_START_TOLERANCE_RAD`]: how close a trajectory's first point must be to where the
//!   arm is (motoman_driver's check).

/// motoman_driver's check of a trajectory's first point against `joint_states` (rad).
pub const PATH_START_TOLERANCE_RAD: f64 = 1e-4;

/// A `robot_status` TriState field with a value the safety rules cannot use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StatusFault {
    /// `e_stopped`, `in_error`, `drives_powered`, `motion_possible` or `in_motion`.
    pub field: &'static str,
    pub value: i32,
}

impl std::fmt::Display for StatusFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let expected = if self.field == "in_motion" { "0, 1 or -1 (UNKNOWN)" } else { "0 or 1" };
        let name = if self.value == -1 { " (UNKNOWN)" } else { "" };
        write!(f, "{} = {}{name}, expected {expected}: the arm's state cannot be judged safe", self.field, self.value)
    }
}

/// The one rule on `robot_status` values, for every mode and for the driver (TriState:
/// -1 UNKNOWN, 0 FALSE, 1 TRUE; MotoROS sends only 0 and 1 for these, fact sheet §5):
/// `e_stopped`, `in_error`, `drives_powered` and `motion_possible` are needed to judge the
/// arm safe, so anything but 0 or 1 there (UNKNOWN, or a value outside the enum such as 7) is
/// unsafe; `in_motion` may be UNKNOWN (MotoROS sends -1 when its queue lock fails, and the
/// action server reads it as not moving), any other value outside the enum is unsafe.
/// Returns the first unusable field in that order.
pub fn robot_status_fault(
    e_stopped: i32,
    in_error: i32,
    drives_powered: i32,
    motion_possible: i32,
    in_motion: i32,
) -> Option<StatusFault> {
    let needed = [
        ("e_stopped", e_stopped),
        ("in_error", in_error),
        ("drives_powered", drives_powered),
        ("motion_possible", motion_possible),
    ];
    if let Some((field, value)) = needed.into_iter().find(|(_, v)| !(*v == 0 || *v == 1)) {
        return Some(StatusFault { field, value });
    }
    (!(-1..=1).contains(&in_motion)).then_some(StatusFault { field: "in_motion", value: in_motion })
}
