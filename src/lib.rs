//! The ROS side of motomini_dik, on top of the ROS-free core (`core/`, crate `motomini_dik`):
//! what needs ROS message types or ROS file formats and is shared by the nodes (`nodes/`) and
//! the tools (`src/bin/`).
//!
//! - [`node`]: what every node shares (parameter readers, leaving the graph, the `obstacles` topic).
//! - [`driver_node`]: motoman_driver's ROS interface over the core's driver, shared by
//!   `motoros_driver` and `mock_motoman_driver`.
//! - [`cli`]: the tools' command-line rule (clap).
//! - [`diagnostics`]: `/diagnostics` of the driver and the trajectory node.
//! - [`viz`]: RViz markers of the paths (`visualization_msgs`).
//! - [`guard_view`]: RViz markers of what the clearance guard checks, from the trajectory node's state.
//! - [`bag`]: reading the rosbags of `record:=true` runs for `bench_report` (rosbag + rosrust's
//!   `DynamicMsg`).

pub mod bag;
pub mod cli;
pub mod diagnostics;
pub mod driver_node;
pub mod guard_view;
pub mod node;
pub mod viz;
