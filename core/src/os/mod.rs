//! What the operating system gives the nodes' processes, apart from any robot matter: it
//! imports nothing of the crate (`core/tests/rooms.rs`).
//!
//! - [`realtime`]: SCHED_FIFO (or a raised priority) and locked memory for the control thread;
//! - [`launch_watch`]: the launch's death (parent, master) taking the Ctrl-C path.

pub mod launch_watch;
pub mod realtime;
