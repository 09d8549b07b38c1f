//! The PC side of MotoROS's TCP ports: [`TcpMotionLink`] for the request/reply ports (motion
//! 50240 and I/O 50242) and [`TcpStateSource`] for the pushed state port 50241
//! (`/work/shared/motoros-simple-message.md`, "fact sheet §n" below).
//!
//! - Both set TCP_NODELAY, as industrial_core's client does (§1.1).
//! - A request goes out in one `write` call of a frame encoded on the stack (§1.2: the driver
//!   sends each frame with a single send(); MotoROS takes each recv() as a whole message, so a
//!   frame the socket takes only in part breaks the link, `write_once`); the reply is read by its length prefix into a
//!   buffer the link owns, so the streaming hot path allocates nothing.
//! - Connection refused, unreachable or timed out: [`LinkError::Connect`] naming `host:port`.
//!   No reply within the reply timeout: [`LinkError::Timeout`]. EOF or reset:
//!   [`LinkError::Closed`]. A reply that does not decode: [`LinkError::Protocol`].
//! - Each request may carry its own reply bound ([`MotionLink::exchange_within`]: 0.5 s for a
//!   streamed point, 25 s for START_TRAJ_MODE); the bound covers the whole reply, however the
//!   peer drips its bytes. A reply that does not decode is named with its bytes (hex).
//! - A motion link that timed out, lost framing or got a reply that does not decode is out of
//!   step with the controller (a late reply would be taken for the answer to the next request,
//!   BUSY for SUCCESS), so it shuts its socket (the controller then sees the connection go and a reconnect is not refused as a
//!   second client, §1.1) and every later call fails: make a new link.
//! - The state source keeps a partly received frame across a timeout, so it stays usable after
//!   [`LinkError::Timeout`] (the controller just stopped pushing for a while).

use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

use super::link::{hex_words, LinkError, MotionLink, StateSource};
use crate::motoros::wire::simple_message::{
    body_length_from_prefix, Body, CodecError, Message, MAX_FRAME_LEN, PREFIX_LEN,
};

/// The shortest socket timeout used: `set_read_timeout` refuses a zero duration.
const MIN_TIMEOUT: Duration = Duration::from_millis(1);

/// `host:port` as people write it (`[::1]:50240` for an IPv6 literal).
fn peer_name(host: &str, port: u16) -> String {
    if host.contains(':') && !host.starts_with('[') {
        format!("[{host}]:{port}")
    } else {
        format!("{host}:{port}")
    }
}

/// Resolves `host` and connects to the first address that answers within `timeout` (each
/// address gets the whole timeout; a literal IP resolves to one address).
fn connect_stream(host: &str, port: u16, timeout: Duration, peer: &str) -> Result<TcpStream, LinkError> {
    let connect_err = |why: String| LinkError::Connect { peer: peer.to_string(), why };
    let addrs: Vec<SocketAddr> =
        (host, port).to_socket_addrs().map_err(|e| connect_err(format!("cannot resolve {host}: {e}")))?.collect();
    if addrs.is_empty() {
        return Err(connect_err(format!("{host} resolves to no address")));
    }
    let timeout = timeout.max(MIN_TIMEOUT);
    let mut last_why = String::new();
    for addr in &addrs {
        match TcpStream::connect_timeout(addr, timeout) {
            Ok(stream) => {
                stream.set_nodelay(true).map_err(|e| connect_err(format!("cannot set TCP_NODELAY: {e}")))?;
                return Ok(stream);
            }
            Err(e) if e.kind() == io::ErrorKind::TimedOut || e.kind() == io::ErrorKind::WouldBlock => {
                last_why = format!("no answer within {} s", timeout.as_secs_f64());
            }
            Err(e) => last_why = e.to_string(),
        }
    }
    Err(connect_err(last_why))
}

fn is_timeout(e: &io::Error) -> bool {
    matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut)
}

/// The whole frame in one `write` call (one send(), §1.2), retried only when interrupted before
/// any byte went. MotoROS takes each recv() as one whole message and does not wait for the rest
/// of a short one (MotionServer.c ~328-404): a frame the socket takes only in part cannot be
/// completed by a second write, so that is an error (`WriteZero`, naming both counts).
fn write_once(stream: &mut TcpStream, frame: &[u8]) -> io::Result<()> {
    loop {
        match stream.write(frame) {
            Ok(n) if n == frame.len() => return Ok(()),
            Ok(n) => {
                return Err(io::Error::new(
                    io::ErrorKind::WriteZero,
                    format!(
                        "the socket took {n} of the frame's {} bytes in one write; the controller takes each recv as a whole message, so the rest cannot follow",
                        frame.len()
                    ),
                ))
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
}

fn is_closed(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::UnexpectedEof
            | io::ErrorKind::ConnectionReset
            | io::ErrorKind::ConnectionAborted
            | io::ErrorKind::BrokenPipe
            | io::ErrorKind::NotConnected
    )
}

/// Reads frames by their length prefix into an owned buffer, keeping a partly received frame
/// across read timeouts (the bytes already read are never lost).
struct FrameReader {
    buf: [u8; MAX_FRAME_LEN],
    /// Bytes of the current frame received so far.
    have: usize,
}

/// Why [`FrameReader::read`] returned without a frame.
enum ReadError {
    /// Nothing more arrived before the socket's read timeout (a partial frame is kept).
    Timeout,
    /// EOF, or the connection was reset.
    Closed,
    /// A length prefix that no simple_message frame has (the prefix's bytes): the stream is out
    /// of step.
    Framing(CodecError, Vec<u8>),
    Io(io::Error),
}

impl FrameReader {
    fn new() -> FrameReader {
        FrameReader { buf: [0; MAX_FRAME_LEN], have: 0 }
    }

    /// The next whole frame (prefix included) as `&self.buf[..n]`, returns n. With a
    /// `deadline`, each read waits at most until then (a peer that drips bytes cannot stretch
    /// the wait).
    fn read(&mut self, stream: &mut TcpStream, deadline: Option<Instant>) -> Result<usize, ReadError> {
        loop {
            let want = if self.have < PREFIX_LEN {
                PREFIX_LEN
            } else {
                let prefix = self.buf[..PREFIX_LEN].try_into().expect("4 bytes");
                match body_length_from_prefix(prefix) {
                    Ok(length) => PREFIX_LEN + length,
                    Err(e) => {
                        self.have = 0;
                        return Err(ReadError::Framing(e, self.buf[..PREFIX_LEN].to_vec()));
                    }
                }
            };
            if self.have == want && want > PREFIX_LEN {
                self.have = 0;
                return Ok(want);
            }
            if let Some(d) = deadline {
                let left = d.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    return Err(ReadError::Timeout);
                }
                if let Err(e) = stream.set_read_timeout(Some(left.max(MIN_TIMEOUT))) {
                    return Err(ReadError::Io(e));
                }
            }
            match stream.read(&mut self.buf[self.have..want]) {
                Ok(0) => return Err(ReadError::Closed),
                Ok(n) => self.have += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) if is_timeout(&e) => return Err(ReadError::Timeout),
                Err(e) if is_closed(&e) => return Err(ReadError::Closed),
                Err(e) => return Err(ReadError::Io(e)),
            }
        }
    }

    fn frame(&self, n: usize) -> &[u8] {
        &self.buf[..n]
    }
}

/// A request/reply connection to the motion port (50240) or the I/O port (50242).
pub struct TcpMotionLink {
    stream: TcpStream,
    peer: String,
    reply_timeout: Duration,
    reader: FrameReader,
    /// Set once the link is out of step with the controller (after a timeout or a framing error).
    broken: Option<String>,
}

impl TcpMotionLink {
    /// Connects to `host:port` within `connect_timeout`; each reply must come within
    /// `reply_timeout` (also the limit for sending a request).
    pub fn connect(
        host: &str,
        port: u16,
        connect_timeout: Duration,
        reply_timeout: Duration,
    ) -> Result<TcpMotionLink, LinkError> {
        let peer = peer_name(host, port);
        let stream = connect_stream(host, port, connect_timeout, &peer)?;
        let reply_timeout = reply_timeout.max(MIN_TIMEOUT);
        let setup =
            stream.set_read_timeout(Some(reply_timeout)).and_then(|_| stream.set_write_timeout(Some(reply_timeout)));
        if let Err(e) = setup {
            return Err(LinkError::Connect { peer, why: format!("cannot set socket timeouts: {e}") });
        }
        Ok(TcpMotionLink { stream, peer, reply_timeout, reader: FrameReader::new(), broken: None })
    }

    /// Marks the link unusable, closes the socket, and returns `e`.
    fn break_with(&mut self, e: LinkError) -> LinkError {
        self.broken = Some(e.to_string());
        let _ = self.stream.shutdown(Shutdown::Both);
        e
    }
}

impl MotionLink for TcpMotionLink {
    fn exchange(&mut self, request: &Message) -> Result<Message, LinkError> {
        let timeout = self.reply_timeout;
        self.exchange_within(request, timeout)
    }

    /// Any failure (no reply in time, EOF, a reply that does not decode) leaves the link out
    /// of step: its socket is shut and every later call fails (make a new link). A reply that
    /// does not decode is named with its bytes (hex, at most 80).
    fn exchange_within(&mut self, request: &Message, timeout: Duration) -> Result<Message, LinkError> {
        if let Some(why) = &self.broken {
            return Err(LinkError::Io {
                peer: self.peer.clone(),
                why: format!("link unusable after an earlier error ({why}); reconnect"),
            });
        }
        let timeout = timeout.max(MIN_TIMEOUT);
        let mut out = [0u8; MAX_FRAME_LEN];
        let n = request.encode_into(&mut out).map_err(|e| LinkError::protocol(&self.peer, &e))?;
        let _ = self.stream.set_write_timeout(Some(timeout));
        let deadline = Instant::now() + timeout;
        if let Err(e) = write_once(&mut self.stream, &out[..n]) {
            let err = if is_timeout(&e) {
                LinkError::Timeout { peer: self.peer.clone(), after_s: timeout.as_secs_f64() }
            } else if is_closed(&e) {
                LinkError::Closed { peer: self.peer.clone() }
            } else {
                LinkError::Io { peer: self.peer.clone(), why: e.to_string() }
            };
            return Err(self.break_with(err));
        }
        let err = match self.reader.read(&mut self.stream, Some(deadline)) {
            Ok(len) => match Message::decode(self.reader.frame(len)) {
                Ok(m) => return Ok(m),
                Err(e) => LinkError::Protocol {
                    peer: self.peer.clone(),
                    why: format!("{e}; bytes: {}", hex_words(self.reader.frame(len))),
                },
            },
            Err(ReadError::Timeout) => LinkError::Timeout { peer: self.peer.clone(), after_s: timeout.as_secs_f64() },
            Err(ReadError::Closed) => LinkError::Closed { peer: self.peer.clone() },
            Err(ReadError::Framing(e, prefix)) => {
                LinkError::Protocol { peer: self.peer.clone(), why: format!("{e}; bytes: {}", hex_words(&prefix)) }
            }
            Err(ReadError::Io(e)) => LinkError::Io { peer: self.peer.clone(), why: e.to_string() },
        };
        Err(self.break_with(err))
    }

    fn peer(&self) -> String {
        self.peer.clone()
    }

    /// A non-blocking peek: EOF or a reset means the controller closed the connection; bytes
    /// waiting while no request is out mean the link is out of step (also not alive).
    fn is_alive(&mut self) -> bool {
        if self.broken.is_some() {
            return false;
        }
        if self.stream.set_nonblocking(true).is_err() {
            return false;
        }
        let mut byte = [0u8; 1];
        let alive = match self.stream.peek(&mut byte) {
            Ok(0) => false,
            Ok(_) => false,
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => true,
            Err(_) => false,
        };
        if self.stream.set_nonblocking(false).is_err() {
            return false;
        }
        if !alive {
            self.broken = Some(format!("connection to {} closed by the controller", self.peer));
        }
        alive
    }
}

/// The state port (50241): JOINT_FEEDBACK (15), JOINT_FEEDBACK_EX (2017, multi-group
/// controllers) and ROBOT_STATUS (13) as MotoROS pushes them (§4.8); other types are skipped.
pub struct TcpStateSource {
    stream: TcpStream,
    peer: String,
    state_timeout: Duration,
    reader: FrameReader,
    broken: Option<String>,
}

impl TcpStateSource {
    /// Connects to `host:port` within `connect_timeout`; [`StateSource::recv`] fails with
    /// [`LinkError::Timeout`] when no state message arrives within `state_timeout`.
    pub fn connect(
        host: &str,
        port: u16,
        connect_timeout: Duration,
        state_timeout: Duration,
    ) -> Result<TcpStateSource, LinkError> {
        let peer = peer_name(host, port);
        let stream = connect_stream(host, port, connect_timeout, &peer)?;
        let state_timeout = state_timeout.max(MIN_TIMEOUT);
        if let Err(e) = stream.set_read_timeout(Some(state_timeout)) {
            return Err(LinkError::Connect { peer, why: format!("cannot set the read timeout: {e}") });
        }
        Ok(TcpStateSource { stream, peer, state_timeout, reader: FrameReader::new(), broken: None })
    }

    fn timeout_error(&self) -> LinkError {
        LinkError::Timeout { peer: self.peer.clone(), after_s: self.state_timeout.as_secs_f64() }
    }

    fn break_with(&mut self, e: LinkError) -> LinkError {
        self.broken = Some(e.to_string());
        let _ = self.stream.shutdown(Shutdown::Both);
        e
    }
}

impl StateSource for TcpStateSource {
    fn recv(&mut self) -> Result<Body, LinkError> {
        if let Some(why) = &self.broken {
            return Err(LinkError::Io {
                peer: self.peer.clone(),
                why: format!("state link unusable after an earlier error ({why}); reconnect"),
            });
        }
        let deadline = Instant::now() + self.state_timeout;
        let mut timeout_changed = false;
        let result = loop {
            match self.reader.read(&mut self.stream, None) {
                Ok(len) => match Message::decode(self.reader.frame(len)) {
                    Ok(Message {
                        body: body @ (Body::JointFeedback(_) | Body::JointFeedbackEx(_) | Body::RobotStatus(_)),
                        ..
                    }) => break Ok(body),
                    // Another whole frame (a known or unknown type): skip it, stay in step.
                    Ok(_) | Err(CodecError::UnknownType { .. }) => {}
                    Err(e) => {
                        break Err(LinkError::Protocol {
                            peer: self.peer.clone(),
                            why: format!("{e}; bytes: {}", hex_words(self.reader.frame(len))),
                        })
                    }
                },
                Err(ReadError::Timeout) => break Err(self.timeout_error()),
                Err(ReadError::Closed) => {
                    let err = LinkError::Closed { peer: self.peer.clone() };
                    break Err(self.break_with(err));
                }
                Err(ReadError::Framing(e, prefix)) => {
                    let err = LinkError::Protocol {
                        peer: self.peer.clone(),
                        why: format!("{e}; bytes: {}", hex_words(&prefix)),
                    };
                    break Err(self.break_with(err));
                }
                Err(ReadError::Io(e)) => {
                    let err = LinkError::Io { peer: self.peer.clone(), why: e.to_string() };
                    break Err(self.break_with(err));
                }
            }
            // Skipped a frame: what is left of this call's timeout bounds the next read.
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break Err(self.timeout_error());
            }
            timeout_changed = true;
            if let Err(e) = self.stream.set_read_timeout(Some(left.max(MIN_TIMEOUT))) {
                let err = LinkError::Io { peer: self.peer.clone(), why: e.to_string() };
                break Err(self.break_with(err));
            }
        };
        if timeout_changed && self.broken.is_none() {
            let _ = self.stream.set_read_timeout(Some(self.state_timeout));
        }
        result
    }

    fn peer(&self) -> String {
        self.peer.clone()
    }
}
