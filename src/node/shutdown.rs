//! Leaving the ROS graph on exit. rosrust unregisters a publisher, subscriber or service only
//! when its handle is dropped, and its own `/rosout` publisher lives in a static that is never
//! dropped: a node that ends (Ctrl-C, a fault, `std::process::exit`) otherwise stays in
//! `rosnode list` and `rostopic info` until the master is restarted. [`leave_graph`] asks the
//! master what this node still has registered (by name and by its slave URI) and unregisters
//! each, as rospy and roscpp do on shutdown.

/// Unregisters every publisher, subscriber and service of this node from the master. Call once,
/// last, on every exit path (nothing is published after it). Errors are ignored: the master may
/// already be gone.
pub fn leave_graph() {
    let name = rosrust::name();
    let Ok(state) = rosrust::state() else { return };
    let Ok(master) = super::graph::master() else { return };
    let mine = |nodes: &[String]| nodes.iter().any(|n| n == &name);
    for t in state.publishers.iter().filter(|t| mine(&t.connections)) {
        let _ = master.unregister_publisher(&t.name);
    }
    for t in state.subscribers.iter().filter(|t| mine(&t.connections)) {
        let _ = master.unregister_subscriber(&t.name);
    }
    for t in state.services.iter().filter(|t| mine(&t.connections)) {
        if let Ok(service_api) = master.lookup_service(&t.name) {
            let _ = master.unregister_service(&t.name, &service_api);
        }
    }
}
