//! The control port (ours, not MotoROS's): one text command per line, one reply line each
//! (the protocol table is in the [server](super) module's doc), and the `status` line.

use std::io::{self, Read, Write};
use std::net::TcpStream;
use std::sync::atomic::Ordering;

use super::requests::is_timeout;
use super::shared::Shared;
use super::MAX_CONTROL_LINE;
use crate::motoros::emulator::firmware::{Firmware, ReplyMode, StatusField, MAX_START_TRAJ_MODE_S};
use crate::motoros::wire::simple_message::io_address;

/// A control-port connection: lines in, one reply line each.
pub(super) fn serve_control(shared: &Shared, mut stream: TcpStream) {
    let mut line: Vec<u8> = Vec::with_capacity(MAX_CONTROL_LINE);
    let mut overlong = false;
    let mut chunk = [0u8; 512];
    while !shared.stopping() {
        let n = match stream.read(&mut chunk) {
            Ok(0) => return,
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted || is_timeout(&e) => continue,
            Err(_) => return,
        };
        for &b in &chunk[..n] {
            if b != b'\n' {
                if line.len() < MAX_CONTROL_LINE {
                    line.push(b);
                } else {
                    overlong = true;
                }
                continue;
            }
            let reply = if overlong {
                format!("error line longer than {MAX_CONTROL_LINE} bytes")
            } else {
                match std::str::from_utf8(&line) {
                    Ok(text) if text.trim().is_empty() => String::new(),
                    Ok(text) => control_command(shared, text.trim()),
                    Err(_) => "error not UTF-8 text".to_string(),
                }
            };
            line.clear();
            overlong = false;
            if reply.is_empty() {
                continue;
            }
            if (&stream).write_all(format!("{reply}\n").as_bytes()).is_err() {
                return;
            }
        }
    }
}

const HELP: &str = "ok commands: estop on|off, alarm <code>, hold on|off, remote on|off, play on|off, \
servo on|off, energy-saving on|off, stale <seconds>, offset <rad>, drop, enable-delay <seconds>, init-ros missing|present, \
cable pull|plug, reply bad-header|none|normal, accept-close on|off, wire-status <field> <int32>|clear, reject-increment, \
io-api-error on|off, status, help";

fn on_off(arg: Option<&str>) -> Result<bool, String> {
    match arg {
        Some("on") => Ok(true),
        Some("off") => Ok(false),
        Some(other) => Err(format!("expected on or off, got '{other}'")),
        None => Err("expected on or off".to_string()),
    }
}

/// One of two words (`a` or `b`): true for `a`.
fn one_of(arg: Option<&str>, a: &str, b: &str) -> Result<bool, String> {
    match arg {
        Some(w) if w == a => Ok(true),
        Some(w) if w == b => Ok(false),
        Some(other) => Err(format!("expected {a} or {b}, got '{other}'")),
        None => Err(format!("expected {a} or {b}")),
    }
}

/// One control command; the reply line (without the newline).
fn control_command(shared: &Shared, text: &str) -> String {
    let mut words = text.split_whitespace();
    let cmd = words.next().unwrap_or("").to_ascii_lowercase();
    let arg = words.next();
    let arg2 = words.next();
    if words.next().is_some() || (arg2.is_some() && cmd != "wire-status") {
        return format!("error too many arguments for '{cmd}' (try help)");
    }
    let arg_lower = arg.map(|a| a.to_ascii_lowercase());
    let arg_lc = arg_lower.as_deref();
    match cmd.as_str() {
        "estop" => switch_command(shared, Firmware::set_estop, "estop", arg_lc),
        "hold" => switch_command(shared, Firmware::set_hold, "hold", arg_lc),
        "energy-saving" => switch_command(shared, Firmware::set_energy_saving, "energy-saving", arg_lc),
        "remote" => switch_command(shared, Firmware::set_remote, "remote", arg_lc),
        "play" => switch_command(shared, Firmware::set_play, "play", arg_lc),
        "servo" => switch_command(shared, Firmware::set_servo_power, "servo", arg_lc),
        "io-api-error" => switch_command(shared, Firmware::set_io_api_error, "io-api-error", arg_lc),
        "alarm" => alarm_command(shared, arg),
        "stale" => stale_command(shared, arg),
        "offset" => offset_command(shared, arg),
        "enable-delay" => enable_delay_command(shared, arg),
        "init-ros" => init_ros_command(shared, arg_lc),
        "cable" => cable_command(shared, arg_lc),
        "reply" => reply_command(shared, arg, arg_lc),
        "accept-close" => accept_close_command(shared, arg_lc),
        "wire-status" => wire_status_command(shared, arg_lc, arg2),
        "drop" if arg.is_none() => drop_command(shared),
        "reject-increment" if arg.is_none() => reject_increment_command(shared),
        "status" if arg.is_none() => status_line(shared, &shared.fw()),
        "help" if arg.is_none() => HELP.to_string(),
        "drop" | "status" | "help" | "reject-increment" => format!("error '{cmd}' takes no argument"),
        _ => format!("error unknown command '{cmd}' (try help)"),
    }
}

/// An operator switch (`estop`, `hold`, `remote`, `play`, `servo`): `on` / `off` through `set`.
fn switch_command(shared: &Shared, set: fn(&mut Firmware, f64, bool), what: &str, arg: Option<&str>) -> String {
    match on_off(arg) {
        Ok(on) => {
            {
                let mut fw = shared.fw();
                set(&mut fw, shared.clock.now_s(), on);
            }
            let state = if on { "on" } else { "off" };
            shared.log(&format!("fault: {what} {state} (control port)"));
            format!("ok {what} {state}")
        }
        Err(e) => format!("error {what}: {e}"),
    }
}

/// `alarm <code>`.
fn alarm_command(shared: &Shared, arg: Option<&str>) -> String {
    match arg.map(str::parse::<i32>) {
        Some(Ok(code)) => {
            {
                let mut fw = shared.fw();
                fw.raise_alarm(shared.clock.now_s(), code);
            }
            shared.log(&format!("fault: alarm {code} (control port)"));
            format!("ok alarm {code}")
        }
        Some(Err(_)) => format!("error alarm: '{}' is not an int32 code", arg.unwrap_or("")),
        None => "error alarm: expected a code".to_string(),
    }
}

/// `stale <seconds>`.
fn stale_command(shared: &Shared, arg: Option<&str>) -> String {
    match arg.map(str::parse::<f64>) {
        Some(Ok(s)) if s.is_finite() && s > 0.0 && s <= 3600.0 => {
            {
                let mut fw = shared.fw();
                fw.inject_stale_state(shared.clock.now_s(), s);
            }
            shared.log(&format!("fault: no state for {s} s (control port)"));
            format!("ok stale {s}")
        }
        Some(_) => format!("error stale: '{}' must be seconds in (0, 3600]", arg.unwrap_or("")),
        None => "error stale: expected seconds".to_string(),
    }
}

/// `offset <rad>`: joint 1's feedback offset.
fn offset_command(shared: &Shared, arg: Option<&str>) -> String {
    match arg.map(str::parse::<f64>) {
        Some(Ok(x)) => {
            let set = shared.fw().set_feedback_offset(crate::kinematics::JointVector::new(x, 0.0, 0.0, 0.0, 0.0, 0.0));
            match set {
                Ok(()) => {
                    shared.log(&format!("fault: joint 1 feedback {x} rad off the commanded position (control port)"));
                    format!("ok offset {x}")
                }
                Err(e) => format!("error offset: {e}"),
            }
        }
        _ => format!("error offset: '{}' must be radians (joint 1's feedback offset)", arg.unwrap_or("")),
    }
}

/// `enable-delay <seconds>`: how long START_TRAJ_MODE takes.
fn enable_delay_command(shared: &Shared, arg: Option<&str>) -> String {
    match arg.map(str::parse::<f64>) {
        Some(Ok(s)) => match shared.fw().set_start_traj_mode_s(s) {
            Ok(()) => {
                shared.log(&format!("fault: START_TRAJ_MODE takes {s} s (control port)"));
                format!("ok enable-delay {s}")
            }
            Err(e) => format!("error enable-delay: {e}"),
        },
        _ => format!("error enable-delay: '{}' must be seconds in [0, {}]", arg.unwrap_or(""), MAX_START_TRAJ_MODE_S),
    }
}

/// `init-ros missing|present`.
fn init_ros_command(shared: &Shared, arg: Option<&str>) -> String {
    match one_of(arg, "present", "missing") {
        Ok(present) => {
            shared.fw().set_init_ros_job(present);
            let state = if present { "present" } else { "missing" };
            shared.log(&format!("fault: the INIT_ROS job is {state} (control port)"));
            format!("ok init-ros {state}")
        }
        Err(e) => format!("error init-ros: {e}"),
    }
}

/// `cable pull|plug`.
fn cable_command(shared: &Shared, arg: Option<&str>) -> String {
    match one_of(arg, "pull", "plug") {
        Ok(pull) => {
            shared.cable_pulled.store(pull, Ordering::SeqCst);
            let state = if pull { "pull" } else { "plug" };
            shared.log(&format!(
                "fault: cable {state} (control port): {}",
                if pull { "no socket is read or written, nothing is closed" } else { "service resumes" }
            ));
            format!("ok cable {state}")
        }
        Err(e) => format!("error cable: {e}"),
    }
}

/// `reply bad-header|none|normal`; `arg` as given (for the error), `arg_lc` lowercased.
fn reply_command(shared: &Shared, arg: Option<&str>, arg_lc: Option<&str>) -> String {
    match arg_lc.and_then(ReplyMode::parse) {
        Some(mode) => {
            shared.fw().set_reply_mode(mode);
            shared.log(&format!("fault: motion replies {} (control port)", mode.name()));
            format!("ok reply {}", mode.name())
        }
        None => format!("error reply: expected bad-header, none or normal, got '{}'", arg.unwrap_or("")),
    }
}

/// `accept-close on|off`.
fn accept_close_command(shared: &Shared, arg: Option<&str>) -> String {
    match on_off(arg) {
        Ok(on) => {
            shared.accept_close.store(on, Ordering::SeqCst);
            let state = if on { "on" } else { "off" };
            shared.log(&format!("fault: accept-close {state} (control port)"));
            format!("ok accept-close {state}")
        }
        Err(e) => format!("error accept-close: {e}"),
    }
}

/// `reject-increment`: the controller refuses the next increment fed (5012 until START_TRAJ_MODE).
fn reject_increment_command(shared: &Shared) -> String {
    shared.fw().reject_next_increment(shared.clock.now_s());
    shared.log("fault: the next increment fed is refused, NOT_READY 5012 until START_TRAJ_MODE (control port)");
    "ok reject-increment".to_string()
}

/// `drop`: every motion, state and I/O connection closed now.
fn drop_command(shared: &Shared) -> String {
    let (n, kept) = shared.drop_connections();
    let kept = if kept > 0 { format!("; {kept} increments kept in the queue, not fed") } else { String::new() };
    shared.log(&format!("fault: dropped {n} connections (control port){kept}"));
    format!("ok drop {n}")
}

/// `wire-status FIELD VALUE` / `wire-status clear`.
fn wire_status_command(shared: &Shared, field: Option<&str>, value: Option<&str>) -> String {
    let names: Vec<&str> = StatusField::ALL.iter().map(|f| f.name()).collect();
    match (field, value) {
        (Some("clear"), None) => {
            shared.fw().clear_wire_status();
            shared.log("fault: ROBOT_STATUS sent as it is (control port)");
            "ok wire-status clear".to_string()
        }
        (Some(name), Some(v)) => {
            let Some(f) = StatusField::parse(name) else {
                return format!("error wire-status: unknown field '{name}' (one of {})", names.join(", "));
            };
            match v.parse::<i32>() {
                Ok(v) => {
                    shared.fw().set_wire_status(f, Some(v));
                    shared.log(&format!("fault: ROBOT_STATUS {} sent as {v} (control port)", f.name()));
                    format!("ok wire-status {} {v}", f.name())
                }
                Err(_) => format!("error wire-status: '{v}' is not an int32 value for {}", f.name()),
            }
        }
        _ => format!("error wire-status: expected '<field> <int32>' (field one of {}) or 'clear'", names.join(", ")),
    }
}

/// The `status` reply, as of the firmware's last advance (the state port advances it every
/// period).
fn status_line(shared: &Shared, fw: &Firmware) -> String {
    let b = |x: bool| if x { "on" } else { "off" };
    let yes = |x: bool| if x { "yes" } else { "no" };
    let status = fw.robot_status();
    let input = |address: u32| fw.read_io(address).unwrap_or(0) == 1;
    let joints = |q: &crate::kinematics::JointVector| q.iter().map(|x| format!("{x:.6}")).collect::<Vec<_>>().join(",");
    let stop = fw.last_stop();
    let wire: Vec<String> = fw.wire_status().iter().map(|(f, v)| format!("{}:{v}", f.name())).collect();
    format!(
        "ok servo={} estop={} hold={} remote={} play={} alarm={} ready={} subcode={} traj_mode={} in_motion={} queue={} \
motion_connected={} starting={} enable_delay={} init_ros={} cable={} reply={} accept_close={} wire_status={} q=[{}] \
rest=[{}] stops={} stop_at=[{}] stop_rest=[{}] energy_saving={} io_api_error={} tool={}",
        b(fw.servo_on()),
        b(status.e_stopped == 1),
        b(input(io_address::HOLD)),
        b(input(io_address::REMOTE)),
        b(input(io_address::PLAY)),
        fw.alarm_code().unwrap_or(0),
        yes(fw.motion_ready()),
        fw.not_ready_subcode().unwrap_or(0),
        b(fw.trajectory_mode()),
        yes(fw.in_motion()),
        fw.queue_count(),
        yes(fw.motion_connected()),
        yes(fw.start_in_progress()),
        fw.config().start_traj_mode_s,
        if fw.init_ros_job() { "present" } else { "missing" },
        if shared.cable_pulled() { "pulled" } else { "plugged" },
        fw.reply_mode().name(),
        b(shared.accept_close.load(Ordering::SeqCst)),
        if wire.is_empty() { "none".to_string() } else { wire.join(",") },
        joints(&fw.plant().q()),
        joints(&fw.rest_q()),
        stop.count,
        joints(&stop.at_q),
        joints(&stop.rest_q),
        b(fw.energy_saving()),
        b(fw.io_api_error()),
        fw.selected_tool(0).unwrap_or(0),
    )
}
