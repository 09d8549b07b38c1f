//! One motion or I/O connection (§1.2): frames by the length prefix (garbage and partial
//! frames as MotoROS takes them), each through the firmware, its reply out in one write, a
//! deferred START_TRAJ_MODE waited for, and how the connection ended.

use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream};
use std::sync::atomic::Ordering;
use std::thread;
use std::time::{Duration, Instant};

use super::shared::Shared;
use super::{Port, PARTIAL_FRAME_TIMEOUT_S, POLL_S};
use crate::motoros::emulator::firmware::{MotionOutcome, MOTION_SLOT_HOLD_S};
use crate::motoros::wire::simple_message::{MAX_FRAME_LEN, PREFIX_LEN};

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

/// Serves one motion or I/O connection: frames in, firmware, replies out.
pub(super) fn serve_requests(shared: &Shared, mut stream: TcpStream, port: Port, id: u64, peer: SocketAddr) {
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
