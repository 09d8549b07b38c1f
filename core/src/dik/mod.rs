//! Smooth Trajectory Generation (paper Fig. 1, section IV.D): closed-loop differential inverse
//! kinematics with a damped least-squares Jacobian inverse, as plain library code.
//!
//! - [`approach`]: the approach to the path's start, planned and checked as part of the motion;
//! - [`law`]: task error, task velocity and presets (eqs. 19, 21, 22, 23);
//! - [`preflight`]: the checks before anything moves (degenerate path, reach, joint speeds,
//!   clearance by `arm::validity`) as one typed verdict;
//! - [`realtime`]: SCHED_FIFO (or a raised priority) and locked memory for the control thread;
//! - [`retime`]: the reference slowed along its path where the joint speed limits ask for it;
//! - [`launch_watch`]: the launch's death (parent, master) taking the Ctrl-C path;
//! - [`latency`]: online command-to-motion delay estimate and Smith prediction;
//! - [`stream`]: the MotoROS point-streaming rules on the sending side;
//! - [`guard`]: the online whole-arm clearance guard (slow near obstacles, halt before the margin);
//! - [`status`]: MoveIt Servo-like status codes;
//! - [`tracker`]: the per-cycle loop combining them;
//! - [`supervisor`]: the driver feedback and the rules that stop the arm (stale state, e-stop, alarm, drives off);
//! - [`session`]: the streaming session of the node's streaming mode (stop rules, `on_fault`,
//!   restarts, the stream's clock, the tracker's cycle, the run's figures) behind a driver trait;
//! - [`path_mode`], [`trajectory_mode`], [`position_mode`]: the node's two `joint_path_command`
//!   modes (one trajectory computed ahead; one awaited move a data-file point) behind a driver
//!   trait, with their stop, done and timeout rules;
//! - [`timing`]: the figures of a run (loop compute time, period jitter, error, arrival);
//! - [`sim`]: delayed plants and a simulated driver for closed-loop tests and benches.

pub mod ahead;
pub mod approach;
pub mod guard;
pub mod latency;
pub mod launch_watch;
pub mod law;
pub mod path_mode;
pub mod position;
pub mod position_mode;
pub mod preflight;
pub mod realtime;
pub mod retime;
pub mod session;
pub mod status;
pub mod stream;
pub mod supervisor;
pub mod timing;
pub mod tracker;
pub mod trajectory_mode;

pub use law::{Gains, Preset};
pub use session::{OnFault, SessionConfig, SessionStep, StreamIo, StreamingSession};
pub use status::StatusCode;
pub use tracker::{
    CollisionHold, Cycle, LatencyMode, Measured, Phase, Tracker, TrackerConfig, TrackerConfigError, TrackerError,
    TrackerFault,
};
