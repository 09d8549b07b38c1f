//! The client side of MotoROS point streaming (`joint_command`, one point a message), as the
//! shared interface facts require:
//! - a stream starts with a zero-velocity copy of the current position at `time_from_start` 0
//!   (from IDLE the driver demands |v| <= 1e-5 and the current position, else error 3011);
//! - every later point has `time_from_start` strictly greater than the previous one;
//! - an empty `points` list ends the stream; after 3.0 s without a point the driver is IDLE again.
//!
//! [`PointClock`] times the points on the wall clock: `time_from_start = (now - start) + lead`,
//! so the controller always holds about `lead` of motion ahead, and the integration step of the
//! control law is the difference of consecutive `time_from_start` (eq. 21's Δt). A stream that
//! has been silent longer than [`PointClock::max_gap_s`] is not continued: the node ends it (empty
//! message) and starts a new one at the current position, so neither side's idea of the stream
//! can disagree (no 3011 on restart, whether or not the driver's 3 s timeout fired).

/// Largest velocity of a valid start point (rad/s): MotoROS' check.
pub const START_VELOCITY_TOLERANCE: f64 = 1e-5;
/// MotoROS returns to IDLE after this long without a point (s).
pub const DRIVER_IDLE_TIMEOUT_S: f64 = 3.0;
/// The driver's queue length (points).
pub const DRIVER_QUEUE_LEN: usize = 20;
/// Default lead of every point after the first (s, `~stream_lead_s`).
pub const DEFAULT_STREAM_LEAD_S: f64 = 0.05;
/// Default longest silence after which a stream is not continued (s, `~stream_max_gap_s`).
pub const DEFAULT_STREAM_MAX_GAP_S: f64 = 0.5;

/// A stream setting [`PointClock::new`] refuses; the message starts with the setting's name.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum PointClockError {
    /// `stream_lead_s` (s) negative, not finite, or as long as the driver's queue.
    #[error("stream_lead_s {lead_s} must be >= 0 and below {} s (the driver's queue)", MAX_STREAM_LEAD_S)]
    Lead { lead_s: f64 },
    /// `stream_max_gap_s` (s) not in (0, [`DRIVER_IDLE_TIMEOUT_S`]).
    #[error("stream_max_gap_s {max_gap_s} must be in (0, {DRIVER_IDLE_TIMEOUT_S}) s")]
    MaxGap { max_gap_s: f64 },
}

impl PointClockError {
    /// The setting refused (`stream_lead_s` or `stream_max_gap_s`).
    pub fn setting(&self) -> &'static str {
        match self {
            PointClockError::Lead { .. } => "stream_lead_s",
            PointClockError::MaxGap { .. } => "stream_max_gap_s",
        }
    }
}

/// The lead (s) below which the driver's queue ([`DRIVER_QUEUE_LEN`] points at 40 Hz) is never
/// full of points ahead.
const MAX_STREAM_LEAD_S: f64 = DRIVER_QUEUE_LEN as f64 / 40.0;

/// Times the points of one stream.
#[derive(Clone, Debug, PartialEq)]
pub struct PointClock {
    /// Extra time ahead of the wall clock given to every point after the first (s).
    pub lead_s: f64,
    /// Longest silence after which a stream is restarted rather than continued (s).
    pub max_gap_s: f64,
    start_s: Option<f64>,
    last_sent_s: f64,
    last_time_from_start_s: f64,
}

impl PointClock {
    /// `lead_s` >= 0; `max_gap_s` in (0, 3.0).
    pub fn new(lead_s: f64, max_gap_s: f64) -> Result<PointClock, PointClockError> {
        if !(lead_s.is_finite() && lead_s >= 0.0 && lead_s * 40.0 < DRIVER_QUEUE_LEN as f64) {
            return Err(PointClockError::Lead { lead_s });
        }
        if !(max_gap_s > 0.0 && max_gap_s < DRIVER_IDLE_TIMEOUT_S) {
            return Err(PointClockError::MaxGap { max_gap_s });
        }
        Ok(PointClock { lead_s, max_gap_s, start_s: None, last_sent_s: 0.0, last_time_from_start_s: 0.0 })
    }

    /// True while a stream is open.
    pub fn is_streaming(&self) -> bool {
        self.start_s.is_some()
    }

    /// True if a stream is open but has been silent too long to continue.
    pub fn is_stale(&self, now_s: f64) -> bool {
        self.is_streaming() && now_s - self.last_sent_s > self.max_gap_s
    }

    /// Opens a stream: the start point's `time_from_start` (0).
    pub fn start(&mut self, now_s: f64) -> f64 {
        self.start_s = Some(now_s);
        self.last_sent_s = now_s;
        self.last_time_from_start_s = 0.0;
        0.0
    }

    /// Next point's `(time_from_start, Δt since the previous point)`, strictly increasing.
    /// None if no stream is open.
    pub fn next(&mut self, now_s: f64) -> Option<(f64, f64)> {
        let start = self.start_s?;
        let t = (now_s - start + self.lead_s).max(self.last_time_from_start_s + 1e-3);
        let dt = t - self.last_time_from_start_s;
        self.last_time_from_start_s = t;
        self.last_sent_s = now_s;
        Some((t, dt))
    }

    /// Closes the stream (after sending the empty message).
    pub fn stop(&mut self) {
        self.start_s = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_increase_strictly_even_with_a_backward_clock() {
        let mut c = PointClock::new(0.05, 0.5).unwrap();
        assert_eq!(c.next(0.0), None);
        assert_eq!(c.start(10.0), 0.0);
        let (t1, dt1) = c.next(10.025).unwrap();
        assert!((t1 - 0.075).abs() < 1e-12 && (dt1 - 0.075).abs() < 1e-12);
        let (t2, dt2) = c.next(10.05).unwrap();
        assert!((t2 - 0.1).abs() < 1e-12 && (dt2 - 0.025).abs() < 1e-12);
        let (t3, _) = c.next(10.04).unwrap(); // wall clock stepped back
        assert!(t3 > t2);
        assert!(!c.is_stale(10.5) && c.is_stale(10.6));
        c.stop();
        assert!(!c.is_streaming());
        assert_eq!(c.start(20.0), 0.0);
        assert!(c.next(20.025).unwrap().0 < 0.1);
    }

    #[test]
    fn bad_settings_are_refused() {
        assert_eq!(PointClock::new(-0.1, 0.5), Err(PointClockError::Lead { lead_s: -0.1 }));
        assert_eq!(PointClock::new(0.6, 0.5), Err(PointClockError::Lead { lead_s: 0.6 }));
        let e = PointClock::new(0.05, 3.0).unwrap_err();
        assert_eq!(e, PointClockError::MaxGap { max_gap_s: 3.0 });
        assert_eq!(e.setting(), "stream_max_gap_s");
        assert_eq!(e.to_string(), "stream_max_gap_s 3 must be in (0, 3) s");
        assert_eq!(
            PointClock::new(f64::NAN, 0.5).unwrap_err().to_string(),
            "stream_lead_s NaN must be >= 0 and below 0.5 s (the driver's queue)"
        );
    }
}
