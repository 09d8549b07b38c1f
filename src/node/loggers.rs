//! Logger levels settable as on a roscpp node: the services `~get_loggers`
//! (roscpp/GetLoggers) and `~set_logger_level` (roscpp/SetLoggerLevel), which `rosconsole
//! list/get/set` and `rosservice call` use. A Rust node has one logger, [`LOGGER`] (any name
//! under it, e.g. `ros.motomini_dik`, sets the same level); below the level set a line is
//! neither printed nor sent to `/rosout` (the vendored rosrust's `set_min_log_level`, and
//! [`super::rosout::debug`]). The level starts at DEBUG: every line, as before it is set.

use std::sync::{Mutex, OnceLock};

use rosrust::msg::rosgraph_msgs::Log;
use rosrust_msg::roscpp::{GetLoggers, GetLoggersRes, Logger, SetLoggerLevel, SetLoggerLevelRes};

/// The node's one logger.
pub const LOGGER: &str = "ros";

/// The levels by name, as rosconsole spells them.
const LEVELS: [(&str, i8); 5] =
    [("debug", Log::DEBUG), ("info", Log::INFO), ("warn", Log::WARN), ("error", Log::ERROR), ("fatal", Log::FATAL)];

/// The level of a name (any case), or an error naming the name and the levels.
pub fn parse_level(name: &str) -> Result<i8, String> {
    let lower = name.trim().to_ascii_lowercase();
    LEVELS
        .iter()
        .find(|(n, _)| *n == lower)
        .map(|(_, l)| *l)
        .ok_or_else(|| format!("unknown logger level `{name}`: one of debug, info, warn, error, fatal"))
}

/// The name of a level (the lowest named one at or above it).
pub fn level_name(level: i8) -> &'static str {
    LEVELS.iter().find(|(_, l)| *l >= level).map(|(n, _)| *n).unwrap_or("fatal")
}

/// Whether `logger` is this node's ([`LOGGER`] or a name under it).
pub fn is_ours(logger: &str) -> bool {
    logger == LOGGER || logger.starts_with("ros.")
}

fn set(logger: &str, level: &str) -> Result<(), String> {
    if !is_ours(logger) {
        return Err(format!("unknown logger `{logger}`: this node has `{LOGGER}` (and names under it)"));
    }
    rosrust::set_min_log_level(parse_level(level)?);
    Ok(())
}

/// Offers the two services (kept for the process's life). Call once after init.
pub fn advertise() -> Result<(), String> {
    static SERVICES: OnceLock<Mutex<Vec<rosrust::Service>>> = OnceLock::new();
    let get = rosrust::service::<GetLoggers, _>("~get_loggers", |_| {
        let level = level_name(rosrust::min_log_level()).to_string();
        Ok(GetLoggersRes { loggers: vec![Logger { name: LOGGER.to_string(), level }] })
    })
    .map_err(|e| super::cannot_create("~get_loggers", e))?;
    let set = rosrust::service::<SetLoggerLevel, _>("~set_logger_level", |req| {
        set(&req.logger, &req.level).map(|()| SetLoggerLevelRes {})
    })
    .map_err(|e| super::cannot_create("~set_logger_level", e))?;
    SERVICES.get_or_init(|| Mutex::new(Vec::new())).lock().unwrap_or_else(|p| p.into_inner()).extend([get, set]);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels() {
        assert_eq!(parse_level("WARN"), Ok(Log::WARN));
        assert_eq!(parse_level(" debug "), Ok(Log::DEBUG));
        assert_eq!(
            parse_level("loud").unwrap_err(),
            "unknown logger level `loud`: one of debug, info, warn, error, fatal"
        );
        for (n, l) in LEVELS {
            assert_eq!(level_name(l), n);
        }
        assert!(is_ours("ros") && is_ours("ros.motomini_dik") && !is_ours("rosout"));
        assert!(set("roscpp", "info").unwrap_err().starts_with("unknown logger `roscpp`"));
    }
}
