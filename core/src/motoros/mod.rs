//! # MotoROS 1 on a YRC1000micro: the wire, the PC-side driver, the emulated controller
//!
//! Everything between the ROS nodes and the controller, as ROS-free library code, in three rooms
//! that change for different reasons:
//!
//! | room | what | may depend on |
//! |---|---|---|
//! | [`wire`] | simple_message as MotoROS speaks it over TCP: the codec and every protocol number (`/work/shared/motoros-simple-message.md`) | nothing |
//! | [`driver`] | the PC-side driver (motoman_driver + the point-streaming patch, `/work/shared/motoros-interface.md`) over a link trait: product code | [`wire`] (the emulator only in its tests) |
//! | [`emulator`] | the emulated controller and a simulated arm: the stand-in for the YRC1000micro in tests, the mock and `motoros_sim`, not product code | [`wire`] (and the driver's link traits, which its in-process links implement) |
//!
//! One driver runs over TCP to a real controller, to the emulator on loopback, or in-process
//! against the emulated firmware (the mock). Time is passed in by the caller (seconds as `f64`),
//! so tests run in simulated time.

pub mod driver;
pub mod emulator;
pub mod wire;
