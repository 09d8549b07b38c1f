//! # The emulated YRC1000micro's TCP side
//!
//! MotoROS's three servers (`/work/shared/motoros-simple-message.md`, "fact sheet §n" below)
//! around the sans-IO [`Firmware`], plus a control port of ours for fault injection. Threads
//! share the firmware as `Arc<Mutex<Firmware>>` and read time from a [`Clock`] (the wall clock
//! in production).
//!
//! | port (default) | clients | what it does |
//! |---|---|---|
//! | motion 50240 | 1 | each recv() is a message, sized by its type (below); each goes to [`Firmware::motion_frame`]; its reply is one write |
//! | state 50241 | 4 | every `state_period_s` (25 ms, §4.8): JOINT_FEEDBACK (15) then ROBOT_STATUS (13), each its own write; nothing while [`Firmware::state`] is None (stale state injected) |
//! | I/O 50242 | 1 | request/reply through [`Firmware::io_frame`] |
//! | control 50243 | 8 | text commands (below); binds loopback by default like the others |
//!
//! ## Connections (§1.1)
//! - TCP_NODELAY on every accepted socket. SO_KEEPALIVE, which MotoROS also sets, is not
//!   available in std and is not set.
//! - A client beyond a port's limit (a second on motion or I/O, a fifth on state): if the
//!   motion queue holds data ([`Firmware::queue_has_data`]) the new socket is closed at once;
//!   otherwise the oldest connection is closed and the new one served. The motion slot stays
//!   taken for 50 ms after its connection ended ([`Firmware::motion_connection_offered`]; MotoROS'
//!   `Ros_Sleep(50)` before `Ros_MotionServer_StopConnection`, MotionServer.c ~415-418): a motion
//!   client that comes meanwhile while the queue holds data is closed at once (~103-110). When
//!   the firmware closes the connection itself, its socket is closed at the end of that hold.
//! - A motion client that goes away (EOF, reset, taken over, `drop`) is
//!   [`Firmware::motion_connection_closed`]: as in MotoROS, no increment is fed any more, but the
//!   queue, trajectory mode and `motion_possible` stay; the next accepted motion client is
//!   [`Firmware::motion_connection_opened`] and plays what is left unless it sends STOP_MOTION
//!   first. When the firmware itself closes the connection (DISCONNECT, or a type MotoROS
//!   closes on) it has done that already.
//! - START_TRAJ_MODE answered [`MotionOutcome::Deferred`](super::firmware::MotionOutcome::Deferred): the connection's thread waits (reads
//!   nothing, as MotoROS' one task per connection) with the firmware lock free, then sends the
//!   reply of [`Firmware::motion_deferred`].
//!
//! ## Framing on the request/reply ports (§1.2)
//! As MotoROS (`Ros_MotionServer_WaitForSimpleMsg`, MotionServer.c ~328-404; IoServer.c
//! ~237-311): one recv() is one message, sized by its `msg_type` (the length field is ignored).
//! A recv shorter than its type needs, or than 16 bytes, gets INVALID 3001 from the firmware and
//! is dropped, at once: nothing waits for the rest, so a frame split over two writes with a
//! pause between them gets 3001 for its head and its tail is judged as a message of its own
//! (usually 3001 or 3003); the connection stays open. An unknown type gets 3003 and is dropped.
//! Bytes past a whole message start the next one.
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
//! | `energy-saving on\|off` | energy saving now (with the servos on: `drives_powered` 0, `motion_possible` 1, a slow sequence 0; [`Firmware::set_energy_saving`]) / off |
//! | `stale <seconds>` | publish no state for that long (0 < s <= 3600) |
//! | `offset <rad>` | joint 1's published feedback that far off the commanded position (an encoder offset: a start point taken from it gets 3011); `offset 0` ends it |
//! | `drop` | close every motion, state and I/O connection now (with FIN); the motion queue is kept |
//! | `enable-delay <s>` | START_TRAJ_MODE takes s seconds from now on (0..=60) |
//! | `init-ros missing\|present` | the INIT_ROS job missing: START_TRAJ_MODE answers NOT_READY 5008 after its wait |
//! | `cable pull\|plug` | a pulled cable without FIN: no socket is read or written and nothing accepted (control port excepted), nothing closed, the firmware goes on (plays its queue); `plug` resumes on the same sockets |
//! | `reply bad-header\|none\|normal` | each motion reply from now on: comm_type 3 with reply_code 0 / not sent / normal ([`super::firmware::ReplyMode`]) |
//! | `accept-close on\|off` | the motion and state ports accept each connection and close it at once (logged 1st, 8th, 16th, ... time) |
//! | `wire-status <field> <int32>` / `wire-status clear` | send a raw value for a ROBOT_STATUS field (drives_powered, e_stopped, error_code, in_error, in_motion, mode, motion_possible) |
//! | `reject-increment` | the controller refuses the next increment fed: the firmware stops, NOT_READY 5012 until START_TRAJ_MODE |
//! | `status` | `ok servo=on estop=off hold=off remote=on play=on alarm=0 ready=no subcode=5008 traj_mode=off in_motion=no queue=0 motion_connected=no starting=no enable_delay=1.5 init_ros=present cable=plugged reply=normal accept_close=off wire_status=none q=[..6 rad..] rest=[..6 rad..] stops=0 stop_at=[..6 rad..] stop_rest=[..6 rad..] energy_saving=off` (`queue` in increments; `rest`: where the arm comes to rest if no further increment is fed; `stops`: how often the queue was emptied, `stop_at`/`stop_rest` where the arm was at the last time and where that stop brings it to rest) |
//! | `help` | `ok commands: ...` |
//!
//! Nothing here panics on client input. A poisoned firmware mutex is reported once and its data
//! used on; a connection thread that fails is reported and the other ports keep serving.
//!
//! | module | one idea |
//! |---|---|
//! | [`shared`] | what every thread shares: the firmware lock, the registry of connections, the port slots, the fault switches |
//! | [`accept`] | the listeners of the motion, I/O and control ports: client limits, slots, one thread per connection |
//! | [`requests`] | a motion or I/O connection: framing by the length prefix, the firmware, replies, how it ended |
//! | [`state`] | the state port: up to 4 clients, JOINT_FEEDBACK and ROBOT_STATUS every period |
//! | [`control`] | the control port: its text commands and the `status` line |

use std::io;
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use super::firmware::Firmware;
use super::sim_link::{Clock, STATE_PERIOD_S};
use crate::motoros::wire::simple_message::port;

mod accept;
mod control;
mod requests;
mod shared;
mod state;

use accept::accept_loop;
use shared::Shared;
use state::state_loop;

/// How often an idle listener looks for a new client, and the read timeout after which a
/// connection thread checks for shutdown (s).
pub const POLL_S: f64 = 0.005;
/// Read timeout of connection sockets: the longest a connection thread takes to see shutdown.
const READ_POLL: Duration = Duration::from_millis(20);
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
