//! The sender ([`Driver::pump`]): the next point (a BUSY resend, the stream's start, its queue,
//! the path), sent as JOINT_TRAJ_PT_FULL ([`point_message`]) and its reply acted on.

use std::sync::MutexGuard;
use std::time::{Duration, Instant};

use super::config::FIRST_POINT_SLOW_S;
use super::{Driver, DriverEvent, Pump, Refusal, Request, Route, State, LIVENESS_PERIOD_S};
use crate::kinematics::DOF;
use crate::motoros::driver::link::LinkError;
use crate::motoros::driver::trajectory::JointPoint;
use crate::motoros::wire::simple_message::{
    describe_result, valid_fields, Body, JointTrajPtFull, Message, MotionReply, ResultCode, WIRE_JOINTS,
};

impl Driver {
    /// Sends at most one point (or one BUSY resend) and handles its reply. Call in a loop
    /// from one thread; between calls wait about `busy_retry_s` when it answers
    /// [`Pump::Idle`] or [`Pump::Busy`].
    pub fn pump(&self, now_s: f64) -> Pump {
        if !self.ensure_connected(now_s) {
            return Pump::Disconnected;
        }
        if self.stream_timed_out(now_s) {
            return Pump::Idle;
        }
        if let Some(pump) = self.settle_step(now_s) {
            return pump;
        }
        let next = match self.next_point(now_s) {
            Ok(next) => next,
            Err(pump) => return pump,
        };
        let (sequence, point, route) = (next.sequence, next.point, next.route);
        let request = Message::request(Body::JointTrajPtFull(point_message(sequence, &point)));
        let what = if route == Route::Path { "joint_path_command point" } else { "joint_command point" };
        let reply = {
            let mut link = self.lock_link();
            let bound_s =
                if sequence == 0 { self.config.first_point_reply_timeout_s } else { self.config.point_reply_timeout_s };
            let t0 = Instant::now();
            let reply = self.request_on(
                now_s,
                &mut link,
                &request,
                Request::Point { route: what, sequence },
                Duration::from_secs_f64(bound_s),
            );
            (reply, t0.elapsed().as_secs_f64())
        };
        let (reply, took_s) = reply;
        let mut s = self.state();
        if sequence == 0 && took_s > FIRST_POINT_SLOW_S && reply.is_ok() {
            s.events.push(DriverEvent::Note(first_point_note(what, took_s)));
        }
        let Ok(reply) = reply else {
            // A link fault: named and the stream ended by request_on.
            return Pump::Disconnected;
        };
        if s.epoch != next.epoch {
            // Stopped while this point was on the wire: its reply changes nothing.
            return Pump::Idle;
        }
        self.point_answered(now_s, &mut s, &next, what, &reply)
    }

    /// A stream without a point for `stream_timeout_s` goes back to IDLE (true).
    fn stream_timed_out(&self, now_s: f64) -> bool {
        let mut s = self.state();
        if s.route == Route::Stream && s.streamer.check_timeout(now_s) {
            Self::clear_routes(&mut s);
            s.events.push(DriverEvent::StreamEnded(format!(
                "no joint_command point for {} s: point streaming back to IDLE (the next point must again be a zero-velocity start point)",
                self.config.stream_timeout_s
            )));
            return true;
        }
        false
    }

    /// What goes out next: a BUSY resend when due, the stream's start point, its next queued
    /// point, or the path's next point once its delay is over. Err: what this pump did instead
    /// (a resend not yet due, nothing to send: [`Driver::nothing_to_send`]).
    fn next_point(&self, now_s: f64) -> Result<NextPoint, Pump> {
        let mut s = self.state();
        let next = if let Some((seq, p, not_before_s)) = s.busy {
            if now_s < not_before_s {
                return Err(Pump::Busy);
            }
            Some((seq, p))
        } else {
            match s.route {
                Route::Idle => None,
                Route::Stream => match s.stream_start.take() {
                    Some(p) => Some((0, p)),
                    None => s.streamer.drain(1).pop().map(|(p, _)| (s.sequence, p)),
                },
                Route::Path if now_s >= s.path_not_before_s => s.path.pop_front().map(|p| (s.sequence, p)),
                Route::Path => None,
            }
        };
        match next {
            Some((sequence, point)) => Ok(NextPoint { sequence, point, epoch: s.epoch, route: s.route }),
            None => Err(self.nothing_to_send(now_s, s)),
        }
    }

    /// No point to send: a finished path goes IDLE, and an idle link is checked every
    /// [`LIVENESS_PERIOD_S`] for a connection the controller closed.
    fn nothing_to_send(&self, now_s: f64, mut s: MutexGuard<'_, State>) -> Pump {
        if s.route == Route::Path && s.path.is_empty() {
            s.route = Route::Idle;
        }
        let check = now_s - s.alive_checked_s >= LIVENESS_PERIOD_S;
        if check {
            s.alive_checked_s = now_s;
        }
        drop(s);
        if check && !self.link_alive() {
            self.link_failed(now_s, &LinkError::Closed { peer: self.peer.clone() });
            return Pump::Disconnected;
        }
        Pump::Idle
    }

    /// A sent point's reply (of the same epoch): SUCCESS goes on, BUSY resends after
    /// `busy_retry_s`, anything else ends the stream or path as a [`DriverEvent::Refused`].
    fn point_answered(&self, now_s: f64, s: &mut State, sent: &NextPoint, what: &str, reply: &MotionReply) -> Pump {
        let (sequence, route) = (sent.sequence, sent.route);
        match reply.result {
            ResultCode::SUCCESS => {
                s.busy = None;
                s.sequence = sequence + 1;
                if route == Route::Path && s.path.is_empty() {
                    s.route = Route::Idle;
                }
                Pump::Sent
            }
            ResultCode::BUSY => {
                s.busy = Some((sequence, sent.point, now_s + self.config.busy_retry_s));
                Pump::Busy
            }
            result => {
                let refusal = Refusal {
                    request: what.into(),
                    sequence,
                    result,
                    subcode: reply.subcode,
                    text: describe_result(result, reply.subcode),
                };
                Self::end_refused(s, route, refusal);
                Pump::Refused
            }
        }
    }
}

/// The point a pump sends: its sequence number, the point, the stop epoch it was taken in and
/// its route.
struct NextPoint {
    sequence: i32,
    point: JointPoint,
    epoch: u64,
    route: Route,
}

/// A checked point as JOINT_TRAJ_PT_FULL: group 0, time, positions and velocities (vf 7, as
/// motoman_driver sends a point without accelerations), unused joints 0 (§2.2).
/// A NaN array stands for one the ROS message did not carry: sent as zeros with its bit clear.
pub fn point_message(sequence: i32, p: &JointPoint) -> JointTrajPtFull {
    let mut positions = [0f32; WIRE_JOINTS];
    let mut velocities = [0f32; WIRE_JOINTS];
    let has_q = p.q.iter().all(|x| !x.is_nan());
    let has_qd = p.qd.iter().all(|x| !x.is_nan());
    for j in 0..DOF {
        if has_q {
            positions[j] = p.q[j] as f32;
        }
        if has_qd {
            velocities[j] = p.qd[j] as f32;
        }
    }
    let mut fields = valid_fields::TIME;
    if has_q {
        fields |= valid_fields::POSITION;
    }
    if has_qd {
        fields |= valid_fields::VELOCITY;
    }
    JointTrajPtFull {
        robot_id: 0,
        sequence,
        valid_fields: fields,
        time_s: p.time_from_start_s as f32,
        positions,
        velocities,
        accelerations: [0.0; WIRE_JOINTS],
    }
}

/// The log line of a first point answered slowly: MotoROS woke the servos from energy saving
/// (STOP_TRAJ_MODE + START_TRAJ_MODE in the sequence-0 handler) before it answered.
pub(super) fn first_point_note(what: &str, took_s: f64) -> String {
    format!(
        "{what} 0 answered after {took_s:.3} s (the controller left energy saving: trajectory mode restarted before the first motion)"
    )
}
