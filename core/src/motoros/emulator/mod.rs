//! # The emulated controller: a stand-in for the YRC1000micro, not product code
//!
//! MotoROS 1.9.12's controller side and a simulated MotoMINI, so the driver and the nodes can be
//! tested without the robot: in-process (the mock, through encoded frames) or behind TCP ports
//! (`motoros_sim`). What a real controller does is the fact sheet's
//! (`/work/shared/motoros-simple-message.md`); what is here follows it, and adds fault injection.
//! A change here changes tests, never what the robot is sent.
//!
//! | module | one idea |
//! |---|---|
//! | [`firmware`] | MotoROS on the controller: motion-ready, the per-point checks, BUSY and the 200-increment queue, state, I/O, faults |
//! | [`plant`] | the simulated arm: the increment queue, the interpolator, measurement noise |
//! | [`increments`] | how MotoROS cuts a segment into queue entries (the partial entry), and how many are left |
//! | [`servo`] | the axes after MotoROS: dead time, servo lag, speed and braking limits, position limits |
//! | [`hermite`], [`noise`] | cubic Hermite segments; Gaussian noise |
//! | [`sim_link`] | in-process links to the firmware (the mock), through encoded frames |
//! | [`server`] | the firmware behind TCP ports: the emulator `motoros_sim` |
//!
//! Depends on [`wire`](super::wire); [`sim_link`] also implements the driver's link traits
//! ([`crate::motoros::driver::link`]), which is how the in-process mock plugs into the driver.

pub mod firmware;
pub mod hermite;
pub mod increments;
pub mod noise;
pub mod plant;
pub mod server;
pub mod servo;
pub mod sim_link;
