//! # The emulated YRC1000micro's TCP side
//!
//! MotoROS's three servers (`/work/shared/motoros-simple-message.md`, "fact sheet §n" below)
//! around the sans-IO [`Firmware`], plus a control port of ours for fault injection. Threads
//! share the firmware as `Arc<Mutex<Firmware>>` and read time from a [`Clock`] (the wall clock
//! in production).
//!
//! | port (default) | clients | what it does |
//! |---|---|---|
//! | motion 50240 | 1 | frames by the length prefix; each whole frame goes to [`Firmware::motion_frame`]; its reply is one write |
//! | state 50241 | 4 | every `state_period_s` (25 ms, §4.8): JOINT_FEEDBACK (15) then ROBOT_STATUS (13), each its own write; nothing while [`Firmware::state`] is None (stale state injected) |
//! | I/O 50242 | 1 | request/reply through [`Firmware::io_frame`] |
//! | control 50243 | 8 | text commands (below); binds loopback by default like the others |
//!
//! ## Connections (§1.1)
//! - TCP_NODELAY on every accepted socket. SO_KEEPALIVE, which MotoROS also sets, is not
//!   available in std and is not set.
//! - A client beyond a port's limit (a second on motion or I/O, a fifth on state): if the
//!   motion queue holds data ([`Firmware::queue_has_data`]) the new socket is closed at once;
//!   otherwise the oldest connection is closed and the new one served.
//! - A motion client that goes away (EOF, reset, taken over, `drop`) is
//!   [`Firmware::motion_connection_closed`]: as in MotoROS, no increment is fed any more, but the
//!   queue, trajectory mode and `motion_possible` stay; the next accepted motion client is
//!   [`Firmware::motion_connection_opened`] and plays what is left unless it sends STOP_MOTION
//!   first. When the firmware itself closes the connection (DISCONNECT, or a type MotoROS
//!   closes on) it has done that already.
//! - START_TRAJ_MODE answered [`MotionOutcome::Deferred`]: the connection's thread waits (reads
//!   nothing, as MotoROS' one task per connection) with the firmware lock free, then sends the
//!   reply of [`Firmware::motion_deferred`].
//!
//! ## Framing on the request/reply ports (§1.2)
//! - A frame is its 4-byte length prefix plus `length` bytes; the firmware gets the whole frame
//!   (so a frame shorter than its type needs gets INVALID 3001 from the firmware).
//! - A length prefix below 12 or a frame of 1024 bytes or more is garbage: it is answered as
//!   MotoROS answers a short message (INVALID 3001 from the firmware, given at most the first
//!   15 bytes), then everything buffered and already received is discarded, and serving goes on.
//! - A frame begun but not completed within [`PARTIAL_FRAME_TIMEOUT_S`] is handed over as it
//!   is (MotoROS takes every recv() as a message: a short one gets 3001), then discarded.
//!
//! ## Control port protocol
//! One command per line (`\n`, optional `\r`), one reply line each, starting with `ok` or
//! `error`; a blank line gets no reply; lines longer than [`MAX_CONTROL_LINE`] bytes are refused.
//!
//! | command | effect |
//! |---|---|
//! | `estop on\|off` | press / release an E-stop ([`Firmware::set_estop`]) |
//! | `alarm <code>` | raise alarm `<code>` (int32; [`Firmware::raise_alarm`]); START_TRAJ_MODE or RESET_ALARM resets it |
//! | `hold on\|off` | the pendant's HOLD |
//! | `remote on\|off` | the REMOTE key |
//! | `play on\|off` | PLAY (on) or TEACH (off) |
//! | `servo on\|off` | servo power from the pendant |
//! | `stale <seconds>` | publish no state for that long (0 < s <= 3600) |
//! | `offset <rad>` | joint 1's published feedback that far off the commanded position (an encoder offset: a start point taken from it gets 3011); `offset 0` ends it |
//! | `drop` | close every motion, state and I/O connection now (with FIN); the motion queue is kept |
//! | `enable-delay <s>` | START_TRAJ_MODE takes s seconds from now on (0..=60) |
//! | `init-ros missing\|present` | the INIT_ROS job missing: START_TRAJ_MODE answers NOT_READY 5008 after its wait |
//! | `cable pull\|plug` | a pulled cable without FIN: no socket is read or written and nothing accepted (control port excepted), nothing closed, the firmware goes on (plays its queue); `plug` resumes on the same sockets |
//! | `reply bad-header\|none\|normal` | each motion reply from now on: comm_type 3 with reply_code 0 / not sent / normal ([`super::firmware::ReplyMode`]) |
//! | `accept-close on\|off` | the motion and state ports accept each connection and close it at once (logged 1st, 8th, 16th, ... time) |
//! | `wire-status <field> <int32>` / `wire-status clear` | send a raw value for a ROBOT_STATUS field (drives_powered, e_stopped, error_code, in_error, in_motion, mode, motion_possible) |
//! | `status` | `ok servo=on estop=off hold=off remote=on play=on alarm=0 ready=no subcode=5008 traj_mode=off in_motion=no queue=0 motion_connected=no starting=no enable_delay=1.5 init_ros=present cable=plugged reply=normal accept_close=off wire_status=none q=[..6 rad..] rest=[..6 rad..] stops=0 stop_at=[..6 rad..] stop_rest=[..6 rad..]` (`queue` in increments; `rest`: where the arm comes to rest if no further increment is fed; `stops`: how often the queue was emptied, `stop_at`/`stop_rest` where the arm was at the last time and where that stop brings it to rest) |
//! | `help` | `ok commands: ...` |
//!
//! Nothing here panics on client input. A poisoned firmware mutex is reported once and its data
//! used on; a connection thread that fails is reported and the other ports keep serving.

use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use super::firmware::{Firmware, MotionOutcome, ReplyMode, StatusField};
use super::sim_link::{Clock, STATE_PERIOD_S};
use crate::motoros::wire::simple_message::{io_address, port, Body, Message, MAX_FRAME_LEN, PREFIX_LEN};

/// How often an idle listener looks for a new client, and the read timeout after which a
/// connection thread checks for shutdown (s).
pub const POLL_S: f64 = 0.005;
/// Read timeout of connection sockets: the longest a connection thread takes to see shutdown.
const READ_POLL: Duration = Duration::from_millis(20);
/// A frame whose first bytes arrived this long ago without the rest is handled as it is (s).
pub const PARTIAL_FRAME_TIMEOUT_S: f64 = 0.5;
/// Write timeout on every socket: a client that does not read is dropped after this (s).
pub const WRITE_TIMEOUT_S: f64 = 0.5;
/// How long a port that is in use is retried at start-up (s).
pub const BIND_RETRY_S: f64 = 5.0;
/// The longest control line accepted (bytes).
pub const MAX_CONTROL_LINE: usize = 256;
/// Simultaneous control clients; more are refused with an error line.
pub const MAX_CONTROL_CLIENTS: usize = 8;
/// State clients MotoROS serves at once (§1.1); the motion and I/O ports serve one (a slot
/// held in `Shared::motion_owner` / `io_owner`).
const STATE_CLIENTS: usize = 4;

/// The emulator's fault-injection port by default (ours, not MotoROS's: the next after its three).
pub const CONTROL_PORT: u16 = 50243;

/// Where the emulator listens. Port 0: the OS picks one (see [`Server::motion_addr`] etc.).
#[derive(Clone, Debug, PartialEq)]
pub struct ServerConfig {
    /// Address every port binds: `127.0.0.1` (loopback) by default; `0.0.0.0` to be reachable
    /// from other hosts, as a real controller.
    pub address: String,
    pub motion_port: u16,
    pub state_port: u16,
    pub io_port: u16,
    /// The fault-injection port (ours, not MotoROS's); None: no control port.
    pub control_port: Option<u16>,
    /// Period of the state push (s): 0.025 (§4.8).
    pub state_period_s: f64,
}

impl Default for ServerConfig {
    fn default() -> ServerConfig {
        ServerConfig {
            address: "127.0.0.1".to_string(),
            motion_port: port::MOTION,
            state_port: port::STATE,
            io_port: port::IO,
            control_port: Some(CONTROL_PORT),
            state_period_s: STATE_PERIOD_S,
        }
    }
}

/// Where the server's event lines go (connections, disconnections, faults).
pub type EventSink = Arc<dyn Fn(&str) + Send + Sync>;

/// The ports of MotoROS plus ours, for logs and the registry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Port {
    Motion,
    State,
    Io,
    Control,
}

impl Port {
    fn name(self) -> &'static str {
        match self {
            Port::Motion => "motion",
            Port::State => "state",
            Port::Io => "I/O",
            Port::Control => "control",
        }
    }
}

/// A live connection, for `drop` and shutdown.
struct Entry {
    id: u64,
    port: Port,
    stream: TcpStream,
}

/// What every thread shares.
struct Shared {
    fw: Arc<Mutex<Firmware>>,
    clock: Clock,
    stop: AtomicBool,
    events: EventSink,
    poison_reported: AtomicBool,
    next_id: AtomicU64,
    /// The connection the motion / I/O port serves (0: none). Changed only while the firmware
    /// lock is held, so a frame is never handled for a connection already replaced or dropped.
    motion_owner: AtomicU64,
    io_owner: AtomicU64,
    registry: Mutex<Vec<Entry>>,
    control_clients: AtomicU64,
    /// `cable pull`: no socket is read or written and nothing is accepted (the control port
    /// excepted); the firmware notices nothing.
    cable_pulled: AtomicBool,
    /// `accept-close on`: the motion and state ports accept each connection and close it at once.
    accept_close: AtomicBool,
    /// Connections closed at once by `accept-close`, for the log (1st, 10th, 100th, ...).
    accept_closed: AtomicU64,
}

impl Shared {
    fn log(&self, line: &str) {
        (self.events)(line);
    }

    /// The firmware; a poisoned lock (a thread panicked inside it) is reported once and used on.
    fn fw(&self) -> MutexGuard<'_, Firmware> {
        self.fw.lock().unwrap_or_else(|e| {
            if !self.poison_reported.swap(true, Ordering::SeqCst) {
                self.log("error: the firmware lock is poisoned (a thread panicked while holding it); serving on");
            }
            e.into_inner()
        })
    }

    fn registry(&self) -> MutexGuard<'_, Vec<Entry>> {
        self.registry.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn stopping(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    fn cable_pulled(&self) -> bool {
        self.cable_pulled.load(Ordering::SeqCst)
    }

    /// Waits while the cable is pulled; false if the server stops meanwhile.
    fn wait_for_cable(&self) -> bool {
        while self.cable_pulled() {
            if self.stopping() {
                return false;
            }
            thread::sleep(READ_POLL);
        }
        !self.stopping()
    }

    /// `accept-close`: closes a just-accepted connection if it is on; true if it did.
    fn accept_and_close(&self, port: Port, stream: &TcpStream, peer: SocketAddr) -> bool {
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

    fn new_id(&self) -> u64 {
        self.next_id.fetch_add(1, Ordering::SeqCst)
    }

    fn owner(&self, port: Port) -> Option<&AtomicU64> {
        match port {
            Port::Motion => Some(&self.motion_owner),
            Port::Io => Some(&self.io_owner),
            _ => None,
        }
    }

    fn register(&self, id: u64, port: Port, stream: &TcpStream) {
        match stream.try_clone() {
            Ok(stream) => self.registry().push(Entry { id, port, stream }),
            Err(e) => self.log(&format!("error: {} connection {id}: cannot keep a handle: {e}", port.name())),
        }
    }

    /// Removes `id` from the registry and closes its socket; true if it was there.
    fn unregister(&self, id: u64) -> bool {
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
    fn release_owner(&self, port: Port, id: Option<u64>, fw_closed: bool) -> Option<usize> {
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
    fn drop_connections(&self) -> (usize, usize) {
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

/// The running emulator: one thread per listening port, one per motion / I/O / control
/// connection (the state thread serves all its clients). [`Server::shutdown`] (or drop) stops
/// and joins them.
pub struct Server {
    shared: Arc<Shared>,
    motion_addr: SocketAddr,
    state_addr: SocketAddr,
    io_addr: SocketAddr,
    control_addr: Option<SocketAddr>,
    threads: Vec<(&'static str, JoinHandle<()>)>,
}

impl Server {
    /// Binds every port and starts serving; events go to stderr.
    pub fn start(fw: Arc<Mutex<Firmware>>, clock: Clock, config: &ServerConfig) -> io::Result<Server> {
        Server::start_with_events(fw, clock, config, Arc::new(|line: &str| eprintln!("[motoros server] {line}")))
    }

    /// [`Server::start`] with the event lines sent to `events`.
    pub fn start_with_events(
        fw: Arc<Mutex<Firmware>>,
        clock: Clock,
        config: &ServerConfig,
        events: EventSink,
    ) -> io::Result<Server> {
        if !(config.state_period_s.is_finite() && config.state_period_s > 0.0 && config.state_period_s <= 10.0) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("state_period_s = {} must be in (0, 10] s", config.state_period_s),
            ));
        }
        // MotoROS's ports lie in Linux's ephemeral range (32768-60999): an outgoing connection
        // of any program on this machine can hold one for a while, so "in use" is retried for
        // up to BIND_RETRY_S before it is an error.
        let bind = |port: u16, what: &str| -> io::Result<TcpListener> {
            let deadline = Instant::now() + Duration::from_secs_f64(BIND_RETRY_S);
            let l = loop {
                match TcpListener::bind((config.address.as_str(), port)) {
                    Ok(l) => break l,
                    Err(e) if e.kind() == io::ErrorKind::AddrInUse && port != 0 && Instant::now() < deadline => {
                        thread::sleep(Duration::from_millis(100));
                    }
                    Err(e) => {
                        return Err(io::Error::new(
                            e.kind(),
                            format!("cannot listen on {}:{port} ({what} port): {e}", config.address),
                        ))
                    }
                }
            };
            l.set_nonblocking(true)?;
            Ok(l)
        };
        let motion = bind(config.motion_port, "motion")?;
        let state = bind(config.state_port, "state")?;
        let io_l = bind(config.io_port, "I/O")?;
        let control = config.control_port.map(|p| bind(p, "control")).transpose()?;
        let shared = Arc::new(Shared {
            fw,
            clock,
            stop: AtomicBool::new(false),
            events,
            poison_reported: AtomicBool::new(false),
            next_id: AtomicU64::new(1),
            motion_owner: AtomicU64::new(0),
            io_owner: AtomicU64::new(0),
            registry: Mutex::new(Vec::new()),
            control_clients: AtomicU64::new(0),
            cable_pulled: AtomicBool::new(false),
            accept_close: AtomicBool::new(false),
            accept_closed: AtomicU64::new(0),
        });
        let mut server = Server {
            motion_addr: motion.local_addr()?,
            state_addr: state.local_addr()?,
            io_addr: io_l.local_addr()?,
            control_addr: control.as_ref().map(|l| l.local_addr()).transpose()?,
            shared: shared.clone(),
            threads: Vec::new(),
        };
        let spawn = |name: &'static str, f: Box<dyn FnOnce() + Send>| -> io::Result<(&'static str, JoinHandle<()>)> {
            Ok((name, thread::Builder::new().name(format!("motoros-{name}")).spawn(f)?))
        };
        let s = shared.clone();
        server.threads.push(spawn("motion", Box::new(move || accept_loop(s, motion, Port::Motion)))?);
        let s = shared.clone();
        let period = Duration::from_secs_f64(config.state_period_s);
        server.threads.push(spawn("state", Box::new(move || state_loop(s, state, period)))?);
        let s = shared.clone();
        server.threads.push(spawn("io", Box::new(move || accept_loop(s, io_l, Port::Io)))?);
        if let Some(control) = control {
            let s = shared.clone();
            server.threads.push(spawn("control", Box::new(move || accept_loop(s, control, Port::Control)))?);
        }
        Ok(server)
    }

    pub fn motion_addr(&self) -> SocketAddr {
        self.motion_addr
    }
    pub fn state_addr(&self) -> SocketAddr {
        self.state_addr
    }
    pub fn io_addr(&self) -> SocketAddr {
        self.io_addr
    }
    pub fn control_addr(&self) -> Option<SocketAddr> {
        self.control_addr
    }

    /// Closes every motion, state and I/O connection now, as `drop` on the control port (a
    /// cable pull); the number closed.
    pub fn drop_connections(&self) -> usize {
        self.shared.drop_connections().0
    }

    /// Stops every thread and closes every socket; returns once all threads have ended.
    pub fn shutdown(mut self) {
        self.stop_and_join();
    }

    fn stop_and_join(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        for e in self.shared.registry().iter() {
            let _ = e.stream.shutdown(Shutdown::Both);
        }
        for (name, handle) in self.threads.drain(..) {
            if handle.join().is_err() {
                self.shared.log(&format!("error: the {name} thread panicked"));
            }
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.stop_and_join();
    }
}

fn sleep_s(s: f64) {
    thread::sleep(Duration::from_secs_f64(s));
}

/// Settings of every accepted socket.
fn configure(stream: &TcpStream) -> io::Result<()> {
    stream.set_nonblocking(false)?;
    stream.set_nodelay(true)?;
    stream.set_read_timeout(Some(READ_POLL))?;
    stream.set_write_timeout(Some(Duration::from_secs_f64(WRITE_TIMEOUT_S)))
}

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
fn accept_loop(shared: Arc<Shared>, listener: TcpListener, port: Port) {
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
/// else the old one is closed. True when `id` is now the served connection.
fn take_slot(shared: &Shared, port: Port, id: u64, peer: SocketAddr) -> bool {
    let Some(owner) = shared.owner(port) else { return false };
    let replaced = {
        let mut fw = shared.fw();
        let old = owner.load(Ordering::SeqCst);
        if old != 0 && fw.queue_has_data() {
            drop(fw);
            shared.log(&format!(
                "{} client {peer} refused: a client is connected and the motion queue holds data",
                port.name()
            ));
            return false;
        }
        if port == Port::Motion {
            // The old connection (if any) goes; the new one's increment tasks start, so a
            // queue kept from before plays again (§1.1).
            let now = shared.clock.now_s();
            fw.motion_connection_closed(now);
            fw.motion_connection_opened(now);
            if fw.queue_has_data() {
                shared.log(&format!(
                    "motion client {peer}: the queue kept from the last connection ({} increments) plays again",
                    fw.queue_count()
                ));
            }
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

/// How a connection ended.
enum End {
    Eof,
    Error(io::Error),
    /// Replaced by a new client, or dropped.
    Superseded,
    /// The firmware closed it (DISCONNECT, a type MotoROS closes on).
    ClosedByFirmware,
    Shutdown,
}

impl End {
    fn describe(&self) -> String {
        match self {
            End::Eof => "closed by the client".into(),
            End::Error(e) => format!("lost: {e}"),
            End::Superseded => "closed by the server (replaced or dropped)".into(),
            End::ClosedByFirmware => "closed by the controller".into(),
            End::Shutdown => "server shutting down".into(),
        }
    }
}

fn is_timeout(e: &io::Error) -> bool {
    matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut)
}

/// What the frame handler asks for.
enum Step {
    Continue,
    End(End),
}

/// Serves one motion or I/O connection: frames in, firmware, replies out.
fn serve_requests(shared: &Shared, mut stream: TcpStream, port: Port, id: u64, peer: SocketAddr) {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let mut have = 0usize;
    let mut partial_since: Option<Instant> = None;
    let end = loop {
        if shared.stopping() {
            break End::Shutdown;
        }
        if shared.cable_pulled() {
            // Nothing is read (what the client sends waits in the socket, as TCP retransmits
            // it after a plug); the partial-frame timer does not run meanwhile.
            if !shared.wait_for_cable() {
                break End::Shutdown;
            }
            if partial_since.is_some() {
                partial_since = Some(Instant::now());
            }
            continue;
        }
        match stream.read(&mut buf[have..]) {
            Ok(0) => break End::Eof,
            Ok(n) => {
                have += n;
                match handle_buffered(shared, &mut stream, port, id, &mut buf, &mut have) {
                    Step::Continue => {}
                    Step::End(e) => break e,
                }
                partial_since = if have > 0 { partial_since.or(Some(Instant::now())) } else { None };
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) if is_timeout(&e) => {
                if partial_since.is_some_and(|t| t.elapsed().as_secs_f64() > PARTIAL_FRAME_TIMEOUT_S) {
                    // MotoROS takes what one recv() gives as the message (§1.2): a short one gets 3001.
                    let n = have;
                    have = 0;
                    partial_since = None;
                    shared
                        .log(&format!("{} client {peer}: incomplete frame of {n} bytes handled as it is", port.name()));
                    if let Step::End(e) = handle_frame(shared, &mut stream, port, id, &buf[..n]) {
                        break e;
                    }
                }
            }
            Err(e) => break End::Error(e),
        }
    };
    let _ = stream.shutdown(Shutdown::Both);
    // Release before logging, so motion stops as soon as possible (None when the connection
    // was replaced or dropped: whoever did that released it, and closed the socket).
    shared.unregister(id);
    let released = shared.release_owner(port, Some(id), matches!(end, End::ClosedByFirmware));
    let end = match (released, end) {
        (None, End::Eof | End::Error(_)) => End::Superseded,
        (_, end) => end,
    };
    let kept = match released {
        Some(n @ 1..) => format!("; {n} increments kept in the queue, not fed"),
        _ => String::new(),
    };
    shared.log(&format!("{} client {peer} disconnected: {}{kept}", port.name(), end.describe()));
}

/// Handles every whole frame at the start of `buf[..have]` and keeps the rest.
fn handle_buffered(
    shared: &Shared,
    stream: &mut TcpStream,
    port: Port,
    id: u64,
    buf: &mut [u8; MAX_FRAME_LEN],
    have: &mut usize,
) -> Step {
    while *have >= PREFIX_LEN {
        let length = i32::from_le_bytes([buf[0], buf[1], buf[2], buf[3]]);
        let frame_len = i64::from(length) + PREFIX_LEN as i64;
        if length < 12 || frame_len >= MAX_FRAME_LEN as i64 {
            // Garbage: answered as a short message, then everything received so far dropped.
            let dropped = *have + drain(stream);
            let n = (*have).min(15);
            let step = handle_frame(shared, stream, port, id, &buf[..n]);
            *have = 0;
            shared.log(&format!(
                "{} port: {dropped} bytes without a valid length prefix ({length}): answered as a short message (INVALID 3001), dropped",
                port.name()
            ));
            return step;
        }
        let frame_len = frame_len as usize;
        if *have < frame_len {
            break;
        }
        if let Step::End(e) = handle_frame(shared, stream, port, id, &buf[..frame_len]) {
            return Step::End(e);
        }
        buf.copy_within(frame_len..*have, 0);
        *have -= frame_len;
    }
    Step::Continue
}

/// Reads and discards what has already arrived on `stream`; the number of bytes.
fn drain(stream: &mut TcpStream) -> usize {
    let mut sink = [0u8; MAX_FRAME_LEN];
    let mut total = 0;
    if stream.set_nonblocking(true).is_err() {
        return 0;
    }
    // Bounded: at most 1 MiB is discarded at once.
    for _ in 0..1024 {
        match stream.read(&mut sink) {
            Ok(0) => break,
            Ok(n) => total += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(_) => break,
        }
    }
    let _ = stream.set_nonblocking(false);
    total
}

/// One frame through the firmware and its reply out (one write).
fn handle_frame(shared: &Shared, stream: &mut TcpStream, port: Port, id: u64, frame: &[u8]) -> Step {
    let mut outcome = {
        let mut fw = shared.fw();
        let owner = shared.owner(port).map(|o| o.load(Ordering::SeqCst));
        if owner != Some(id) {
            return Step::End(End::Superseded);
        }
        let now_s = shared.clock.now_s();
        match port {
            Port::Motion => fw.motion_frame(now_s, frame),
            _ => MotionOutcome::Reply(fw.io_frame(now_s, frame)),
        }
    };
    if let MotionOutcome::Deferred { ready_at_s } = outcome {
        // START_TRAJ_MODE under way: this connection's one handler is busy (nothing read), the
        // firmware lock is free (state is pushed meanwhile).
        shared.log(&format!(
            "{} port: START_TRAJ_MODE takes {:.3} s",
            port.name(),
            (ready_at_s - shared.clock.now_s()).max(0.0)
        ));
        outcome = loop {
            if shared.stopping() {
                return Step::End(End::Shutdown);
            }
            thread::sleep(Duration::from_secs_f64(POLL_S));
            let mut fw = shared.fw();
            if shared.owner(port).map(|o| o.load(Ordering::SeqCst)) != Some(id) {
                return Step::End(End::Superseded);
            }
            if let Some(o) = fw.motion_deferred(shared.clock.now_s()) {
                break o;
            }
        };
    }
    match outcome {
        MotionOutcome::Reply(reply) => {
            // A pulled cable: the reply waits (TCP would deliver it after the plug).
            if !shared.wait_for_cable() {
                return Step::End(End::Shutdown);
            }
            let mut out = [0u8; MAX_FRAME_LEN];
            match reply.encode_into(&mut out) {
                Ok(n) => match stream.write_all(&out[..n]) {
                    Ok(()) => Step::Continue,
                    Err(e) => Step::End(End::Error(e)),
                },
                Err(e) => {
                    shared.log(&format!("error: {} port: cannot encode a reply: {e}", port.name()));
                    Step::Continue
                }
            }
        }
        MotionOutcome::NoReply => Step::Continue,
        MotionOutcome::Close => Step::End(End::ClosedByFirmware),
        // motion_deferred gives only final outcomes.
        MotionOutcome::Deferred { .. } => Step::Continue,
    }
}

/// One client of the state port.
struct StateClient {
    id: u64,
    peer: SocketAddr,
    stream: TcpStream,
}

/// The state port: accepts up to 4 clients and pushes JOINT_FEEDBACK then ROBOT_STATUS to
/// each every period (§4.8).
fn state_loop(shared: Arc<Shared>, listener: TcpListener, period: Duration) {
    let mut clients: Vec<StateClient> = Vec::new();
    let mut next = Instant::now();
    let poll = Duration::from_secs_f64(POLL_S);
    while !shared.stopping() {
        accept_state_clients(&shared, &listener, &mut clients);
        let now = Instant::now();
        if now < next {
            thread::sleep((next - now).min(poll));
            continue;
        }
        next += period;
        if next < now {
            next = now + period;
        }
        let state = {
            let mut fw = shared.fw();
            let now_s = shared.clock.now_s();
            fw.state(now_s)
        };
        let Some((feedback, status)) = state else { continue };
        // A pulled cable: these cycles never reach anyone (a controller's would pile up in its
        // send buffer; the emulator drops them).
        if clients.is_empty() || shared.cable_pulled() {
            continue;
        }
        let mut fb = [0u8; MAX_FRAME_LEN];
        let mut st = [0u8; MAX_FRAME_LEN];
        let (Ok(nf), Ok(ns)) = (
            Message::topic(Body::JointFeedback(feedback)).encode_into(&mut fb),
            Message::topic(Body::RobotStatus(status)).encode_into(&mut st),
        ) else {
            shared.log("error: state port: cannot encode the state");
            continue;
        };
        clients.retain_mut(|c| {
            let sent = (&c.stream).write_all(&fb[..nf]).and_then(|_| (&c.stream).write_all(&st[..ns]));
            match sent {
                Ok(()) => true,
                Err(e) => {
                    shared.unregister(c.id);
                    let why = if matches!(e.kind(), io::ErrorKind::BrokenPipe | io::ErrorKind::ConnectionReset) {
                        "closed".to_string()
                    } else {
                        format!("lost: {e}")
                    };
                    shared.log(&format!("state client {} disconnected: {why}", c.peer));
                    false
                }
            }
        });
    }
    for c in clients {
        shared.unregister(c.id);
    }
}

fn accept_state_clients(shared: &Shared, listener: &TcpListener, clients: &mut Vec<StateClient>) {
    if shared.cable_pulled() {
        return;
    }
    // Bounded: a burst of connections is taken over several polls.
    for _ in 0..16 {
        let (stream, peer) = match listener.accept() {
            Ok(c) => c,
            Err(e) if e.kind() == io::ErrorKind::WouldBlock || e.kind() == io::ErrorKind::Interrupted => return,
            Err(e) => {
                shared.log(&format!("error: state port: accept failed: {e}"));
                return;
            }
        };
        if let Err(e) = configure(&stream) {
            shared.log(&format!("error: state client {peer}: cannot set up the socket: {e}"));
            continue;
        }
        if shared.accept_and_close(Port::State, &stream, peer) {
            continue;
        }
        if clients.len() >= STATE_CLIENTS {
            if shared.fw().queue_has_data() {
                shared.log(&format!(
                    "state client {peer} refused: {STATE_CLIENTS} are connected and the motion queue holds data"
                ));
                continue;
            }
            let old = clients.remove(0);
            shared.unregister(old.id);
            shared.log(&format!("state port: the oldest client {} is closed for the new one {peer}", old.peer));
        }
        let id = shared.new_id();
        shared.register(id, Port::State, &stream);
        shared.log(&format!("state client {peer} connected"));
        clients.push(StateClient { id, peer, stream });
    }
}

/// A control-port connection: lines in, one reply line each.
fn serve_control(shared: &Shared, mut stream: TcpStream) {
    let mut line: Vec<u8> = Vec::with_capacity(MAX_CONTROL_LINE);
    let mut overlong = false;
    let mut chunk = [0u8; 512];
    while !shared.stopping() {
        let n = match stream.read(&mut chunk) {
            Ok(0) => return,
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted || is_timeout(&e) => continue,
            Err(_) => return,
        };
        for &b in &chunk[..n] {
            if b != b'\n' {
                if line.len() < MAX_CONTROL_LINE {
                    line.push(b);
                } else {
                    overlong = true;
                }
                continue;
            }
            let reply = if overlong {
                format!("error line longer than {MAX_CONTROL_LINE} bytes")
            } else {
                match std::str::from_utf8(&line) {
                    Ok(text) if text.trim().is_empty() => String::new(),
                    Ok(text) => control_command(shared, text.trim()),
                    Err(_) => "error not UTF-8 text".to_string(),
                }
            };
            line.clear();
            overlong = false;
            if reply.is_empty() {
                continue;
            }
            if (&stream).write_all(format!("{reply}\n").as_bytes()).is_err() {
                return;
            }
        }
    }
}

const HELP: &str = "ok commands: estop on|off, alarm <code>, hold on|off, remote on|off, play on|off, \
servo on|off, stale <seconds>, offset <rad>, drop, enable-delay <seconds>, init-ros missing|present, \
cable pull|plug, reply bad-header|none|normal, accept-close on|off, wire-status <field> <int32>|clear, status, help";

fn on_off(arg: Option<&str>) -> Result<bool, String> {
    match arg {
        Some("on") => Ok(true),
        Some("off") => Ok(false),
        Some(other) => Err(format!("expected on or off, got '{other}'")),
        None => Err("expected on or off".to_string()),
    }
}

/// One of two words (`a` or `b`): true for `a`.
fn one_of(arg: Option<&str>, a: &str, b: &str) -> Result<bool, String> {
    match arg {
        Some(w) if w == a => Ok(true),
        Some(w) if w == b => Ok(false),
        Some(other) => Err(format!("expected {a} or {b}, got '{other}'")),
        None => Err(format!("expected {a} or {b}")),
    }
}

/// One control command; the reply line (without the newline).
fn control_command(shared: &Shared, text: &str) -> String {
    let mut words = text.split_whitespace();
    let cmd = words.next().unwrap_or("").to_ascii_lowercase();
    let arg = words.next();
    let arg2 = words.next();
    if words.next().is_some() || (arg2.is_some() && cmd != "wire-status") {
        return format!("error too many arguments for '{cmd}' (try help)");
    }
    let arg_lower = arg.map(|a| a.to_ascii_lowercase());
    let arg_lc = arg_lower.as_deref();
    let switch = |set: fn(&mut Firmware, f64, bool), what: &str| -> String {
        match on_off(arg_lc) {
            Ok(on) => {
                {
                    let mut fw = shared.fw();
                    set(&mut fw, shared.clock.now_s(), on);
                }
                let state = if on { "on" } else { "off" };
                shared.log(&format!("fault: {what} {state} (control port)"));
                format!("ok {what} {state}")
            }
            Err(e) => format!("error {what}: {e}"),
        }
    };
    match cmd.as_str() {
        "estop" => switch(Firmware::set_estop, "estop"),
        "hold" => switch(Firmware::set_hold, "hold"),
        "remote" => switch(Firmware::set_remote, "remote"),
        "play" => switch(Firmware::set_play, "play"),
        "servo" => switch(Firmware::set_servo_power, "servo"),
        "alarm" => match arg.map(str::parse::<i32>) {
            Some(Ok(code)) => {
                {
                    let mut fw = shared.fw();
                    fw.raise_alarm(shared.clock.now_s(), code);
                }
                shared.log(&format!("fault: alarm {code} (control port)"));
                format!("ok alarm {code}")
            }
            Some(Err(_)) => format!("error alarm: '{}' is not an int32 code", arg.unwrap_or("")),
            None => "error alarm: expected a code".to_string(),
        },
        "stale" => match arg.map(str::parse::<f64>) {
            Some(Ok(s)) if s.is_finite() && s > 0.0 && s <= 3600.0 => {
                {
                    let mut fw = shared.fw();
                    fw.inject_stale_state(shared.clock.now_s(), s);
                }
                shared.log(&format!("fault: no state for {s} s (control port)"));
                format!("ok stale {s}")
            }
            Some(_) => format!("error stale: '{}' must be seconds in (0, 3600]", arg.unwrap_or("")),
            None => "error stale: expected seconds".to_string(),
        },
        "offset" => match arg.map(str::parse::<f64>) {
            Some(Ok(x)) => {
                let set =
                    shared.fw().set_feedback_offset(crate::kinematics::JointVector::new(x, 0.0, 0.0, 0.0, 0.0, 0.0));
                match set {
                    Ok(()) => {
                        shared
                            .log(&format!("fault: joint 1 feedback {x} rad off the commanded position (control port)"));
                        format!("ok offset {x}")
                    }
                    Err(e) => format!("error offset: {e}"),
                }
            }
            _ => format!("error offset: '{}' must be radians (joint 1's feedback offset)", arg.unwrap_or("")),
        },
        "enable-delay" => match arg.map(str::parse::<f64>) {
            Some(Ok(s)) => match shared.fw().set_start_traj_mode_s(s) {
                Ok(()) => {
                    shared.log(&format!("fault: START_TRAJ_MODE takes {s} s (control port)"));
                    format!("ok enable-delay {s}")
                }
                Err(e) => format!("error enable-delay: {e}"),
            },
            _ => format!(
                "error enable-delay: '{}' must be seconds in [0, {}]",
                arg.unwrap_or(""),
                super::firmware::MAX_START_TRAJ_MODE_S
            ),
        },
        "init-ros" => match one_of(arg_lc, "present", "missing") {
            Ok(present) => {
                shared.fw().set_init_ros_job(present);
                let state = if present { "present" } else { "missing" };
                shared.log(&format!("fault: the INIT_ROS job is {state} (control port)"));
                format!("ok init-ros {state}")
            }
            Err(e) => format!("error init-ros: {e}"),
        },
        "cable" => match one_of(arg_lc, "pull", "plug") {
            Ok(pull) => {
                shared.cable_pulled.store(pull, Ordering::SeqCst);
                let state = if pull { "pull" } else { "plug" };
                shared.log(&format!(
                    "fault: cable {state} (control port): {}",
                    if pull { "no socket is read or written, nothing is closed" } else { "service resumes" }
                ));
                format!("ok cable {state}")
            }
            Err(e) => format!("error cable: {e}"),
        },
        "reply" => match arg_lc.and_then(ReplyMode::parse) {
            Some(mode) => {
                shared.fw().set_reply_mode(mode);
                shared.log(&format!("fault: motion replies {} (control port)", mode.name()));
                format!("ok reply {}", mode.name())
            }
            None => format!("error reply: expected bad-header, none or normal, got '{}'", arg.unwrap_or("")),
        },
        "accept-close" => match on_off(arg_lc) {
            Ok(on) => {
                shared.accept_close.store(on, Ordering::SeqCst);
                let state = if on { "on" } else { "off" };
                shared.log(&format!("fault: accept-close {state} (control port)"));
                format!("ok accept-close {state}")
            }
            Err(e) => format!("error accept-close: {e}"),
        },
        "wire-status" => wire_status_command(shared, arg_lc, arg2),
        "drop" if arg.is_none() => {
            let (n, kept) = shared.drop_connections();
            let kept = if kept > 0 { format!("; {kept} increments kept in the queue, not fed") } else { String::new() };
            shared.log(&format!("fault: dropped {n} connections (control port){kept}"));
            format!("ok drop {n}")
        }
        "status" if arg.is_none() => status_line(shared, &shared.fw()),
        "help" if arg.is_none() => HELP.to_string(),
        "drop" | "status" | "help" => format!("error '{cmd}' takes no argument"),
        _ => format!("error unknown command '{cmd}' (try help)"),
    }
}

/// `wire-status FIELD VALUE` / `wire-status clear`.
fn wire_status_command(shared: &Shared, field: Option<&str>, value: Option<&str>) -> String {
    let names: Vec<&str> = StatusField::ALL.iter().map(|f| f.name()).collect();
    match (field, value) {
        (Some("clear"), None) => {
            shared.fw().clear_wire_status();
            shared.log("fault: ROBOT_STATUS sent as it is (control port)");
            "ok wire-status clear".to_string()
        }
        (Some(name), Some(v)) => {
            let Some(f) = StatusField::parse(name) else {
                return format!("error wire-status: unknown field '{name}' (one of {})", names.join(", "));
            };
            match v.parse::<i32>() {
                Ok(v) => {
                    shared.fw().set_wire_status(f, Some(v));
                    shared.log(&format!("fault: ROBOT_STATUS {} sent as {v} (control port)", f.name()));
                    format!("ok wire-status {} {v}", f.name())
                }
                Err(_) => format!("error wire-status: '{v}' is not an int32 value for {}", f.name()),
            }
        }
        _ => format!("error wire-status: expected '<field> <int32>' (field one of {}) or 'clear'", names.join(", ")),
    }
}

/// The `status` reply, as of the firmware's last advance (the state port advances it every
/// period).
fn status_line(shared: &Shared, fw: &Firmware) -> String {
    let b = |x: bool| if x { "on" } else { "off" };
    let yes = |x: bool| if x { "yes" } else { "no" };
    let status = fw.robot_status();
    let input = |address: u32| fw.read_io(address).unwrap_or(0) == 1;
    let joints = |q: &crate::kinematics::JointVector| q.iter().map(|x| format!("{x:.6}")).collect::<Vec<_>>().join(",");
    let stop = fw.last_stop();
    let wire: Vec<String> = fw.wire_status().iter().map(|(f, v)| format!("{}:{v}", f.name())).collect();
    format!(
        "ok servo={} estop={} hold={} remote={} play={} alarm={} ready={} subcode={} traj_mode={} in_motion={} queue={} \
motion_connected={} starting={} enable_delay={} init_ros={} cable={} reply={} accept_close={} wire_status={} q=[{}] \
rest=[{}] stops={} stop_at=[{}] stop_rest=[{}]",
        b(fw.servo_on()),
        b(status.e_stopped == 1),
        b(input(io_address::HOLD)),
        b(input(io_address::REMOTE)),
        b(input(io_address::PLAY)),
        fw.alarm_code().unwrap_or(0),
        yes(fw.motion_ready()),
        fw.not_ready_subcode().unwrap_or(0),
        b(fw.trajectory_mode()),
        yes(fw.in_motion()),
        fw.queue_count(),
        yes(fw.motion_connected()),
        yes(fw.start_in_progress()),
        fw.config().start_traj_mode_s,
        if fw.init_ros_job() { "present" } else { "missing" },
        if shared.cable_pulled() { "pulled" } else { "plugged" },
        fw.reply_mode().name(),
        b(shared.accept_close.load(Ordering::SeqCst)),
        if wire.is_empty() { "none".to_string() } else { wire.join(",") },
        joints(&fw.plant().q()),
        joints(&fw.plant().rest_q()),
        stop.count,
        joints(&stop.at_q),
        joints(&stop.rest_q),
    )
}
