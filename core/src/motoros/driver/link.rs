//! The transport under the PC-side driver: a request/reply link (the motion port 50240, the
//! I/O port 50242) and a state source (the state port 50241), each a trait, so one driver
//! runs over TCP to a YRC1000micro ([`super::client`]), to the emulator on loopback, or
//! in-process against the simulated firmware ([`crate::motoros::emulator::firmware`]).

use std::fmt;
use std::time::Duration;

use crate::motoros::wire::simple_message::{Body, CodecError, Message};

/// One strictly alternating request/reply connection (fact sheet §1.1: one reply per request).
pub trait MotionLink: Send {
    /// Sends `request` and waits for its reply (the link's own reply timeout).
    fn exchange(&mut self, request: &Message) -> Result<Message, LinkError>;
    /// Sends `request` and waits at most `timeout` for its reply ([`LinkError::Timeout`]
    /// after it). Links that answer at once (in-process) need not override it.
    fn exchange_within(&mut self, request: &Message, timeout: Duration) -> Result<Message, LinkError> {
        let _ = timeout;
        self.exchange(request)
    }
    /// Where the link goes, for messages: `192.168.255.1:50240`, `in-process firmware`.
    fn peer(&self) -> String;
    /// Whether the connection still stands, checked without sending anything (an idle link
    /// that the controller closed, a takeover, a cable pull seen as EOF). Default: true.
    fn is_alive(&mut self) -> bool {
        true
    }
}

/// The pushed state stream: JOINT_FEEDBACK (15), JOINT_FEEDBACK_EX (2017) and ROBOT_STATUS
/// (13) bodies in arrival order.
pub trait StateSource: Send {
    /// Blocks until the next state message (a [`Body::JointFeedback`],
    /// [`Body::JointFeedbackEx`] or [`Body::RobotStatus`]) or an error; other types on the
    /// state port are skipped.
    fn recv(&mut self) -> Result<Body, LinkError>;
    fn peer(&self) -> String;
}

/// Why a link failed. Every variant names the peer (address and port).
#[derive(Clone, Debug, PartialEq)]
pub enum LinkError {
    /// The connection could not be made (refused, unreachable, timed out).
    Connect { peer: String, why: String },
    /// The peer closed the connection (or it was lost).
    Closed { peer: String },
    /// No reply / no state within the timeout.
    Timeout { peer: String, after_s: f64 },
    /// Bytes that are not simple_message, or a reply of the wrong type.
    Protocol { peer: String, why: String },
    /// Any other socket error.
    Io { peer: String, why: String },
}

impl LinkError {
    pub fn protocol(peer: &str, e: &CodecError) -> LinkError {
        LinkError::Protocol { peer: peer.to_string(), why: e.to_string() }
    }
    /// True when the connection is gone and must be made again.
    pub fn is_disconnect(&self) -> bool {
        !matches!(self, LinkError::Protocol { .. })
    }
}

impl fmt::Display for LinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LinkError::Connect { peer, why } => write!(f, "cannot connect to {peer}: {why}"),
            LinkError::Closed { peer } => write!(f, "connection to {peer} closed by the controller"),
            LinkError::Timeout { peer, after_s } => write!(f, "no answer from {peer} within {after_s} s"),
            LinkError::Protocol { peer, why } => write!(f, "bad message from {peer}: {why}"),
            LinkError::Io { peer, why } => write!(f, "connection to {peer} failed: {why}"),
        }
    }
}

impl std::error::Error for LinkError {}

/// At most this many bytes of a bad frame go into a message (hex).
pub const HEX_DUMP_MAX_BYTES: usize = 80;

/// `bytes` as hex in 4-byte words (`48000000 d2070000 ...`), at most [`HEX_DUMP_MAX_BYTES`]
/// of them (`... (+N bytes)` after), for link-fault messages.
pub fn hex_words(bytes: &[u8]) -> String {
    let shown = &bytes[..bytes.len().min(HEX_DUMP_MAX_BYTES)];
    let mut out = String::with_capacity(shown.len() * 2 + shown.len() / 4 + 16);
    for (i, b) in shown.iter().enumerate() {
        if i > 0 && i % 4 == 0 {
            out.push(' ');
        }
        out.push_str(&format!("{b:02x}"));
    }
    if bytes.len() > shown.len() {
        out.push_str(&format!(" ... (+{} bytes)", bytes.len() - shown.len()));
    }
    out
}

/// How long a connection must stand before its loss no longer counts as a failed attempt (s):
/// a controller that accepts and closes at once (or answers and closes) is retried with a
/// growing delay, not in a tight loop.
pub const STABLE_CONNECTION_S: f64 = 2.0;

/// How long MotoROS keeps its one motion slot after a connection ends (s): `Ros_Sleep(50)`
/// before `Ros_MotionServer_StopConnection` (MotionServer.c ~415-418). A connection made
/// meanwhile while the controller's queue holds data is accepted and closed at once
/// (`Ros_MotionServer_StartNewConnection`, ~103-110).
pub const MOTOROS_SLOT_HOLD_S: f64 = 0.05;

/// A new motion connection closed at once this soon after the last one was lost is taken for
/// MotoROS' held slot ([`MOTOROS_SLOT_HOLD_S`]) (s): the hold plus 50 ms for the close to reach
/// the controller and its task to run.
pub const SLOT_HOLD_WINDOW_S: f64 = 0.1;

/// Delay before the next attempt after a connection refused for the held slot (s): past the
/// hold.
pub const SLOT_HOLD_RETRY_S: f64 = 0.06;

/// Reconnect timing of one link (motion or state), whatever happened before: after a failed
/// attempt the next waits `initial_s`, then twice that, ... up to `max_s`. A connection lost
/// within [`STABLE_CONNECTION_S`] of being made counts as a failed attempt too, unless it was
/// [`Backoff::proven`] (it carried requests and their replies); one that stood longer or was
/// proven is retried at once (and the delays start again from `initial_s`). A connection
/// closed at once within [`SLOT_HOLD_WINDOW_S`] of the last loss is MotoROS' held slot, no
/// failure: [`Backoff::slot_held`].
#[derive(Clone, Debug, PartialEq)]
pub struct Backoff {
    initial_s: f64,
    max_s: f64,
    /// Failed attempts in a row.
    failures: u32,
    /// No attempt before this time (s).
    next_s: f64,
    /// When the current connection was made (s).
    connected_s: Option<f64>,
    /// When the last connection made was lost (s).
    lost_s: f64,
}

impl Backoff {
    pub fn new(initial_s: f64, max_s: f64) -> Backoff {
        Backoff {
            initial_s,
            max_s: max_s.max(initial_s),
            failures: 0,
            next_s: f64::NEG_INFINITY,
            connected_s: None,
            lost_s: f64::NEG_INFINITY,
        }
    }

    /// The connection made at `now_s` was closed at once: if that is within
    /// [`SLOT_HOLD_WINDOW_S`] of the last loss, MotoROS still held its slot
    /// ([`MOTOROS_SLOT_HOLD_S`]): no failure is counted and the next attempt is due after
    /// [`SLOT_HOLD_RETRY_S`] (returned, s). None: not that case (a loss, [`Backoff::lost`]).
    pub fn slot_held(&mut self, now_s: f64) -> Option<f64> {
        if now_s - self.lost_s >= SLOT_HOLD_WINDOW_S {
            return None;
        }
        self.connected_s = None;
        self.next_s = now_s + SLOT_HOLD_RETRY_S;
        Some(SLOT_HOLD_RETRY_S)
    }

    /// Whether an attempt may be made at `now_s`.
    pub fn ready(&self, now_s: f64) -> bool {
        now_s >= self.next_s
    }

    /// The time of the next allowed attempt (s).
    pub fn next_attempt_s(&self) -> f64 {
        self.next_s
    }

    /// Failed attempts in a row so far.
    pub fn failures(&self) -> u32 {
        self.failures
    }

    /// The delay after the `n`th failure in a row (n >= 1, s).
    pub fn delay_after(&self, n: u32) -> f64 {
        (self.initial_s * 2f64.powi(n.saturating_sub(1).min(30) as i32)).min(self.max_s)
    }

    /// An attempt failed at `now_s`: returns the delay until the next one (s).
    pub fn failed(&mut self, now_s: f64) -> f64 {
        self.connected_s = None;
        self.failures = self.failures.saturating_add(1);
        let delay = self.delay_after(self.failures);
        self.next_s = now_s + delay;
        delay
    }

    /// A connection was made at `now_s` (its loss decides whether it counted).
    pub fn connected(&mut self, now_s: f64) {
        self.connected_s = Some(now_s);
    }

    /// The current connection did its work (requests answered): its loss is retried at once,
    /// however soon it comes.
    pub fn proven(&mut self) {
        if self.connected_s.is_some() {
            self.connected_s = Some(f64::NEG_INFINITY);
        }
    }

    /// The connection made by the last [`Backoff::connected`] was lost at `now_s`: a failure
    /// if it stood less than [`STABLE_CONNECTION_S`], else the next attempt is due at once.
    /// Returns the delay until the next attempt (s).
    pub fn lost(&mut self, now_s: f64) -> f64 {
        self.lost_s = now_s;
        match self.connected_s.take() {
            Some(t) if now_s - t >= STABLE_CONNECTION_S => {
                self.failures = 0;
                self.next_s = now_s;
                0.0
            }
            _ => self.failed(now_s),
        }
    }
}

/// How often a repeated link message is logged again at most (s).
pub const REPEAT_LOG_PERIOD_S: f64 = 10.0;

/// Rate limit for a link's log lines: a new text is logged at once; the same text again only
/// after [`REPEAT_LOG_PERIOD_S`], with the number of repeats it stands for (a controller that
/// accepts and closes in a loop makes a few lines a minute, not megabytes).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LogLimiter {
    last: Option<(String, f64)>,
    repeats: u64,
}

impl LogLimiter {
    pub fn new() -> LogLimiter {
        LogLimiter::default()
    }

    /// The line to log for `text` at `now_s`, or None when it is a repeat to hold back.
    pub fn admit(&mut self, now_s: f64, text: &str) -> Option<String> {
        match &self.last {
            Some((last, at)) if last == text && now_s - at < REPEAT_LOG_PERIOD_S => {
                self.repeats += 1;
                None
            }
            Some((last, _)) if last == text => {
                let line =
                    format!("{text} (again {} times in the last {:.0} s)", self.repeats + 1, REPEAT_LOG_PERIOD_S);
                self.last = Some((text.to_string(), now_s));
                self.repeats = 0;
                Some(line)
            }
            _ => {
                self.last = Some((text.to_string(), now_s));
                self.repeats = 0;
                Some(text.to_string())
            }
        }
    }

    /// Forgets the last text (after a recovery, the next fault is logged at once).
    pub fn reset(&mut self) {
        self.last = None;
        self.repeats = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backoff_grows_to_one_attempt_per_second_and_more() {
        let mut b = Backoff::new(0.25, 4.0);
        assert!(b.ready(0.0));
        let delays: Vec<f64> = (0..7).map(|_| b.failed(0.0)).collect();
        assert_eq!(delays, vec![0.25, 0.5, 1.0, 2.0, 4.0, 4.0, 4.0]);
        assert!(!b.ready(3.9) && b.ready(4.0));
    }

    #[test]
    fn a_connection_lost_at_once_counts_as_a_failure() {
        let mut b = Backoff::new(0.25, 4.0);
        // Accept-and-close in a loop: every connect "succeeds", every connection dies at once.
        let mut t = 0.0;
        let mut attempts = 0;
        while t < 45.0 {
            if b.ready(t) {
                attempts += 1;
                b.connected(t);
                b.lost(t + 0.001);
            }
            t += 0.001;
        }
        // 0.25 + 0.5 + 1 + 2 = 3.75 s for the first five, then one per 4 s.
        assert!((14..=16).contains(&attempts), "{attempts} attempts in 45 s");
        // A proven one: retried at once however short it was.
        b.connected(50.0);
        b.proven();
        assert_eq!(b.lost(50.1), 0.0);
        // One that stood: retried at once, delays from the start again.
        b.connected(100.0);
        assert_eq!(b.lost(103.0), 0.0);
        assert!(b.ready(103.0));
        assert_eq!(b.failed(103.0), 0.25);
    }

    #[test]
    fn a_connection_closed_at_once_inside_the_slot_hold_is_retried_soon_and_not_counted() {
        let mut b = Backoff::new(0.25, 4.0);
        // No loss before: a connection closed at once is a failure.
        b.connected(0.0);
        assert_eq!(b.slot_held(0.001), None);
        assert_eq!(b.lost(0.001), 0.25);
        // A proven connection lost at 10 s, remade 31 ms later and closed at once: the held slot.
        b.connected(10.0);
        b.proven();
        assert_eq!(b.lost(10.0), 0.0);
        b.connected(10.031);
        assert_eq!(b.slot_held(10.031), Some(SLOT_HOLD_RETRY_S));
        assert!(!b.ready(10.09) && b.ready(10.031 + SLOT_HOLD_RETRY_S));
        assert_eq!(b.failures(), 0, "not counted");
        // Past the window it is a failure again, however often it comes.
        b.connected(10.2);
        assert_eq!(b.slot_held(10.2), None);
        assert_eq!(b.lost(10.2), 0.25);
    }

    #[test]
    fn repeated_lines_are_held_back_and_counted() {
        let mut l = LogLimiter::new();
        assert_eq!(l.admit(0.0, "down").as_deref(), Some("down"));
        for k in 1..100 {
            assert_eq!(l.admit(k as f64 * 0.05, "down"), None);
        }
        assert_eq!(l.admit(10.0, "down").as_deref(), Some("down (again 100 times in the last 10 s)"));
        assert_eq!(l.admit(10.1, "other").as_deref(), Some("other"));
        l.reset();
        assert_eq!(l.admit(10.2, "other").as_deref(), Some("other"));
    }

    #[test]
    fn hex_is_bounded() {
        assert_eq!(hex_words(&[0x48, 0, 0, 0, 0xd2, 0x07]), "48000000 d207");
        let long = vec![0u8; 200];
        let h = hex_words(&long);
        assert!(h.ends_with("... (+120 bytes)"), "{h}");
    }
}
