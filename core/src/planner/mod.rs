//! Artificial Potential Field path planning for the end-effector (paper §III).
//!
//! - [`field`]: the potentials and forces, eqs. (1)-(11).
//! - [`apf`]: the iteration (12) with a constant or adaptive (13) step, stall escape,
//!   collision checks, and the point-by-point [`Trace`].
//! - [`arm_clearance`]: whole-arm clearance (capsules from the URDF frames, IK along the path).
//! - [`metrics`]: oscillation measures of a trace.
//! - [`approach`]: the approach to the path's start, planned and checked as part of the motion.
//! - [`random`]: seeded random scenes for the benchmark.

pub mod apf;
pub mod approach;
pub mod arm_clearance;
pub mod field;
pub mod metrics;
pub mod random;
pub mod whole_arm;

pub use apf::{plan, plan_into, Method, Outcome, PlanOptions, PlanSummary, StepKind, Trace};
