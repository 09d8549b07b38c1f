//! The checks before motion.
//!
//! - [`preflight`]: the checks before anything moves (degenerate path, reach, joint speeds,
//!   clearance by `arm::validity`) as one typed verdict;
//! - [`retime`]: the reference slowed along its path where the joint speed limits ask for it.

pub mod preflight;
pub mod retime;
