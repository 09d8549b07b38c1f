//! The transport under the PC-side driver: a request/reply link (the motion port 50240, the
//! I/O port 50242) and a state source (the state port 50241), each a trait, so one driver
//! runs over TCP to a YRC1000micro ([`super::client`]), to the emulator on loopback, or
//! in-process against the simulated firmware ([`super::firmware`]).

use std::fmt;

use super::simple_message::{Body, CodecError, Message};

/// One strictly alternating request/reply connection (fact sheet §1.1: one reply per request).
pub trait MotionLink: Send {
    /// Sends `request` and waits for its reply.
    fn exchange(&mut self, request: &Message) -> Result<Message, LinkError>;
    /// Where the link goes, for messages: `192.168.255.1:50240`, `in-process firmware`.
    fn peer(&self) -> String;
    /// Whether the connection still stands, checked without sending anything (an idle link
    /// that the controller closed, a takeover, a cable pull seen as EOF). Default: true.
    fn is_alive(&mut self) -> bool {
        true
    }
}

/// The pushed state stream: JOINT_FEEDBACK (15) and ROBOT_STATUS (13) bodies in arrival order.
pub trait StateSource: Send {
    /// Blocks until the next state message (a [`Body::JointFeedback`] or
    /// [`Body::RobotStatus`]) or an error; other types on the state port are skipped.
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
