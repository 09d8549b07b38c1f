//! The control law of the DIK loop.
//!
//! - [`task`]: task error, task velocity and presets (eqs. 19, 21, 22, 23);
//! - [`tracker`]: the per-cycle loop combining them with the joint limits, the singularity
//!   rule (`arm`), the guard and the latency estimate;
//! - [`latency`]: online command-to-motion delay estimate and Smith prediction;
//! - [`damper`]: velocity dampers that steer the arm around obstacles (damp mode);
//! - [`proximity`]: MoveIt Servo's exponential velocity scaling near obstacles (scale mode).

pub mod damper;
pub mod latency;
pub mod proximity;
pub mod task;
pub mod tracker;
