//! What every node shares: starting without a panic ([`start`]), parameter readers
//! ([`params`]) and `--help` from them ([`help`]), leaving the ROS graph on exit
//! ([`shutdown`]), the graph as the master holds it ([`graph`]), per-point log lines for rosout only ([`rosout`]), logger levels
//! ([`loggers`]), the live `obstacles` topic ([`obstacles`]) and the tf frames it may come in
//! ([`frames`]), the depth camera's `obstacle_cloud` ([`cloud`]).

pub mod cloud;
pub mod frames;
pub mod graph;
pub mod help;
pub mod loggers;
pub mod obstacles;
pub mod params;
pub mod robot_model;
pub mod rosout;
pub mod shutdown;
pub mod start;

/// The error of a publisher, subscriber or service that could not be made.
pub fn cannot_create(what: &str, err: rosrust::error::Error) -> String {
    format!("cannot create {what}: {err}")
}
