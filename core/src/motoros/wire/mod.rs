//! # The wire: simple_message as MotoROS 1.9 speaks it
//!
//! The bytes between the PC and the YRC1000micro, and nothing else: the codec (framing, bodies)
//! and every protocol number (message types, comm types, reply codes, result codes and their
//! subcodes, the TCP ports), each defined once, here (`/work/shared/motoros-simple-message.md`).
//! [`io_rules`] holds what MotoROS accepts on the I/O port (addresses, values, result codes),
//! [`motion_rules`] what it makes of consecutive trajectory points (their times, the cubic
//! between them, the per-period increment bound).
//! Both sides use it: the PC-side [`driver`](super::driver) and the emulated controller
//! ([`emulator`](super::emulator)).
//!
//! Depends on nothing else in the crate.

pub mod io_rules;
pub mod motion_rules;
pub mod simple_message;
