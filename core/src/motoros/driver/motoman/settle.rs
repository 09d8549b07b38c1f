//! The first point after a `robot_enable` waits for a stable motion-ready: no CHECK_MOTION_READY
//! (polled every [`ENABLE_SETTLE_POLL_S`]) answered FALSE for `enable_settle_s` since the
//! enable's SUCCESS, and the latest answered SUCCESS; at most `enable_settle_timeout_s` from the
//! trajectory's start. A FALSE answer other than INIT_ROS' pulse (5009, 5010) refuses the
//! trajectory, named with its subcode.
//!
//! Why: INIT_ROS leaves OT#889 on when it ends, and MotoROS sets `bRobotJobReady` on OT#889's
//! rising edge only (Controller.c `Ros_Controller_StatusUpdate` ~756-766). On a re-enable
//! (START_TRAJ_MODE after STOP_TRAJ_MODE, an E-stop, ...) the flag is still set, so
//! START_TRAJ_MODE's poll right after `mpStartJob` (MotionServer.c ~1034-1051) answers SUCCESS
//! before the job's first instructions pulse OT#889 off and on (INIT_ROS.JBI, `TIMER T=0.05`):
//! the falling edge empties the queue and, for 50 ms, CHECK_MOTION_READY is FALSE and a point
//! is refused with NOT_READY 5009. A point sent at once would be refused.

use super::config::ENABLE_SETTLE_POLL_S;
use super::{Driver, DriverEvent, Pump, Refusal, Route, State};
use crate::motoros::wire::simple_message::{describe_result, not_ready, Command, ResultCode};

/// A wait for a stable motion-ready after a `robot_enable` (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Settle {
    /// Since when no check answered FALSE: the enable's SUCCESS, then each FALSE answer.
    pub(super) quiet_since_s: f64,
    /// When a trajectory first waited on it: `enable_settle_timeout_s` counts from here.
    pub(super) waiting_since_s: Option<f64>,
    /// The next check is not due before this.
    pub(super) next_check_s: f64,
    /// The last FALSE answer's subcode, for the timeout's message.
    pub(super) last_subcode: Option<i32>,
}

impl Settle {
    pub(super) fn new(enabled_at_s: f64) -> Settle {
        Settle {
            quiet_since_s: enabled_at_s,
            waiting_since_s: None,
            next_check_s: f64::NEG_INFINITY,
            last_subcode: None,
        }
    }
}

/// What the route that waits is called in a refusal.
fn route_name(route: Route) -> &'static str {
    if route == Route::Path {
        "joint_path_command point"
    } else {
        "joint_command point"
    }
}

impl Driver {
    /// A wait after `robot_enable` before the first point: None when there is none, else what
    /// this pump did instead (a check, the wait's end, a refusal).
    pub(super) fn settle_step(&self, now_s: f64) -> Option<Pump> {
        let (route, settle) = {
            let s = self.state();
            (s.route, s.settle)
        };
        let mut st = settle?;
        if route == Route::Idle {
            return None;
        }
        if now_s < st.next_check_s {
            return Some(Pump::Idle);
        }
        let waited_s = now_s - *st.waiting_since_s.get_or_insert(now_s);
        if waited_s > self.config.enable_settle_timeout_s {
            let why = match st.last_subcode {
                Some(sub) => {
                    format!("the last CHECK_MOTION_READY answered {}", describe_result(ResultCode::FAILURE, sub))
                }
                None => "motion-ready did not hold long enough".into(),
            };
            let text = format!(
                "motion-ready not stable for enable_settle_s = {} s within enable_settle_timeout_s = {} s after robot_enable: {why}",
                self.config.enable_settle_s, self.config.enable_settle_timeout_s
            );
            return Some(self.settle_refused(route, ResultCode::FAILURE, st.last_subcode.unwrap_or(0), text));
        }
        let reply =
            self.control(now_s, Command::CHECK_MOTION_READY, "CHECK_MOTION_READY", self.config.control_reply_timeout_s);
        let reply = match reply {
            Ok(r) => r,
            // A link fault: named, and the route ended, by request_on.
            Err(_) => return Some(Pump::Disconnected),
        };
        st.next_check_s = now_s + ENABLE_SETTLE_POLL_S;
        match (reply.result, reply.subcode) {
            (ResultCode::SUCCESS, _) => {
                if now_s - st.quiet_since_s >= self.config.enable_settle_s {
                    // Settled: the first point goes out on the next pump.
                    self.state().settle = None;
                    return Some(Pump::Idle);
                }
            }
            // INIT_ROS' OT#889 pulse: not ready for its 50 ms; wait on.
            (ResultCode::FAILURE, not_ready::WAITING_ROS | not_ready::SKILLSEND) => {
                st.quiet_since_s = now_s;
                st.last_subcode = Some(reply.subcode);
            }
            (result, subcode) => {
                let text = format!(
                    "CHECK_MOTION_READY after robot_enable answered {}: the trajectory is not started",
                    describe_result(result, subcode)
                );
                return Some(self.settle_refused(route, result, subcode, text));
            }
        }
        let mut s = self.state();
        if s.settle.is_some() {
            s.settle = Some(st);
        }
        Some(Pump::Idle)
    }

    /// The wait failed: the route ends (nothing was sent, the arm stands) as a refusal of its
    /// first point, reported like a refused point.
    fn settle_refused(&self, route: Route, result: ResultCode, subcode: i32, text: String) -> Pump {
        let mut s = self.state();
        s.settle = None;
        let refusal = Refusal { request: route_name(route).into(), sequence: 0, result, subcode, text };
        Self::end_refused(&mut s, route, refusal);
        Pump::Refused
    }

    /// Ends the route with `refusal` ([`DriverEvent::Refused`]; a path's kept for
    /// [`Driver::path_refusal`]).
    pub(super) fn end_refused(s: &mut State, route: Route, refusal: Refusal) {
        Self::clear_routes(s);
        if route == Route::Path {
            s.path_refusal = Some((s.path_serial, refusal.clone()));
        }
        s.events.push(DriverEvent::Refused(refusal));
    }
}
