//! [`CodecError`]: why bytes are not a message (its texts are part of the interface).

use std::fmt;

use super::{msg_type, HEADER_LEN, MAX_FRAME_LEN};

/// Why bytes are not a message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CodecError {
    /// Fewer bytes than the prefix announces (or than a prefix and header).
    Truncated { needed: usize, got: usize },
    /// More bytes than the prefix announces (`length`: the frame's size by its prefix, prefix
    /// included).
    TrailingBytes { length: usize, got: usize },
    /// A length prefix smaller than the header (negative included).
    BadLength { length: i32 },
    /// A frame of [`MAX_FRAME_LEN`] bytes or more.
    Oversized { length: usize },
    /// A `comm_type` / `reply_code` pair simple_message drops (§1.2).
    BadHeader { msg_type: i32, comm_type: i32, reply_code: i32 },
    /// A type id this codec does not know (MotoROS answers INVALID 3003).
    UnknownType { msg_type: i32 },
    /// A body of the wrong size for its type (shorter: MotoROS answers INVALID 3001).
    BodySize { msg_type: i32, expected: usize, got: usize },
    /// [`Message::encode_into`](super::Message::encode_into) was given a buffer that is too short.
    BufferTooSmall { needed: usize, got: usize },
}

impl fmt::Display for CodecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ty = |t: &i32| match msg_type::name(*t) {
            Some(n) => format!("{t} {n}"),
            None => t.to_string(),
        };
        match self {
            CodecError::Truncated { needed, got } => write!(f, "truncated frame: {got} of {needed} bytes"),
            CodecError::TrailingBytes { length, got } => {
                write!(f, "{got} bytes given, the length prefix announces a {length}-byte frame")
            }
            CodecError::BadLength { length } => {
                write!(f, "length prefix {length} is smaller than the {HEADER_LEN}-byte header")
            }
            CodecError::Oversized { length } => {
                write!(f, "length prefix {length}: frames must be shorter than {MAX_FRAME_LEN} bytes")
            }
            CodecError::BadHeader { msg_type, comm_type, reply_code } => {
                write!(f, "invalid header for type {}: comm_type {comm_type}, reply_code {reply_code}", ty(msg_type))
            }
            CodecError::UnknownType { msg_type } => write!(f, "unknown message type {}", ty(msg_type)),
            CodecError::BodySize { msg_type, expected, got } => {
                write!(f, "type {}: body of {got} bytes, {expected} expected", ty(msg_type))
            }
            CodecError::BufferTooSmall { needed, got } => write!(f, "buffer of {got} bytes, {needed} needed"),
        }
    }
}

impl std::error::Error for CodecError {}
