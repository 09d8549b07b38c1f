//! The state port (§4.8): up to 4 clients (the oldest closed for a fifth, unless the motion
//! queue holds data), each period a JOINT_FEEDBACK per control group, a JOINT_FEEDBACK_EX with
//! 2 or more groups, then ROBOT_STATUS to each, each message its own write as MotoROS' own
//! send() per message (StateServer.c ~132-175, [`StateCycle`]).

use std::io::{self, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};

use super::shared::Shared;
use super::{configure, Port, POLL_S, STATE_CLIENTS};
use crate::motoros::emulator::firmware::{StateCycle, MAX_CONTROL_GROUPS};
use crate::motoros::wire::simple_message::MAX_FRAME_LEN;

/// Messages of one state cycle at most: a JOINT_FEEDBACK per group, the JOINT_FEEDBACK_EX, the
/// status.
const CYCLE_MESSAGES: usize = MAX_CONTROL_GROUPS + 2;

/// One client of the state port.
struct StateClient {
    id: u64,
    peer: SocketAddr,
    stream: TcpStream,
}

/// The state port: accepts up to 4 clients and pushes one state cycle ([`StateCycle`]) to
/// each every period (§4.8).
pub(super) fn state_loop(shared: Arc<Shared>, listener: TcpListener, period: Duration) {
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
        let cycle = {
            let mut fw = shared.fw();
            let now_s = shared.clock.now_s();
            fw.state_cycle(now_s)
        };
        let Some(cycle) = cycle else { continue };
        // A pulled cable: these cycles never reach anyone (a controller's would pile up in its
        // send buffer; the emulator drops them).
        if clients.is_empty() || shared.cable_pulled() {
            continue;
        }
        let mut frames = [[0u8; MAX_FRAME_LEN]; CYCLE_MESSAGES];
        let mut lens = [0usize; CYCLE_MESSAGES];
        if !encode_cycle(&cycle, &mut frames, &mut lens) {
            shared.log("error: state port: cannot encode the state");
            continue;
        }
        let n = cycle.len();
        clients.retain_mut(|c| {
            let sent = frames[..n].iter().zip(&lens[..n]).try_for_each(|(f, len)| (&c.stream).write_all(&f[..*len]));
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

/// Encodes the cycle's messages into `frames` (their lengths into `lens`), in order; false when
/// one does not fit (never for these sizes).
fn encode_cycle(
    cycle: &StateCycle,
    frames: &mut [[u8; MAX_FRAME_LEN]; CYCLE_MESSAGES],
    lens: &mut [usize; CYCLE_MESSAGES],
) -> bool {
    for (k, (frame, len)) in frames.iter_mut().zip(lens.iter_mut()).enumerate().take(cycle.len()) {
        match cycle.message(k).map(|m| m.encode_into(frame)) {
            Some(Ok(n)) => *len = n,
            _ => return false,
        }
    }
    true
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
