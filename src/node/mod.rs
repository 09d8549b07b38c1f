//! What every node shares: parameter readers ([`params`]), leaving the ROS graph on exit
//! ([`shutdown`]) and the live `obstacles` topic ([`obstacles`]).

pub mod obstacles;
pub mod params;
pub mod shutdown;
