//! `/diagnostics` (diagnostic_msgs/DiagnosticArray) at 1 Hz, as ros-industrial drivers
//! publish it: one `DiagnosticStatus` per thing watched, named `<node>: <what>`, its
//! `hardware_id` the controller's address, its values as key/value strings.
//!
//! - the driver ([`link_status`], [`controller_status`]): the motion link (up, the stream
//!   state) and the state link (the age of the last state message), and the controller's
//!   ROBOT_STATUS fields as `robot_status` carries them;
//! - the trajectory node ([`tracker_status`]): the mode, the last `~status` (code, message),
//!   the tracking error, the clearance and the last halt of the clearance guard.
//!
//! The builders are plain message values (tested without a master); [`spawn`] publishes what a
//! closure gives, once a second, until rosrust shuts down.

use std::time::Duration;

use rosrust_msg::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use rosrust_msg::industrial_msgs::{RobotMode, RobotStatus, TriState};

/// The topic (absolute, as every ROS tool reads it).
pub const TOPIC: &str = "/diagnostics";
/// How often the array is published (s).
pub const PERIOD_S: f64 = 1.0;
/// State messages older than this (s) make the state link STALE: MotoROS sends ROBOT_STATUS at
/// 10 Hz and JOINT_FEEDBACK faster.
pub const STATE_STALE_S: f64 = 1.0;

/// The levels (diagnostic_msgs/DiagnosticStatus), as `u8`.
pub const OK: u8 = DiagnosticStatus::OK as u8;
pub const WARN: u8 = DiagnosticStatus::WARN as u8;
pub const ERROR: u8 = DiagnosticStatus::ERROR as u8;
pub const STALE: u8 = DiagnosticStatus::STALE as u8;

fn kv(key: &str, value: String) -> KeyValue {
    KeyValue { key: key.to_string(), value }
}

fn status(name: String, hardware_id: &str, level: u8, message: String, values: Vec<KeyValue>) -> DiagnosticStatus {
    DiagnosticStatus { level: level as i8, name, message, hardware_id: hardware_id.to_string(), values }
}

/// The driver's links: the motion link (`motion_up`, `stream`: what it is doing) and the state
/// link (`state_age_s`: seconds since the last state message, None before the first).
pub fn link_status(
    node: &str,
    peer: &str,
    motion_up: bool,
    stream: &str,
    state_age_s: Option<f64>,
) -> DiagnosticStatus {
    let state_fresh = state_age_s.is_some_and(|a| a <= STATE_STALE_S);
    let (level, message) = match (motion_up, state_fresh) {
        (true, true) => (OK, "motion and state links up".to_string()),
        (false, true) => (WARN, "motion link down (connected at the next command)".to_string()),
        (_, false) => (
            STALE,
            match state_age_s {
                Some(a) => format!("state link: no state message for {a:.1} s"),
                None => "state link: no state message yet".to_string(),
            },
        ),
    };
    let values = vec![
        kv("controller", peer.to_string()),
        kv("motion link", if motion_up { "up" } else { "down" }.to_string()),
        kv("motion", stream.to_string()),
        kv("state link", if state_fresh { "up" } else { "stale" }.to_string()),
        kv("last state message age (s)", state_age_s.map(|a| format!("{a:.3}")).unwrap_or_else(|| "none".into())),
    ];
    status(format!("{node}: links"), peer, level, message, values)
}

fn tri_text(t: &TriState) -> String {
    match i32::from(t.val) {
        v if v == i32::from(TriState::TRUE) => "true".into(),
        v if v == i32::from(TriState::FALSE) => "false".into(),
        v if v == i32::from(TriState::UNKNOWN) => "unknown".into(),
        v => format!("invalid ({v})"),
    }
}

fn is_true(t: &TriState) -> bool {
    i32::from(t.val) == i32::from(TriState::TRUE)
}

fn mode_text(m: &RobotMode) -> String {
    match i32::from(m.val) {
        v if v == i32::from(RobotMode::MANUAL) => "manual".into(),
        v if v == i32::from(RobotMode::AUTO) => "auto".into(),
        _ => "unknown".into(),
    }
}

/// The controller's state: the `robot_status` fields (None: none received yet).
pub fn controller_status(node: &str, peer: &str, robot: Option<&RobotStatus>) -> DiagnosticStatus {
    let Some(r) = robot else {
        return status(format!("{node}: controller"), peer, STALE, "no ROBOT_STATUS yet".into(), Vec::new());
    };
    let (level, message) = if is_true(&r.in_error) {
        (ERROR, format!("in error (alarm {})", r.error_code))
    } else if is_true(&r.e_stopped) {
        (ERROR, "e-stopped".to_string())
    } else if !is_true(&r.drives_powered) {
        (WARN, "drives off".to_string())
    } else if !is_true(&r.motion_possible) {
        (WARN, "motion not possible".to_string())
    } else if is_true(&r.in_motion) {
        (OK, "in motion".to_string())
    } else {
        (OK, "ready".to_string())
    };
    let values = vec![
        kv("mode", mode_text(&r.mode)),
        kv("e_stopped", tri_text(&r.e_stopped)),
        kv("drives_powered", tri_text(&r.drives_powered)),
        kv("motion_possible", tri_text(&r.motion_possible)),
        kv("in_motion", tri_text(&r.in_motion)),
        kv("in_error", tri_text(&r.in_error)),
        kv("error_code", r.error_code.to_string()),
    ];
    status(format!("{node}: controller"), peer, level, message, values)
}

/// The tracker's health, as the trajectory node last published it.
#[derive(Clone, Debug, Default)]
pub struct TrackerHealth {
    /// `~mode` (streaming, trajectory, position).
    pub mode: String,
    /// The last `~status`: its code's name and value, and message (None before the first).
    pub status: Option<(String, u8, String)>,
    /// True when that status ends or stops the run by a fault (the STOPPED_* codes).
    pub stopped: bool,
    /// The last `~tracking_error` position norm (m).
    pub tracking_error_m: Option<f64>,
    /// The guard's clearance of the last command (m).
    pub clearance_m: Option<f64>,
    /// The last halt of the clearance guard (its text) and how many there were.
    pub last_halt: Option<String>,
    pub halts: u64,
}

/// The tracker's status: ERROR when the run was stopped by a fault, WARN while the guard or
/// the singularity rule holds or slows the arm (the status code says), OK otherwise.
pub fn tracker_status(node: &str, h: &TrackerHealth) -> DiagnosticStatus {
    let (level, message) = match &h.status {
        None => (OK, "waiting for the first ~status".to_string()),
        Some((_, _, m)) if h.stopped => (ERROR, m.clone()),
        Some((name, code, m)) if (1..=7).contains(code) => (WARN, format!("{name}: {m}")),
        Some((_, _, m)) => (OK, m.clone()),
    };
    let mm = |v: Option<f64>| v.map(|v| format!("{:.3}", v * 1e3)).unwrap_or_else(|| "none".into());
    let values = vec![
        kv("mode", h.mode.clone()),
        kv("status", h.status.as_ref().map(|s| format!("{} ({})", s.0, s.1)).unwrap_or_else(|| "none".into())),
        kv("tracking error (mm)", mm(h.tracking_error_m)),
        kv("clearance (mm)", mm(h.clearance_m)),
        kv("halts", h.halts.to_string()),
        kv("last halt", h.last_halt.clone().unwrap_or_else(|| "none".into())),
    ];
    status(format!("{node}: tracker"), "", level, message, values)
}

/// Publishes `statuses()` on [`TOPIC`] every [`PERIOD_S`] until rosrust shuts down.
pub fn spawn<F>(statuses: F) -> Result<(), String>
where
    F: Fn() -> Vec<DiagnosticStatus> + Send + 'static,
{
    let publisher =
        rosrust::publish::<DiagnosticArray>(TOPIC, 10).map_err(|e| format!("cannot advertise {TOPIC}: {e}"))?;
    std::thread::Builder::new()
        .name("diagnostics".into())
        .spawn(move || {
            while rosrust::is_ok() {
                let mut array = DiagnosticArray { status: statuses(), ..Default::default() };
                array.header.stamp = rosrust::now();
                if let Err(e) = publisher.send(array) {
                    rosrust::ros_warn!("cannot publish {TOPIC}: {e}");
                }
                std::thread::sleep(Duration::from_secs_f64(PERIOD_S));
            }
        })
        .map(|_| ())
        .map_err(|e| format!("cannot start the diagnostics thread: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(v: i8) -> TriState {
        TriState { val: v }
    }

    fn value<'a>(s: &'a DiagnosticStatus, key: &str) -> &'a str {
        &s.values.iter().find(|k| k.key == key).unwrap_or_else(|| panic!("no {key}")).value
    }

    #[test]
    fn links() {
        let s = link_status("drv", "10.0.0.2:50240", true, "streaming", Some(0.05));
        assert_eq!((s.level as u8, s.name.as_str()), (OK, "drv: links"));
        assert_eq!(s.hardware_id, "10.0.0.2:50240");
        assert_eq!(value(&s, "motion"), "streaming");
        assert_eq!(link_status("drv", "p", false, "idle", Some(0.05)).level as u8, WARN);
        let stale = link_status("drv", "p", true, "idle", Some(2.5));
        assert_eq!(stale.level as u8, STALE);
        assert_eq!(stale.message, "state link: no state message for 2.5 s");
        assert_eq!(link_status("drv", "p", true, "idle", None).message, "state link: no state message yet");
    }

    #[test]
    fn controller() {
        let mut r = RobotStatus {
            mode: RobotMode { val: RobotMode::AUTO },
            e_stopped: tri(TriState::FALSE),
            drives_powered: tri(TriState::TRUE),
            motion_possible: tri(TriState::TRUE),
            in_motion: tri(TriState::FALSE),
            in_error: tri(TriState::FALSE),
            error_code: 0,
            ..Default::default()
        };
        let s = controller_status("drv", "p", Some(&r));
        assert_eq!((s.level as u8, s.message.as_str()), (OK, "ready"));
        assert_eq!(value(&s, "mode"), "auto");
        assert_eq!(value(&s, "drives_powered"), "true");
        r.in_error = tri(TriState::TRUE);
        r.error_code = 5012;
        let s = controller_status("drv", "p", Some(&r));
        assert_eq!((s.level as u8, s.message.as_str()), (ERROR, "in error (alarm 5012)"));
        assert_eq!(value(&s, "error_code"), "5012");
        r.in_error = tri(TriState::FALSE);
        r.drives_powered = tri(TriState::FALSE);
        assert_eq!(controller_status("drv", "p", Some(&r)).message, "drives off");
        r.drives_powered = tri(5);
        assert_eq!(value(&controller_status("drv", "p", Some(&r)), "drives_powered"), "invalid (5)");
        assert_eq!(controller_status("drv", "p", None).level as u8, STALE);
    }

    #[test]
    fn tracker() {
        let mut h = TrackerHealth { mode: "streaming".into(), ..Default::default() };
        assert_eq!(tracker_status("t", &h).level as u8, OK);
        h.status = Some(("NO_WARNING".into(), 0, "NO_WARNING".into()));
        h.tracking_error_m = Some(0.00042);
        let s = tracker_status("t", &h);
        assert_eq!((s.level as u8, s.name.as_str()), (OK, "t: tracker"));
        assert_eq!(value(&s, "tracking error (mm)"), "0.420");
        h.status = Some(("HALT_FOR_COLLISION".into(), 4, "halted for collision: link `forearm`".into()));
        h.last_halt = Some("halted for collision: link `forearm`".into());
        h.halts = 1;
        let s = tracker_status("t", &h);
        assert_eq!(s.level as u8, WARN);
        assert_eq!(value(&s, "last halt"), "halted for collision: link `forearm`");
        h.stopped = true;
        h.status = Some(("STOPPED_ERROR".into(), 21, "robot_status in_error".into()));
        assert_eq!(tracker_status("t", &h).level as u8, ERROR);
    }
}
