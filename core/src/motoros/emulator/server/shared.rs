//! What every thread of the server shares: the firmware (a poisoned lock used on), the clock,
//! the event sink, the registry of live connections, the motion and I/O slots, and the
//! control port's switches (`cable`, `accept-close`).

use std::net::{Shutdown, SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread;

use super::{EventSink, Port, READ_POLL};
use crate::motoros::emulator::firmware::Firmware;
use crate::motoros::emulator::sim_link::Clock;

/// A live connection, for `drop` and shutdown.
pub(super) struct Entry {
    id: u64,
    port: Port,
    pub(super) stream: TcpStream,
}

/// What every thread shares.
pub(super) struct Shared {
    pub(super) fw: Arc<Mutex<Firmware>>,
    pub(super) clock: Clock,
    pub(super) stop: AtomicBool,
    pub(super) events: EventSink,
    pub(super) poison_reported: AtomicBool,
    pub(super) next_id: AtomicU64,
    /// The connection the motion / I/O port serves (0: none). Changed only while the firmware
    /// lock is held, so a frame is never handled for a connection already replaced or dropped.
    pub(super) motion_owner: AtomicU64,
    pub(super) io_owner: AtomicU64,
    pub(super) registry: Mutex<Vec<Entry>>,
    pub(super) control_clients: AtomicU64,
    /// `cable pull`: no socket is read or written and nothing is accepted (the control port
    /// excepted); the firmware notices nothing.
    pub(super) cable_pulled: AtomicBool,
    /// `accept-close on`: the motion and state ports accept each connection and close it at once.
    pub(super) accept_close: AtomicBool,
    /// Connections closed at once by `accept-close`, for the log (1st, 10th, 100th, ...).
    pub(super) accept_closed: AtomicU64,
}

impl Shared {
    pub(super) fn log(&self, line: &str) {
        (self.events)(line);
    }

    /// The firmware; a poisoned lock (a thread panicked inside it) is reported once and used on.
    pub(super) fn fw(&self) -> MutexGuard<'_, Firmware> {
        self.fw.lock().unwrap_or_else(|e| {
            if !self.poison_reported.swap(true, Ordering::SeqCst) {
                self.log("error: the firmware lock is poisoned (a thread panicked while holding it); serving on");
            }
            e.into_inner()
        })
    }

    pub(super) fn registry(&self) -> MutexGuard<'_, Vec<Entry>> {
        self.registry.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub(super) fn stopping(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    pub(super) fn cable_pulled(&self) -> bool {
        self.cable_pulled.load(Ordering::SeqCst)
    }

    /// Waits while the cable is pulled; false if the server stops meanwhile.
    pub(super) fn wait_for_cable(&self) -> bool {
        while self.cable_pulled() {
            if self.stopping() {
                return false;
            }
            thread::sleep(READ_POLL);
        }
        !self.stopping()
    }

    /// `accept-close`: closes a just-accepted connection if it is on; true if it did.
    pub(super) fn accept_and_close(&self, port: Port, stream: &TcpStream, peer: SocketAddr) -> bool {
        if !self.accept_close.load(Ordering::SeqCst) {
            return false;
        }
        let _ = stream.shutdown(Shutdown::Both);
        let n = self.accept_closed.fetch_add(1, Ordering::SeqCst) + 1;
        // Bounded log: a client that reconnects at once would otherwise fill it.
        if n == 1 || (n.is_power_of_two() && n >= 8) {
            self.log(&format!(
                "fault: {} client {peer} accepted and closed at once (accept-close; {n} so far)",
                port.name()
            ));
        }
        true
    }

    pub(super) fn new_id(&self) -> u64 {
        self.next_id.fetch_add(1, Ordering::SeqCst)
    }

    pub(super) fn owner(&self, port: Port) -> Option<&AtomicU64> {
        match port {
            Port::Motion => Some(&self.motion_owner),
            Port::Io => Some(&self.io_owner),
            _ => None,
        }
    }

    pub(super) fn register(&self, id: u64, port: Port, stream: &TcpStream) {
        match stream.try_clone() {
            Ok(stream) => self.registry().push(Entry { id, port, stream }),
            Err(e) => self.log(&format!("error: {} connection {id}: cannot keep a handle: {e}", port.name())),
        }
    }

    /// Removes `id` from the registry and closes its socket; true if it was there.
    pub(super) fn unregister(&self, id: u64) -> bool {
        let mut reg = self.registry();
        match reg.iter().position(|e| e.id == id) {
            Some(i) => {
                let e = reg.remove(i);
                let _ = e.stream.shutdown(Shutdown::Both);
                true
            }
            None => false,
        }
    }

    /// Ends the served connection of `port` if it is `id` (or any, for None), under the
    /// firmware lock; for the motion port this is [`Firmware::motion_connection_closed`]
    /// (MotoROS keeps the queue and stops feeding it). `fw_closed`: the firmware closed it
    /// itself (nothing more to tell it). None: not the served connection (already replaced or
    /// dropped); Some(n): the motion queue kept n increments (0 for the I/O port).
    pub(super) fn release_owner(&self, port: Port, id: Option<u64>, fw_closed: bool) -> Option<usize> {
        let owner = self.owner(port)?;
        let mut fw = self.fw();
        let current = owner.load(Ordering::SeqCst);
        if current == 0 || id.is_some_and(|id| id != current) {
            return None;
        }
        owner.store(0, Ordering::SeqCst);
        if port != Port::Motion {
            return Some(0);
        }
        if !fw_closed {
            fw.motion_connection_closed(self.clock.now_s());
        }
        Some(if fw.queue_has_data() { fw.queue_count().max(1) } else { 0 })
    }

    /// The control port's `drop`: every motion, state and I/O connection closed now (the
    /// connection threads log each). The number closed, and the increments the motion queue
    /// kept.
    pub(super) fn drop_connections(&self) -> (usize, usize) {
        let kept = self.release_owner(Port::Motion, None, false).unwrap_or(0);
        self.release_owner(Port::Io, None, false);
        let reg = self.registry();
        let mut n = 0;
        for e in reg.iter().filter(|e| e.port != Port::Control) {
            let _ = e.stream.shutdown(Shutdown::Both);
            n += 1;
        }
        (n, kept)
    }
}
