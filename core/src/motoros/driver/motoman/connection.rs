//! The motion link's life: locked for one request at a time, made with STOP_MOTION as its
//! first message (and used only once that is answered SUCCESS), every reply checked (a
//! MOTOMAN_MOTION_REPLY within its bound, else a named link fault), and lost for good.

use std::sync::MutexGuard;
use std::time::{Duration, Instant};

use super::{ctrl, ms_rounded, Driver, DriverEvent, Request};
use crate::motoros::driver::link::{hex_words, LinkError, MotionLink, MOTOROS_SLOT_HOLD_S};
use crate::motoros::wire::simple_message::{
    msg_type, Body, CommType, Command, Message, MotionReply, ReplyCode, ResultCode,
};

impl Driver {
    pub(super) fn lock_link(&self) -> MutexGuard<'_, Option<Box<dyn MotionLink>>> {
        self.link.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The link, if it is free before `deadline`.
    pub(super) fn lock_link_until(&self, deadline: Instant) -> Option<MutexGuard<'_, Option<Box<dyn MotionLink>>>> {
        loop {
            match self.link.try_lock() {
                Ok(g) => return Some(g),
                Err(std::sync::TryLockError::Poisoned(p)) => return Some(p.into_inner()),
                Err(std::sync::TryLockError::WouldBlock) => {}
            }
            if Instant::now() >= deadline {
                return None;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    /// Makes the link if it is down and the back-off allows. Returns true when it is up.
    pub fn ensure_connected(&self, now_s: f64) -> bool {
        {
            let s = self.state();
            if s.link_up {
                return true;
            }
            if !s.backoff.ready(now_s) {
                return false;
            }
        }
        let mut link = self.lock_link();
        if link.is_some() {
            return true;
        }
        let timeout = Duration::from_secs_f64(self.config.connect_timeout_s);
        let reply = Duration::from_secs_f64(self.config.control_reply_timeout_s);
        self.connect(now_s, &mut link, timeout, reply).is_ok()
    }

    /// Connects and sends STOP_MOTION as the first message: the connection is used only once
    /// that is answered SUCCESS (MotoROS plays a queue left by an earlier connection to a new
    /// one, §1.1). Err: why not (also a [`DriverEvent::LinkDown`], rate-limited).
    pub(super) fn connect(
        &self,
        now_s: f64,
        link: &mut Option<Box<dyn MotionLink>>,
        connect_timeout: Duration,
        reply_timeout: Duration,
    ) -> Result<(), String> {
        let attempt = (self.connector.lock().unwrap_or_else(|p| p.into_inner()))(connect_timeout);
        match attempt {
            Err(e) => {
                let text = e.to_string();
                let mut s = self.state();
                s.backoff.failed(now_s);
                s.link_up = false;
                if let Some(line) = s.link_log.admit(now_s, &text) {
                    s.events.push(DriverEvent::LinkDown(format!(
                        "{line}; retrying with back-off (at most every {} s)",
                        self.config.reconnect_max_s
                    )));
                }
                s.last_link_error = Some(text.clone());
                Err(format!("no connection to the controller at {}: {text}", self.peer))
            }
            Ok(l) => {
                *link = Some(l);
                self.state().backoff.connected(now_s);
                let what = Request::FirstStop;
                match self.request_on(now_s, link, &ctrl(Command::STOP_MOTION), what, reply_timeout) {
                    Ok(r) if r.result == ResultCode::SUCCESS => {
                        let mut s = self.state();
                        s.link_up = true;
                        s.stop_pending = false;
                        s.last_link_error = None;
                        s.link_log.reset();
                        s.events.push(DriverEvent::LinkUp(format!(
                            "connected to {}; STOP_MOTION confirmed (nothing left in the controller's queue can play)",
                            self.peer
                        )));
                        Ok(())
                    }
                    Ok(r) => {
                        *link = None;
                        let text = format!(
                            "connected to {} but STOP_MOTION answered {}: the connection is not used for points",
                            self.peer,
                            r.describe()
                        );
                        let mut s = self.state();
                        s.backoff.lost(now_s);
                        if let Some(line) = s.link_log.admit(now_s, &text) {
                            s.events.push(DriverEvent::LinkDown(format!("{line}; retrying with back-off")));
                        }
                        s.last_link_error = Some(text.clone());
                        Err(text)
                    }
                    Err(e) => Err(e),
                }
            }
        }
    }

    /// Whether the link stands, asked without sending anything ([`MotionLink::is_alive`]).
    pub(super) fn link_alive(&self) -> bool {
        self.lock_link().as_mut().map(|l| l.is_alive()).unwrap_or(false)
    }

    /// The link is gone (`text` says why): dropped (its socket closed), what ran ended for
    /// good, the next connection (at once if this one stood, [`Backoff::lost`](crate::motoros::driver::link::Backoff::lost)) begins with
    /// STOP_MOTION. The caller holds `link` (and has set it to None).
    pub(super) fn link_lost(&self, now_s: f64, text: &str) {
        self.link_lost_on(now_s, text, None)
    }

    /// [`Driver::link_lost`] by the failed request of `failed_point` (route, sequence), if a point.
    pub(super) fn link_lost_on(&self, now_s: f64, text: &str, failed_point: Option<(&'static str, i32)>) {
        let mut s = self.state();
        s.link_up = false;
        s.backoff.lost(now_s);
        s.link_busy = None;
        if let Some(line) = s.link_log.admit(now_s, text) {
            s.events.push(DriverEvent::LinkDown(line));
        }
        s.last_link_error = Some(text.to_string());
        let _ = self.interrupt_point(&mut s, &format!("motion link lost: {text}"), failed_point);
        s.in_motion = false;
    }

    /// Drops the link after an error: the stream that was running is ended for good.
    pub(super) fn link_failed(&self, now_s: f64, e: &LinkError) {
        *self.lock_link() = None;
        self.link_lost(now_s, &e.to_string());
    }

    /// One request on `link` (held by the caller) and its reply within `timeout`, checked: a
    /// MOTOMAN_MOTION_REPLY (2002) with comm_type 3 SERVICE_REPLY and reply_code 1 SUCCESS
    /// (what MotoROS always sends on the motion port, §1.4). Anything else, no reply in time,
    /// or a closed link is a link fault: the link is dropped ([`Driver::link_lost`]) and Err
    /// names address, port, what was sent, what came (bytes in hex) and what was expected.
    /// A STOP_MOTION still pending goes out first.
    pub(super) fn request_on(
        &self,
        now_s: f64,
        link: &mut Option<Box<dyn MotionLink>>,
        request: &Message,
        what: Request,
        timeout: Duration,
    ) -> Result<MotionReply, String> {
        let is_stop = matches!(request.body, Body::MotionCtrl(c) if c.command == Command::STOP_MOTION);
        if !is_stop && self.state().stop_pending {
            let pending = Request::Control("STOP_MOTION (asked for while the link was busy)");
            let control = Duration::from_secs_f64(self.config.control_reply_timeout_s);
            match self.request_on(now_s, link, &ctrl(Command::STOP_MOTION), pending, control) {
                Ok(r) if r.result == ResultCode::SUCCESS => self.state().stop_pending = false,
                Ok(r) => return Err(format!("{pending} answered {}; {what} not sent", r.describe())),
                Err(e) => return Err(e),
            }
        }
        let Some(l) = link.as_mut() else {
            let why = self.state().last_link_error.clone().unwrap_or_else(|| "not connected".into());
            return Err(format!("no connection to the controller at {}: {why}", self.peer));
        };
        self.state().link_busy = Some(what);
        let result = l.exchange_within(request, timeout);
        self.state().link_busy = None;
        if what == Request::FirstStop {
            if let Some(text) = self.slot_still_held(now_s, &result) {
                *link = None;
                return Err(text);
            }
        }
        let expected = format!(
            "expected a MOTOMAN_MOTION_REPLY (2002, comm_type 3 SERVICE_REPLY, reply_code 1 SUCCESS) within {} s",
            ms_rounded(timeout.as_secs_f64())
        );
        let fault = match result {
            Ok(Message {
                comm_type: CommType::ServiceReply,
                reply_code: ReplyCode::Success,
                body: Body::MotionReply(r),
            }) => {
                if what != Request::FirstStop {
                    // The connection carries requests: its loss is not an accept-and-close.
                    self.state().backoff.proven();
                }
                return Ok(r);
            }
            Ok(m) => format!(
                "{what}: the reply from {} is type {} {} with comm_type {} and reply_code {} (bytes: {}); {expected}",
                self.peer,
                m.msg_type(),
                msg_type::name(m.msg_type()).unwrap_or("?"),
                m.comm_type as i32,
                m.reply_code as i32,
                hex_words(&m.encode())
            ),
            Err(LinkError::Timeout { after_s, .. }) => {
                format!("{what}: no reply from {} within {} s; {expected}", self.peer, ms_rounded(after_s))
            }
            Err(e) => format!("{what}: {e}; {expected}"),
        };
        let text = format!("link fault: {fault}; connection closed, STOP_MOTION goes out first on a new one");
        *link = None;
        let failed_point = match what {
            Request::Point { route, sequence } => Some((route, sequence)),
            _ => None,
        };
        self.link_lost_on(now_s, &text, failed_point);
        Err(text)
    }

    /// The first STOP_MOTION of a new connection found it closed at once, within
    /// [`SLOT_HOLD_WINDOW_S`](crate::motoros::driver::link::SLOT_HOLD_WINDOW_S) of the last connection's loss: MotoROS still held its one motion
    /// slot (MotionServer.c ~415: `Ros_Sleep(50)` before `Ros_MotionServer_StopConnection`) and,
    /// its queue holding data, closed the new connection at once (~103-110). A normal retry, no
    /// fault: a [`DriverEvent::Note`], the next attempt after
    /// [`SLOT_HOLD_RETRY_S`](crate::motoros::driver::link::SLOT_HOLD_RETRY_S), no back-off
    /// counted, nothing interrupted. The text; None when it is not that case.
    fn slot_still_held(&self, now_s: f64, result: &Result<Message, LinkError>) -> Option<String> {
        if !matches!(result, Err(LinkError::Closed { .. } | LinkError::Io { .. })) {
            return None;
        }
        let mut s = self.state();
        let retry_s = s.backoff.slot_held(now_s)?;
        let text = format!(
            "the controller at {} closed the new motion connection at once: MotoROS holds its motion slot \
             {} s after a connection closes and refuses a new one meanwhile while its queue holds data; \
             retrying in {} s",
            self.peer,
            ms_rounded(MOTOROS_SLOT_HOLD_S),
            ms_rounded(retry_s)
        );
        s.events.push(DriverEvent::Note(text.clone()));
        Some(text)
    }

    /// A MOTION_CTRL command with its reply bound; Ok(reply) whatever its result. Connects
    /// first (whatever the back-off says: a service call may find the controller back).
    pub(super) fn control(
        &self,
        now_s: f64,
        command: Command,
        name: &'static str,
        timeout_s: f64,
    ) -> Result<MotionReply, String> {
        self.motion_request(now_s, &ctrl(command), name, timeout_s)
    }

    /// Any request answered with a MOTOMAN_MOTION_REPLY (a MOTION_CTRL, a SELECT_TOOL), `name`d
    /// for messages, with its reply bound; Ok(reply) whatever its result. Connects first.
    pub(super) fn motion_request(
        &self,
        now_s: f64,
        request: &Message,
        name: &'static str,
        timeout_s: f64,
    ) -> Result<MotionReply, String> {
        let mut link = self.lock_link();
        if link.is_none() {
            let connect = Duration::from_secs_f64(self.config.connect_timeout_s);
            let reply = Duration::from_secs_f64(self.config.control_reply_timeout_s);
            self.connect(now_s, &mut link, connect, reply)?;
        }
        self.request_on(now_s, &mut link, request, Request::Control(name), Duration::from_secs_f64(timeout_s))
    }
}
