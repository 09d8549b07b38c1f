//! # Results: the paper's comparison (section V) computed from time series
//!
//! Plain library code, no ROS: the bench (`scripts/bench`, `bench_report`) and the unit tests
//! feed it sampled series, from a rosbag or from synthetic data alike.
//!
//! - [`series`]: a sampled end-effector position trajectory, interpolation, path length.
//! - [`metrics`]: tracking error during motion, final error, time to converge below a
//!   threshold (the paper's 0.25 cm), arrival (execution) time vs planned.
//! - [`delay`]: the paper's tracking delay: timestamps at corresponding positions during
//!   constant-velocity phases of the plan.
//! - [`table`]: the table against the paper's numbers (Table II and section V.C), as Markdown
//!   and CSV.
//! - [`figures`]: SVG figures like the paper's Figs. 13-15 and the latency sweep (the planner's
//!   Figs. 10-12 are [`crate::plot`]'s, written by `apf_plan --svg`).
//! - [`bag`]: reads a run's series out of a rosbag (`record:=true`), its messages decoded with
//!   `rosrust::DynamicMsg` from the definitions the bag stores.

pub mod delay;
pub mod figures;
pub mod metrics;
pub mod series;
pub mod table;

pub use delay::{tracking_delay, DelayOptions, DelayStats};
pub use metrics::{TrackingMetrics, CONVERGENCE_THRESHOLD_M};
pub use series::Trajectory;
