//! # MotoROS 1 on a YRC1000micro: the wire, the controller, the PC-side driver
//!
//! Everything between the ROS nodes and the controller, as ROS-free library code:
//! the simple_message protocol MotoROS speaks over TCP (`/work/shared/motoros-simple-message.md`),
//! an emulated controller (its rules and a simulated arm), and the PC-side driver
//! (motoman_driver + the point-streaming patch, `/work/shared/motoros-interface.md`) over a
//! link trait, so one driver runs over TCP to a real controller, to the emulator on loopback,
//! or in-process against the emulated firmware (the mock). Time is passed in by the caller
//! (seconds as `f64`), so tests run in simulated time.
//!
//! | module | one idea |
//! |---|---|
//! | [`simple_message`] | the codec: framing, little-endian int32/float32 bodies, command/result/subcode names |
//! | [`link`] | the transport traits under the driver (request/reply link, state source) and their errors |
//! | [`client`] | those traits over TCP (the motion, state and I/O ports of a controller) |
//! | [`driver`] | the PC-side rules: enable/disable/stop, `joint_path_command`, `joint_command` streaming, BUSY resends, refusals, reconnects |
//! | [`streaming`] | the point-streaming state machine (IDLE / streaming, 20-point queue, 3.0 s timeout) |
//! | [`trajectory`] | a ROS-free joint trajectory, joint-name mapping, `joint_path_command` validation |
//! | [`trajectory_action`] | the FollowJointTrajectory goal rules of industrial_robot_client |
//! | [`firmware`] | the emulated MotoROS 1.9 controller side: motion-ready, the per-point checks, BUSY and the 200-increment queue, state, I/O, faults |
//! | [`plant`] | the simulated arm: interpolator, transport latency, servo lag, limits, noise |
//! | [`hermite`], [`noise`] | cubic Hermite segments; Gaussian noise |
//! | [`sim_link`] | in-process links to the firmware (the mock), through encoded frames |
//! | [`server`] | the firmware behind TCP ports: the emulator `motoros_sim` |

pub mod client;
pub mod driver;
pub mod firmware;
pub mod hermite;
pub mod link;
pub mod noise;
pub mod plant;
pub mod server;
pub mod sim_link;
pub mod simple_message;
pub mod streaming;
pub mod trajectory;
pub mod trajectory_action;

pub use driver::{Driver, DriverConfig};
pub use plant::{Plant, PlantConfig};
pub use streaming::StreamState;
pub use trajectory::{Trajectory, TrajectoryPoint};
