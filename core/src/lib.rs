//! # motomini_dik
//!
//! The ROS-free core of the MotoMINI planning and tracking suite: kinematics from the URDF,
//! the damped least-squares step, the paper's data file. The nodes in `nodes/` are thin
//! ROS wrappers around this library; unit tests and benchmarks use it without a ROS master.

// The crate under its own name, for the test fixtures shared with the integration tests
// (`arm::tracker_fixture`, written against `motomini_dik::`).
extern crate self as motomini_dik;

pub mod arm;
pub mod controller;
pub mod datafile;
pub mod dik;
pub mod frames;
pub mod kinematics;
pub mod motoros;
pub mod os;
pub mod planner;
pub mod plot;
pub mod reference;
pub mod results;
pub mod robot;
pub mod sim;
