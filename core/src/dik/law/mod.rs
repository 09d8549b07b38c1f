//! The control law of the DIK loop.
//!
//! - [`task`]: task error, task velocity and presets (eqs. 19, 21, 22, 23);
//! - [`tracker`]: the per-cycle loop combining them with the joint limits, the singularity
//!   rule (`arm`), the guard and the latency estimate;
//! - [`latency`]: online command-to-motion delay estimate and Smith prediction.

pub mod damper;
pub mod latency;
pub mod task;
pub mod tracker;
