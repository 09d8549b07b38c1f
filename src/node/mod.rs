//! What every node shares: parameter readers ([`params`]), leaving the ROS graph on exit
//! ([`shutdown`]) and the live `obstacles` topic ([`obstacles`]).

pub mod obstacles;
pub mod params;
pub mod shutdown;

/// The error of a publisher, subscriber or service that could not be made.
pub fn cannot_create(what: &str, err: rosrust::error::Error) -> String {
    format!("cannot create {what}: {err}")
}
