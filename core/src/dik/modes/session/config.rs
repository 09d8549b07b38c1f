//! The streaming session's configuration, its defaults (one definition each) and their checks.

use super::*;

/// The session's settings (the node's parameters of the same names).
#[derive(Clone, Debug, PartialEq)]
pub struct SessionConfig {
    /// Nominal loop period (s, `~period`), for the timing summary.
    pub period_s: f64,
    /// `~stream_lead_s`, `~stream_max_gap_s` ([`PointClock`]).
    pub stream_lead_s: f64,
    pub stream_max_gap_s: f64,
    /// `~stale_state_timeout_s` ([`DriverFeedback::stop_reason`]).
    pub stale_state_s: f64,
    /// `~on_fault`.
    pub on_fault: OnFault,
    /// `~exit_when_done`: the goal ends the session ([`SessionStep::Done`]); else it holds,
    /// reporting DONE every cycle.
    pub exit_when_done: bool,
    /// `~arrival_tolerance_m` ([`RunStats::record_measured`]).
    pub arrival_tolerance_m: f64,
}

/// `~period` (s): 25 ms, 40 Hz, the MotoROS state rate.
pub const DEFAULT_PERIOD_S: f64 = 0.025;
/// The range of `~period` (s).
pub const PERIOD_RANGE_S: (f64, f64) = (0.004, 0.2);
/// `~stale_state_timeout_s` (s).
pub const DEFAULT_STALE_STATE_S: f64 = 0.2;
/// `~arrival_tolerance_m` (m).
pub const DEFAULT_ARRIVAL_TOLERANCE_M: f64 = 0.0005;

impl Default for SessionConfig {
    fn default() -> Self {
        SessionConfig {
            period_s: DEFAULT_PERIOD_S,
            stream_lead_s: DEFAULT_STREAM_LEAD_S,
            stream_max_gap_s: DEFAULT_STREAM_MAX_GAP_S,
            stale_state_s: DEFAULT_STALE_STATE_S,
            on_fault: OnFault::Exit,
            exit_when_done: false,
            arrival_tolerance_m: DEFAULT_ARRIVAL_TOLERANCE_M,
        }
    }
}

/// A [`SessionConfig`] value refused by [`SessionConfig::validate`]; [`ConfigError::param`]
/// names the node's parameter, the message the value and what it must be.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// `period_s` outside [`PERIOD_RANGE_S`].
    #[error("{0} s must be in [{lo}, {hi}]", lo = PERIOD_RANGE_S.0, hi = PERIOD_RANGE_S.1)]
    Period(f64),
    /// `stale_state_s` or `arrival_tolerance_m` not finite and > 0.
    #[error("{value} must be > 0")]
    NotPositive { param: &'static str, value: f64 },
    /// `stream_lead_s` or `stream_max_gap_s` refused by the stream's rules ([`PointClock::new`],
    /// its message).
    #[error("{value} must be a setting the stream accepts ({why})")]
    Stream { param: &'static str, value: f64, why: String },
}

impl ConfigError {
    /// The node's parameter of the refused value (`period`, `stale_state_timeout_s`, ...).
    pub fn param(&self) -> &'static str {
        match self {
            ConfigError::Period(_) => "period",
            ConfigError::NotPositive { param, .. } | ConfigError::Stream { param, .. } => param,
        }
    }
}

impl SessionConfig {
    /// Every value in its range (the stream's settings by the stream's own rules).
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(PERIOD_RANGE_S.0..=PERIOD_RANGE_S.1).contains(&self.period_s) {
            return Err(ConfigError::Period(self.period_s));
        }
        for (param, value) in
            [("stale_state_timeout_s", self.stale_state_s), ("arrival_tolerance_m", self.arrival_tolerance_m)]
        {
            if !(value.is_finite() && value > 0.0) {
                return Err(ConfigError::NotPositive { param, value });
            }
        }
        // Each setting against the stream's rules with the other at its default: the refusal
        // names the one refused.
        if let Err(e) = PointClock::new(self.stream_lead_s, DEFAULT_STREAM_MAX_GAP_S) {
            return Err(ConfigError::Stream { param: "stream_lead_s", value: self.stream_lead_s, why: e.to_string() });
        }
        if let Err(e) = PointClock::new(DEFAULT_STREAM_LEAD_S, self.stream_max_gap_s) {
            let value = self.stream_max_gap_s;
            return Err(ConfigError::Stream { param: "stream_max_gap_s", value, why: e.to_string() });
        }
        Ok(())
    }
}
