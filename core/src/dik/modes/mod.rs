//! The run modes of the trajectory node, behind driver traits (the nodes implement them; the
//! tests run them against `sim`).
//!
//! - [`session`]: the streaming session of the node's streaming mode (stop rules, `on_fault`,
//!   restarts, the stream's clock, the tracker's cycle, the run's figures);
//! - [`stream`]: the MotoROS point-streaming rules on the sending side;
//! - [`path_mode`], [`trajectory_mode`], [`position_mode`]: the node's two `joint_path_command`
//!   modes (one trajectory computed ahead, [`ahead`]; one awaited move a data-file point,
//!   [`position`]) with their stop, done and timeout rules;
//! - [`supervisor`]: the driver feedback and the rules that stop the arm (stale state, e-stop,
//!   alarm, drives off);
//! - [`status`]: MoveIt Servo-like status codes;
//! - [`timing`]: the figures of a run (loop compute time, period jitter, error, arrival).

pub mod ahead;
pub mod path_mode;
pub mod position;
pub mod position_mode;
pub mod session;
pub mod status;
pub mod stream;
pub mod supervisor;
pub mod timing;
pub mod trajectory_mode;
