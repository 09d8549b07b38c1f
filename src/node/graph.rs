//! The ROS graph as the master holds it: this node's client of the master ([`master`]), the
//! publishers that are gone without leaving it ([`dead_publishers`]) and the peers a second
//! launch replaced ([`Peers`]). A node that shuts down
//! unregisters first (rospy, roscpp, and every node here through [`super::shutdown::leave_graph`]);
//! a node killed (SIGKILL) or crashed stays registered, its slave API answering nobody.

use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

/// How long a publisher's slave API may take to accept a connection before it counts as gone.
const CONNECT_TIMEOUT: Duration = Duration::from_millis(300);

/// This node's client of the master rosrust registered with: `__master:=` on the command line,
/// else `ROS_MASTER_URI`.
pub fn master() -> Result<rosrust::api::Master, String> {
    let master_uri = std::env::args()
        .find_map(|a| a.strip_prefix("__master:=").map(String::from))
        .or_else(|| std::env::var("ROS_MASTER_URI").ok())
        .unwrap_or_else(|| "http://localhost:11311/".into());
    rosrust::api::Master::new(&master_uri, &rosrust::name(), &rosrust::uri())
        .map_err(|e| format!("the master {master_uri}: {e}"))
}

/// The publishers of `topic` (this node's subscription whose resolved name is `topic` or ends
/// in `/topic`) that the master still lists but whose slave API refuses a connection, each
/// `(node name, slave URI)`: nodes killed or crashed. Err: the master did not answer.
pub fn dead_publishers(topic: &str) -> Result<Vec<(String, String)>, String> {
    let master = master()?;
    let mut dead = Vec::new();
    for (node, uri) in publishers(&master, &[topic])? {
        if !answers(&uri) {
            dead.push((node, uri));
        }
    }
    Ok(dead)
}

/// The nodes this node hears from on some topics, each with the slave URI the master had for
/// it when taken. A second launch on the same master starts nodes of the same names, and the
/// master shuts the first ones down ("new node registered with same name"); [`Peers::replaced`]
/// names those.
pub struct Peers(Vec<(String, String)>);

impl Peers {
    /// The publishers of this node's subscriptions `topics`, now.
    pub fn take(topics: &[&str]) -> Result<Peers, String> {
        Ok(Peers(publishers(&master()?, topics)?))
    }

    /// The peers whose name the master now gives another slave URI: `(name, then, now)`.
    pub fn replaced(&self) -> Result<Vec<(String, String, String)>, String> {
        let master = master()?;
        let mut replaced = Vec::new();
        for (node, then) in &self.0 {
            if let Ok(now) = master.lookup_node(node) {
                if &now != then {
                    replaced.push((node.clone(), then.clone(), now));
                }
            }
        }
        Ok(replaced)
    }
}

/// `(node, slave URI)` of every publisher of this node's subscriptions `topics` (each matched
/// as its resolved name or the end of it, `/topic`).
fn publishers(master: &rosrust::api::Master, topics: &[&str]) -> Result<Vec<(String, String)>, String> {
    let me = rosrust::name();
    let state = rosrust::state().map_err(|e| format!("the master's system state: {e}"))?;
    let mut found = Vec::new();
    for topic in topics {
        let suffix = format!("/{}", topic.trim_start_matches('/'));
        let subscribed = state
            .subscribers
            .iter()
            .filter(|t| (t.name == *topic || t.name.ends_with(&suffix)) && t.connections.contains(&me));
        for t in subscribed {
            for p in state.publishers.iter().filter(|p| p.name == t.name) {
                for node in &p.connections {
                    let uri = master.lookup_node(node).map_err(|e| format!("lookupNode {node}: {e}"))?;
                    found.push((node.clone(), uri));
                }
            }
        }
    }
    Ok(found)
}

/// Whether the slave API at `uri` (`http://host:port/`) accepts a TCP connection.
fn answers(uri: &str) -> bool {
    let authority = uri.trim_start_matches("http://").split('/').next().unwrap_or_default();
    let Ok(addresses) = authority.to_socket_addrs() else { return false };
    addresses.into_iter().any(|a| TcpStream::connect_timeout(&a, CONNECT_TIMEOUT).is_ok())
}

#[cfg(test)]
mod tests {
    use super::answers;

    #[test]
    fn a_listening_port_answers_and_a_closed_one_does_not() {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let port = listener.local_addr().unwrap().port();
        assert!(answers(&format!("http://127.0.0.1:{port}/")));
        drop(listener);
        assert!(!answers(&format!("http://127.0.0.1:{port}/")));
        assert!(!answers("http://no such host:1/"));
    }
}
