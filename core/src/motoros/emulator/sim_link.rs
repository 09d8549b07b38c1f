//! In-process links to the simulated controller ([`Firmware`] behind an `Arc<Mutex<_>>`): the
//! motion port, the I/O port and the state port as [`MotionLink`] / [`StateSource`], so the
//! PC-side driver runs unchanged against the firmware without sockets. Every message goes
//! through its encoded bytes (encode, firmware, decode), so the codec is exercised as on TCP.
//!
//! Time comes from a [`Clock`]: the wall clock (state every 25 ms of real time, the source
//! sleeps), or a manual clock that the state source itself advances tick by tick, so tests run in
//! simulated time without sleeping.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use super::firmware::{Firmware, MotionOutcome};
use crate::motoros::driver::link::{LinkError, MotionLink, StateSource};
use crate::motoros::wire::simple_message::{Body, Message, MAX_FRAME_LEN};

/// The state period of MotoROS (s, fact sheet §4.8).
pub const STATE_PERIOD_S: f64 = 0.025;
/// What [`LinkError::Timeout`] reports when the firmware sends no reply (s): the driver's
/// usual receive timeout.
pub const NO_REPLY_TIMEOUT_S: f64 = 1.0;

/// Where link time comes from (s).
#[derive(Clone, Debug)]
pub enum Clock {
    /// Seconds since this instant.
    Wall(Instant),
    /// Simulated seconds, shared; only moves forward.
    Manual(Arc<Mutex<f64>>),
}

impl Clock {
    /// A wall clock starting at 0 now.
    pub fn wall() -> Clock {
        Clock::Wall(Instant::now())
    }

    /// A manual clock at `t0_s`.
    pub fn manual(t0_s: f64) -> Clock {
        Clock::Manual(Arc::new(Mutex::new(t0_s)))
    }

    /// The time now (s).
    pub fn now_s(&self) -> f64 {
        match self {
            Clock::Wall(t0) => t0.elapsed().as_secs_f64(),
            Clock::Manual(t) => *lock(t),
        }
    }

    /// Manual: move the clock to `t_s` (never backwards; a non-finite value is ignored).
    /// Wall: nothing (real time cannot be set).
    pub fn advance_to(&self, t_s: f64) {
        if let Clock::Manual(t) = self {
            let mut now = lock(t);
            if t_s.is_finite() && t_s > *now {
                *now = t_s;
            }
        }
    }

    pub fn is_manual(&self) -> bool {
        matches!(self, Clock::Manual(_))
    }
}

/// A poisoned lock still guards valid data here (every update is a plain assignment).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Encodes `m` and decodes the bytes again, as the far end of a socket would.
fn through_bytes(buf: &mut [u8; MAX_FRAME_LEN], m: &Message, peer: &str) -> Result<Message, LinkError> {
    let n = m.encode_into(buf).map_err(|e| LinkError::protocol(peer, &e))?;
    Message::decode(&buf[..n]).map_err(|e| LinkError::protocol(peer, &e))
}

/// The motion port (50240) in-process. A new link is a new motion connection
/// ([`Firmware::motion_connection_opened`]: the firmware feeds increments again, and a link still
/// open before is taken over; [`SimMotionLink::offered`] applies MotoROS' accept rule instead). Closed after the firmware closes it (DISCONNECT, a type MotoROS
/// closes on); [`SimMotionLink::reconnect`] opens it again. Dropping an open link is the client
/// going away ([`Firmware::motion_connection_ended`]: the queue is kept, nothing is fed). A
/// command that takes time (START_TRAJ_MODE) is waited for: with a manual clock the link moves
/// the clock to its end, with the wall clock it sleeps.
pub struct SimMotionLink {
    fw: Arc<Mutex<Firmware>>,
    clock: Clock,
    open: bool,
    /// The firmware's number of this link's connection.
    connection: u64,
    buf: [u8; MAX_FRAME_LEN],
}

impl SimMotionLink {
    pub fn new(fw: Arc<Mutex<Firmware>>, clock: Clock) -> SimMotionLink {
        let connection = lock(&fw).motion_connection_opened(clock.now_s());
        SimMotionLink { fw, clock, open: true, connection, buf: [0; MAX_FRAME_LEN] }
    }

    /// A new link as MotoROS takes a connection over TCP ([`Firmware::motion_connection_offered`]):
    /// while the motion slot is taken (a connection stands, or one ended less than 50 ms ago)
    /// and the queue holds data, the link is closed at once (its first exchange is
    /// [`LinkError::Closed`]); otherwise as [`SimMotionLink::new`].
    pub fn offered(fw: Arc<Mutex<Firmware>>, clock: Clock) -> SimMotionLink {
        let connection = lock(&fw).motion_connection_offered(clock.now_s());
        SimMotionLink {
            fw,
            clock,
            open: connection.is_some(),
            connection: connection.unwrap_or(0),
            buf: [0; MAX_FRAME_LEN],
        }
    }

    /// Connect again (after a close; an open link is closed first).
    pub fn reconnect(&mut self) {
        let now = self.clock.now_s();
        let mut fw = lock(&self.fw);
        if self.open {
            fw.motion_connection_ended(now, self.connection);
        }
        self.connection = fw.motion_connection_opened(now);
        self.open = true;
    }

    /// Waits for a deferred command's outcome (§3.1 START_TRAJ_MODE).
    fn wait_deferred(&mut self, mut ready_at_s: f64) -> MotionOutcome {
        loop {
            match &self.clock {
                Clock::Manual(_) => self.clock.advance_to(ready_at_s),
                Clock::Wall(_) => {
                    let left = ready_at_s - self.clock.now_s();
                    if left > 0.0 {
                        std::thread::sleep(Duration::from_secs_f64(left.min(0.05)));
                    }
                }
            }
            let now = self.clock.now_s();
            let mut fw = lock(&self.fw);
            if let Some(outcome) = fw.motion_deferred(now) {
                return outcome;
            }
            // Not yet (the firmware's time is the latest seen): look again shortly.
            ready_at_s = ready_at_s.max(fw.time_s()) + 1e-3;
        }
    }

    pub fn is_open(&self) -> bool {
        self.open
    }

    /// Sends raw bytes (a frame the codec would not build: short, unknown type) and returns the
    /// firmware's answer, decoded.
    pub fn exchange_raw(&mut self, frame: &[u8]) -> Result<Message, LinkError> {
        if !self.open {
            return Err(LinkError::Closed { peer: self.peer() });
        }
        let mut outcome = lock(&self.fw).motion_frame(self.clock.now_s(), frame);
        if let MotionOutcome::Deferred { ready_at_s } = outcome {
            outcome = self.wait_deferred(ready_at_s);
        }
        match outcome {
            MotionOutcome::Reply(m) => {
                let peer = self.peer();
                through_bytes(&mut self.buf, &m, &peer)
            }
            MotionOutcome::NoReply => Err(LinkError::Timeout { peer: self.peer(), after_s: NO_REPLY_TIMEOUT_S }),
            MotionOutcome::Close => {
                self.open = false;
                Err(LinkError::Closed { peer: self.peer() })
            }
            // wait_deferred gives only final outcomes; were it not so, no reply came.
            MotionOutcome::Deferred { .. } => {
                Err(LinkError::Timeout { peer: self.peer(), after_s: NO_REPLY_TIMEOUT_S })
            }
        }
    }
}

impl MotionLink for SimMotionLink {
    fn exchange(&mut self, request: &Message) -> Result<Message, LinkError> {
        let mut out = [0u8; MAX_FRAME_LEN];
        let n = request.encode_into(&mut out).map_err(|e| LinkError::protocol(&self.peer(), &e))?;
        self.exchange_raw(&out[..n])
    }

    fn is_alive(&mut self) -> bool {
        self.is_open()
    }

    fn peer(&self) -> String {
        "in-process firmware (motion port)".to_string()
    }
}

impl Drop for SimMotionLink {
    fn drop(&mut self) {
        if self.open {
            let now = self.clock.now_s();
            lock(&self.fw).motion_connection_ended(now, self.connection);
        }
    }
}

/// The I/O port (50242) in-process: the firmware always answers.
pub struct SimIoLink {
    fw: Arc<Mutex<Firmware>>,
    clock: Clock,
    buf: [u8; MAX_FRAME_LEN],
}

impl SimIoLink {
    pub fn new(fw: Arc<Mutex<Firmware>>, clock: Clock) -> SimIoLink {
        SimIoLink { fw, clock, buf: [0; MAX_FRAME_LEN] }
    }

    /// Sends raw bytes and returns the firmware's reply, decoded.
    pub fn exchange_raw(&mut self, frame: &[u8]) -> Result<Message, LinkError> {
        let reply = lock(&self.fw).io_frame(self.clock.now_s(), frame);
        let peer = self.peer();
        through_bytes(&mut self.buf, &reply, &peer)
    }
}

impl MotionLink for SimIoLink {
    fn exchange(&mut self, request: &Message) -> Result<Message, LinkError> {
        let mut out = [0u8; MAX_FRAME_LEN];
        let n = request.encode_into(&mut out).map_err(|e| LinkError::protocol(&self.peer(), &e))?;
        self.exchange_raw(&out[..n])
    }

    fn peer(&self) -> String {
        "in-process firmware (I/O port)".to_string()
    }
}

/// The state port (50241) in-process: every `period_s` one JOINT_FEEDBACK then one ROBOT_STATUS
/// body (§4.8), the first at once. With a wall clock it sleeps until each tick; with a manual
/// clock it advances the clock to the tick itself. While the firmware's state is stale it keeps
/// waiting (tick after tick).
pub struct SimStateSource {
    fw: Arc<Mutex<Firmware>>,
    clock: Clock,
    period_s: f64,
    next_tick_s: f64,
    status: Option<Body>,
    buf: [u8; MAX_FRAME_LEN],
}

impl SimStateSource {
    /// MotoROS' 25 ms period.
    pub fn new(fw: Arc<Mutex<Firmware>>, clock: Clock) -> SimStateSource {
        SimStateSource::with_period(fw, clock, STATE_PERIOD_S)
    }

    /// Another period (s; a non-positive or non-finite one means 25 ms).
    pub fn with_period(fw: Arc<Mutex<Firmware>>, clock: Clock, period_s: f64) -> SimStateSource {
        let period_s = if period_s.is_finite() && period_s > 0.0 { period_s } else { STATE_PERIOD_S };
        let next_tick_s = clock.now_s();
        SimStateSource { fw, clock, period_s, next_tick_s, status: None, buf: [0; MAX_FRAME_LEN] }
    }

    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// Waits for the next tick and returns its time (s).
    fn wait_tick(&mut self) -> f64 {
        let now = self.clock.now_s();
        let tick = match &self.clock {
            Clock::Manual(_) => {
                let tick = self.next_tick_s.max(now);
                self.clock.advance_to(tick);
                tick
            }
            Clock::Wall(_) => {
                if self.next_tick_s > now {
                    std::thread::sleep(Duration::from_secs_f64(self.next_tick_s - now));
                } else if now - self.next_tick_s > self.period_s {
                    // Fell behind (a stalled thread): no burst of late cycles.
                    self.next_tick_s = now;
                }
                self.next_tick_s.max(now)
            }
        };
        self.next_tick_s += self.period_s;
        tick
    }
}

impl StateSource for SimStateSource {
    fn recv(&mut self) -> Result<Body, LinkError> {
        if let Some(status) = self.status.take() {
            return Ok(status);
        }
        loop {
            let t = self.wait_tick();
            let state = lock(&self.fw).state(t);
            let Some((feedback, status)) = state else { continue };
            let peer = self.peer();
            let fb = through_bytes(&mut self.buf, &Message::topic(Body::JointFeedback(feedback)), &peer)?;
            let st = through_bytes(&mut self.buf, &Message::topic(Body::RobotStatus(status)), &peer)?;
            self.status = Some(st.body);
            return Ok(fb.body);
        }
    }

    fn peer(&self) -> String {
        "in-process firmware (state port)".to_string()
    }
}
