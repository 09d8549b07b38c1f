//! # simple_message, as MotoROS 1.9 speaks it on a single-group YRC1000micro
//!
//! The codec of ROS-Industrial's simple_message protocol between the PC and the controller
//! (`/work/shared/motoros-simple-message.md`, cited below as "fact sheet §n"): a 4-byte length
//! prefix that counts the bytes after itself (§1.2), a 12-byte header (`msg_type`,
//! `comm_type`, `reply_code`), a fixed body per type; every field a little-endian int32 or
//! IEEE-754 float32 (§1.3, the YRC1000micro's x86 CPU), joint arrays of 10, no padding.
//!
//! Decoding never panics: a frame that is short, too long for its type, of an unknown type or
//! with a bad header is a [`CodecError`]. Encoding writes into a caller's buffer
//! ([`Message::encode_into`], no allocation: the streaming hot path) or a `Vec`.
//!
//! Not the `simple_message` crate of crates.io: see the README ("MotoROS over TCP") for why.
//!
//! | module | one idea |
//! |---|---|
//! | [`numbers`] | the protocol's numbers: TCP ports, I/O addresses, message types, header codes, TriState, modes, I/O results |
//! | [`codes`] | MOTION_CTRL commands, result codes and their INVALID / NOT_READY subcodes, with names and meanings |
//! | [`bodies`] | one struct per message body, and [`Body`] |
//! | [`codec`] | [`Message`]: encoding and decoding whole frames, the length prefix, reading a frame from a stream |
//! | [`error`] | [`CodecError`]: why bytes are not a message |
//!
//! Every item is re-exported here: users name them `simple_message::X`.

mod bodies;
mod codec;
mod codes;
mod error;
mod numbers;

pub use bodies::*;
pub use codec::*;
pub use codes::*;
pub use error::*;
pub use numbers::*;

/// Bytes of the length prefix.
pub const PREFIX_LEN: usize = 4;
/// Bytes of the header after the prefix (`msg_type`, `comm_type`, `reply_code`).
pub const HEADER_LEN: usize = 12;
/// industrial_core's socket buffer: every frame must be shorter than this (fact sheet §1.2).
pub const MAX_FRAME_LEN: usize = 1024;
/// Joint arrays on the wire always have 10 elements (§1.3); the MotoMINI uses the first 6.
pub const WIRE_JOINTS: usize = 10;
/// A JOINT_TRAJ_PT_FULL `time` at or above this is INVALID 3016 (s, §4.2, `MAX_TRAJECTORY_TIME_LENGTH`).
pub const MAX_TRAJECTORY_TIME_S: f32 = 14400.0;
/// Highest tool number of MOTOMAN_SELECT_TOOL (§2.8).
pub const MAX_TOOL_NO: i32 = 63;
