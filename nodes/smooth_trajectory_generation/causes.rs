//! What brought a stop when it was not the path or the user: a second launch on this master,
//! or the driver dead (killed or crashed), for the stop's words and every mode's shutdown.

use motomini_dik::dik::modes::status::StatusCode;
use motomini_dik_ros::node::graph;

use crate::second_launch;

/// A fault stop's words (`why`, of `code`) with what brought it when that is found: a second
/// launch on this master (its driver's state and status then come from the new one's, a fresh
/// controller: servos off, other positions), or, for stale state, the driver dead. None: neither.
pub fn stop_cause(code: StatusCode, why: &str) -> Option<String> {
    if let Some(launch) = second_launch() {
        return Some(format!("{why}: {launch}"));
    }
    if code != StatusCode::StoppedStaleState {
        return None;
    }
    dead_driver().map(|dead| format!("{why}: the driver died: {dead}"))
}

/// What brought a shutdown, when it was not the user: a second launch on this master
/// ([`second_launch`]: STOPPED_SHUTDOWN, named), or the driver dead ([`dead_driver`]:
/// STOPPED_FAULT, the path abandoned for it). For every mode's shutdown.
pub fn shutdown_cause() -> Option<(StatusCode, String)> {
    if let Some(why) = second_launch() {
        return Some((StatusCode::StoppedShutdown, format!("shut down: {why}")));
    }
    dead_driver().map(|dead| {
        (StatusCode::StoppedFault, format!("the driver died before the shutdown: {dead}; the launch ended with it"))
    })
}

/// The driver, if it is dead: the publisher of `joint_states` the master still lists while its
/// slave API answers nobody ([`graph::dead_publishers`]), named with its URI. roslaunch ends a
/// launch whose `required` driver died (killed, crashed) and signals this node as Ctrl-C would,
/// but the run was abandoned for the fault; a driver shut down by the same Ctrl-C has left the
/// graph first. None when the master does not answer (the launch's death).
fn dead_driver() -> Option<String> {
    match graph::dead_publishers("joint_states") {
        Ok(dead) if !dead.is_empty() => {
            let nodes: Vec<String> = dead.iter().map(|(node, uri)| format!("`{node}` ({uri})")).collect();
            Some(format!(
                "{} still publishes joint_states with the master but its slave API refuses connections (killed or crashed)",
                nodes.join(", ")
            ))
        }
        Ok(_) => None,
        Err(e) => {
            rosrust::ros_warn!("whether the driver is alive could not be asked: {e}");
            None
        }
    }
}
