//! One motion or I/O connection (§1.2): each recv() framed as MotoROS frames it (one recv, one
//! message: sized by its type, a short one answered INVALID 3001 and dropped, a surplus the start
//! of the next), each message through the firmware, its reply out in one write, a deferred
//! START_TRAJ_MODE waited for, and how the connection ended.

use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream};
use std::sync::atomic::Ordering;
use std::thread;
use std::time::Duration;

use super::shared::Shared;
use super::{Port, POLL_S};
use crate::motoros::emulator::firmware::{
    io_message_len, motion_message_len, MotionOutcome, MOTION_SLOT_HOLD_S, RECV_BUFFER_LEN,
};
use crate::motoros::wire::simple_message::{HEADER_LEN, MAX_FRAME_LEN, PREFIX_LEN};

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

pub(super) fn is_timeout(e: &io::Error) -> bool {
    matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut)
}

/// What the frame handler asks for.
enum Step {
    Continue,
    End(End),
}

/// Serves one motion or I/O connection: each recv() through MotoROS' framing
/// ([`take_received`]), the firmware, replies out.
pub(super) fn serve_requests(shared: &Shared, mut stream: TcpStream, port: Port, id: u64, peer: SocketAddr) {
    // MotoROS' receive buffer; `have` bytes of it are the surplus kept from the last recv.
    let mut buf = [0u8; RECV_BUFFER_LEN];
    let mut have = 0usize;
    let end = loop {
        if shared.stopping() {
            break End::Shutdown;
        }
        if shared.cable_pulled() {
            // Nothing is read (what the client sends waits in the socket, as TCP retransmits
            // it after a plug).
            if !shared.wait_for_cable() {
                break End::Shutdown;
            }
            continue;
        }
        match stream.read(&mut buf[have..]) {
            Ok(0) => break End::Eof,
            Ok(n) => {
                have += n;
                if let Step::End(e) = take_received(shared, &mut stream, port, id, peer, &mut buf, &mut have) {
                    break e;
                }
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted || is_timeout(&e) => {}
            Err(e) => break End::Error(e),
        }
    };
    if port == Port::Motion && matches!(end, End::ClosedByFirmware) {
        // MotoROS closes the socket when its slot is freed, after the hold (MotionServer.c
        // ~415-418): a client that reconnects on the close finds the slot free.
        thread::sleep(Duration::from_secs_f64(MOTION_SLOT_HOLD_S));
    }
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

/// The bytes of one recv() (after the surplus kept from the last one) as MotoROS takes them
/// (`Ros_MotionServer_WaitForSimpleMsg`, MotionServer.c ~328-404; `Ros_IoServer_WaitForSimpleMsg`,
/// IoServer.c ~237-311, the same): the recv is the start of a message, sized by its `msg_type`
/// ([`motion_message_len`] / [`io_message_len`]; the length field is ignored).
/// - Fewer bytes than that (or than the 16 of prefix and header), or an unknown type: the
///   firmware answers them as they are (INVALID 3001 / 3003) and every byte is dropped; the
///   connection stays open. MotoROS does not wait for the rest: a frame split over two recvs
///   gets 3001 for its head, and its tail is taken as a message of its own.
/// - More: the message is handled and the surplus is the start of the next one, handled at once
///   while it holds a whole message (or 16 bytes of an unknown type), else kept in `buf` for the
///   next recv to complete. (MotoROS appends that recv at `&receiveMsg + partialMsgByteCount`,
///   pointer arithmetic in whole messages, ~333: outside its buffer, undefined; the emulator
///   appends it to the surplus, as the code means to. A driver that waits for each reply, ours
///   and motoman_driver, never sends a surplus.)
fn take_received(
    shared: &Shared,
    stream: &mut TcpStream,
    port: Port,
    id: u64,
    peer: SocketAddr,
    buf: &mut [u8; RECV_BUFFER_LEN],
    have: &mut usize,
) -> Step {
    let message_len = match port {
        Port::Motion => motion_message_len,
        _ => io_message_len,
    };
    loop {
        let held = &buf[..*have];
        let Some(len) = message_len(held).filter(|len| *len <= held.len()) else {
            // One recv, one message: short or unknown, answered as it is, then dropped.
            let n = *have;
            *have = 0;
            shared.log(&format!(
                "{} client {peer}: a recv of {n} bytes is not a whole message of a known type: answered as it is (INVALID 3001 short / 3003 unknown type), dropped",
                port.name()
            ));
            return handle_frame(shared, stream, port, id, &buf[..n]);
        };
        if let Step::End(e) = handle_frame(shared, stream, port, id, &buf[..len]) {
            return Step::End(e);
        }
        buf.copy_within(len..*have, 0);
        *have -= len;
        let rest = &buf[..*have];
        let whole_next = rest.len() >= PREFIX_LEN + HEADER_LEN && message_len(rest).map_or(true, |n| n <= rest.len());
        if !whole_next {
            return Step::Continue;
        }
    }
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
