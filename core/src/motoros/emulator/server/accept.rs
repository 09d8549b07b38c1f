//! The listeners of the request/reply ports (motion, I/O) and of the control port: the client
//! limits of §1.1 (a port's slot taken over, or refused while the motion queue holds data),
//! one thread per connection, and what happens when that thread ends.

use std::io::{self, Write};
use std::net::{SocketAddr, TcpListener};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::thread::{self, JoinHandle};

use super::control::serve_control;
use super::requests::serve_requests;
use super::shared::Shared;
use super::{configure, sleep_s, Port, MAX_CONTROL_CLIENTS, POLL_S};

/// Joins the connection threads that have ended, reporting a panic.
fn reap(shared: &Shared, handles: &mut Vec<(String, JoinHandle<()>)>, all: bool) {
    let mut i = 0;
    while i < handles.len() {
        if all || handles[i].1.is_finished() {
            let (name, h) = handles.swap_remove(i);
            if h.join().is_err() {
                shared.log(&format!("error: {name} failed (panicked); the other connections keep serving"));
            }
        } else {
            i += 1;
        }
    }
}

/// The listener of a request/reply port (motion, I/O) or of the control port: accepts,
/// applies the client limit, and starts one thread per connection.
pub(super) fn accept_loop(shared: Arc<Shared>, listener: TcpListener, port: Port) {
    let mut handles: Vec<(String, JoinHandle<()>)> = Vec::new();
    while !shared.stopping() {
        reap(&shared, &mut handles, false);
        if port != Port::Control && shared.cable_pulled() {
            // No SYN gets through a pulled cable: nothing is accepted (the kernel's backlog
            // holds loopback connections until the plug).
            sleep_s(POLL_S);
            continue;
        }
        let (stream, peer) = match listener.accept() {
            Ok(c) => c,
            Err(e) if e.kind() == io::ErrorKind::WouldBlock || e.kind() == io::ErrorKind::Interrupted => {
                sleep_s(POLL_S);
                continue;
            }
            Err(e) => {
                shared.log(&format!("error: {} port: accept failed: {e}", port.name()));
                sleep_s(0.1);
                continue;
            }
        };
        if let Err(e) = configure(&stream) {
            shared.log(&format!("error: {} client {peer}: cannot set up the socket: {e}", port.name()));
            continue;
        }
        if port == Port::Motion && shared.accept_and_close(port, &stream, peer) {
            continue;
        }
        let id = shared.new_id();
        if port == Port::Control {
            if shared.control_clients.load(Ordering::SeqCst) >= MAX_CONTROL_CLIENTS as u64 {
                let _ = (&stream).write_all(b"error too many control clients\n");
                shared.log(&format!("control client {peer} refused: {MAX_CONTROL_CLIENTS} already connected"));
                continue;
            }
            shared.control_clients.fetch_add(1, Ordering::SeqCst);
        } else if !take_slot(&shared, port, id, peer) {
            continue;
        }
        shared.register(id, port, &stream);
        if port != Port::Control {
            shared.log(&format!("{} client {peer} connected", port.name()));
        }
        let s = shared.clone();
        let name = format!("{} connection {peer}", port.name());
        let spawned = thread::Builder::new().name(format!("motoros-{}-{id}", port.name())).spawn(move || {
            let _guard = ConnectionGuard { shared: s.clone(), port, id, peer };
            if port == Port::Control {
                serve_control(&s, stream)
            } else {
                serve_requests(&s, stream, port, id, peer)
            }
        });
        match spawned {
            Ok(h) => handles.push((name, h)),
            Err(e) => {
                shared.log(&format!("error: cannot start a thread for {name}: {e}"));
                shared.unregister(id);
                shared.release_owner(port, Some(id), false);
                if port == Port::Control {
                    shared.control_clients.fetch_sub(1, Ordering::SeqCst);
                }
            }
        }
    }
    reap(&shared, &mut handles, true);
}

/// §1.1 for a port with one client: the new one is refused while the motion queue holds data,
/// else the old one is closed. The motion slot is also taken for 50 ms after its connection
/// ended ([`Firmware::motion_connection_offered`](crate::motoros::emulator::firmware::Firmware::motion_connection_offered),
/// MotionServer.c ~415 and ~103-110). True when `id` is now the served connection.
fn take_slot(shared: &Shared, port: Port, id: u64, peer: SocketAddr) -> bool {
    let Some(owner) = shared.owner(port) else { return false };
    let replaced = {
        let mut fw = shared.fw();
        let old = owner.load(Ordering::SeqCst);
        let refused = if port == Port::Motion {
            // The old connection (if any) goes; the new one's increment tasks start, so a
            // queue kept from before plays again (§1.1).
            fw.motion_connection_offered(shared.clock.now_s()).is_none()
        } else {
            old != 0 && fw.queue_has_data()
        };
        if refused {
            let held = if port == Port::Motion && !fw.motion_connected() {
                "the last connection's slot is still held (50 ms after its close)"
            } else {
                "a client is connected"
            };
            drop(fw);
            shared
                .log(&format!("{} client {peer} closed at once: {held} and the motion queue holds data", port.name()));
            return false;
        }
        if port == Port::Motion && fw.queue_has_data() {
            shared.log(&format!(
                "motion client {peer}: the queue kept from the last connection ({} increments) plays again",
                fw.queue_count()
            ));
        }
        owner.store(id, Ordering::SeqCst);
        old
    };
    if replaced != 0 {
        shared.log(&format!("{} port: the old client is closed for the new one {peer}", port.name()));
        shared.unregister(replaced);
    }
    true
}

/// Runs when a connection thread ends (also by a panic): the registry entry goes, the port's
/// slot is released (for the motion port: motion stops), the control client count drops.
struct ConnectionGuard {
    shared: Arc<Shared>,
    port: Port,
    id: u64,
    peer: SocketAddr,
}

impl Drop for ConnectionGuard {
    fn drop(&mut self) {
        let s = &self.shared;
        if thread::panicking() {
            s.log(&format!("error: {} connection {} failed (panicked)", self.port.name(), self.peer));
        }
        s.unregister(self.id);
        if let Some(n @ 1..) = s.release_owner(self.port, Some(self.id), false) {
            s.log(&format!("motion client {} gone: {n} increments kept in the queue, not fed", self.peer));
        }
        if self.port == Port::Control {
            s.control_clients.fetch_sub(1, Ordering::SeqCst);
        }
    }
}
