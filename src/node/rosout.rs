//! Log lines for `/rosout` only. rosrust's `ros_debug!` and friends print every level on the
//! terminal too, so a line per streamed point (the driver's `joint_command: ACCEPTED ...`,
//! 40 a second) would flood the screen. [`debug`] publishes a DEBUG line on `/rosout` (the
//! rosout node writes it to `rosout.log`; `rqt_console`/`rostopic echo /rosout` show it) and
//! prints nothing.

use std::sync::{Mutex, OnceLock};

use rosrust::msg::rosgraph_msgs::Log;

/// This node's own `/rosout` publisher (rosrust shares the topic's connections with its own).
fn publisher() -> &'static Mutex<Option<rosrust::Publisher<Log>>> {
    static PUBLISHER: OnceLock<Mutex<Option<rosrust::Publisher<Log>>>> = OnceLock::new();
    PUBLISHER.get_or_init(|| Mutex::new(rosrust::publish::<Log>("/rosout", 100).ok()))
}

/// A DEBUG line on `/rosout`, not on the terminal. `file`/`line`: the caller's (`file!()`, `line!()`).
pub fn debug(msg: String, file: &str, line: u32) {
    if Log::DEBUG < rosrust::min_log_level() {
        return; // the level set by ~set_logger_level (`loggers`)
    }
    let log = Log {
        header: rosrust::msg::std_msgs::Header { seq: 0, stamp: rosrust::now(), frame_id: String::new() },
        level: Log::DEBUG,
        name: rosrust::name(),
        msg,
        file: file.into(),
        function: String::new(),
        line,
        topics: Vec::new(),
    };
    let guard = publisher().lock().unwrap_or_else(|p| p.into_inner());
    if let Some(p) = guard.as_ref() {
        let _ = p.send(log);
    }
}
