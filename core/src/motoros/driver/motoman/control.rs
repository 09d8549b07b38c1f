//! The control commands: `robot_enable` (START_TRAJ_MODE), `robot_disable` (STOP_MOTION then
//! STOP_TRAJ_MODE), shutdown, and `stop_motion`, answered within `stop_answer_s` whatever the
//! link does; and ending the stream or path that runs.

use std::time::{Duration, Instant};

use super::settle::Settle;
use super::{ctrl, Driver, DriverEvent, Outcome, Refusal, Request, Route, State};
use crate::motoros::wire::simple_message::{Body, Command, Message, ResultCode, SelectTool};

/// How long (s) a shutdown keeps trying to leave trajectory mode ([`Driver::shutdown`]): within
/// roslaunch's 15 s between its SIGINT and its SIGTERM, and short, since a launch that ends may
/// have stopped the controller (the emulator) first.
pub const SHUTDOWN_RETRY_S: f64 = 3.0;

impl Driver {
    /// `robot_enable`: START_TRAJ_MODE, its reply awaited up to `enable_timeout_s`; on SUCCESS
    /// the next trajectory's first point waits for a stable motion-ready ([`super::settle`]).
    /// (success, message naming any NOT_READY subcode).
    pub fn enable(&self, now_s: f64) -> (bool, String) {
        let asked = Instant::now();
        match self.control(now_s, Command::START_TRAJ_MODE, "START_TRAJ_MODE", self.config.enable_timeout_s) {
            Ok(r) if r.result == ResultCode::SUCCESS => {
                // The reply's time: START_TRAJ_MODE may take seconds.
                self.state().settle = Some(Settle::new(now_s + asked.elapsed().as_secs_f64()));
                (true, "Motoman robot was successfully enabled.".into())
            }
            Ok(r) => {
                // No enable to settle after: an earlier one's wait ends with it.
                self.state().settle = None;
                let text = format!("Motoman robot could not be enabled: START_TRAJ_MODE answered {}", r.describe());
                self.state().events.push(DriverEvent::Refused(Refusal {
                    request: "START_TRAJ_MODE".into(),
                    sequence: -1,
                    result: r.result,
                    subcode: r.subcode,
                    text: r.describe(),
                }));
                (false, text)
            }
            Err(e) => {
                self.state().settle = None;
                (false, format!("Motoman robot could not be enabled: {e}"))
            }
        }
    }

    /// `robot_disable`: STOP_MOTION, then STOP_TRAJ_MODE, exactly what motoman_driver sends
    /// (INIT_ROS ends; the servos stay on), then STOP_SERVOS only with `disable_servos_off`.
    pub fn disable(&self, now_s: f64) -> (bool, String) {
        self.stop_routes(None);
        // Disabled: the next point follows a new robot_enable (or is refused by the controller).
        self.state().settle = None;
        match self.stop_then_end_trajectory_mode(now_s) {
            Ok(()) => {}
            Err(e) => return (false, format!("Motoman robot could not be disabled: {e}")),
        }
        if self.config.disable_servos_off {
            match self.control(now_s, Command::STOP_SERVOS, "STOP_SERVOS", self.config.servo_reply_timeout_s) {
                Ok(r) if r.result == ResultCode::SUCCESS => {}
                Ok(r) => {
                    return (
                        false,
                        format!("Motoman robot could not be disabled: STOP_SERVOS answered {}", r.describe()),
                    )
                }
                Err(e) => return (false, format!("Motoman robot could not be disabled: {e}")),
            }
        }
        (true, "Motoman robot was successfully disabled.".into())
    }

    /// STOP_MOTION then STOP_TRAJ_MODE, each answered SUCCESS.
    pub(super) fn stop_then_end_trajectory_mode(&self, now_s: f64) -> Result<(), String> {
        for (command, name) in [(Command::STOP_MOTION, "STOP_MOTION"), (Command::STOP_TRAJ_MODE, "STOP_TRAJ_MODE")] {
            match self.control(now_s, command, name, self.config.control_reply_timeout_s) {
                Ok(r) if r.result == ResultCode::SUCCESS => {}
                Ok(r) => return Err(format!("{name} answered {}", r.describe())),
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }

    /// The node shuts down (SIGINT, SIGTERM, its launch gone): STOP_MOTION then
    /// STOP_TRAJ_MODE, as motoman_driver's destructor leaves the controller (INIT_ROS ends,
    /// nothing stays queued). A busy link (a reconnect hanging on a pulled cable) or a failed
    /// attempt is retried, on a fresh connection, until [`SHUTDOWN_RETRY_S`]: a link that comes
    /// back meanwhile (the cable plugged in again) still ends trajectory mode. Each reply has its
    /// control bound. (success, what was done, naming the attempts when more than one).
    pub fn shutdown(&self, now_s: f64) -> (bool, String) {
        self.stop_routes(None);
        let start = Instant::now();
        let deadline = start + Duration::from_secs_f64(SHUTDOWN_RETRY_S);
        let mut last_error = String::new();
        for attempt in 1.. {
            let Some(guard) = self.lock_link_until(deadline) else {
                let busy = self.state().link_busy.map(|r| r.to_string()).unwrap_or_else(|| "another request".into());
                last_error = format!("the motion link is busy with {busy}");
                break;
            };
            drop(guard);
            match self.stop_then_end_trajectory_mode(now_s + start.elapsed().as_secs_f64()) {
                Ok(()) => {
                    let tries = if attempt > 1 {
                        format!(
                            " (attempt {attempt}, {:.1} s after the first: {last_error})",
                            start.elapsed().as_secs_f64()
                        )
                    } else {
                        String::new()
                    };
                    return (
                        true,
                        format!("STOP_MOTION, STOP_TRAJ_MODE sent to {}: trajectory mode ended{tries}", self.peer),
                    );
                }
                Err(e) => last_error = e,
            }
            if Instant::now() + Duration::from_millis(250) >= deadline {
                break;
            }
            std::thread::sleep(Duration::from_millis(250));
        }
        (
            false,
            format!(
                "STOP_MOTION, STOP_TRAJ_MODE not confirmed by {} within {SHUTDOWN_RETRY_S} s (the controller may stay in trajectory mode): {last_error}",
                self.peer
            ),
        )
    }

    /// `stop_motion` (also the empty trajectory while moving): STOP_MOTION, always sent, and
    /// answered within `stop_answer_s` whatever the link does. A busy link (a START_TRAJ_MODE
    /// in progress) leaves the STOP_MOTION pending: it goes out before any other request.
    /// A fault on the way closes the connection and STOP_MOTION goes out on a fresh one (its
    /// first message) if time is left.
    pub fn stop_motion(&self, now_s: f64) -> Outcome {
        let budget = Duration::from_secs_f64(self.config.stop_answer_s);
        let deadline = Instant::now() + budget;
        self.stop_routes(None);
        self.state().stop_pending = true;
        let Some(mut link) = self.lock_link_until(deadline) else {
            let busy = self.state().link_busy.map(|r| r.to_string()).unwrap_or_else(|| "another request".into());
            return Outcome::Rejected(format!(
                "STOP_MOTION not sent within {} s: the motion link to {} is busy with {busy}; it goes out as soon as that ends",
                budget.as_secs_f64(),
                self.peer
            ));
        };
        let left = |cap_s: f64| deadline.saturating_duration_since(Instant::now()).min(Duration::from_secs_f64(cap_s));
        let mut last_error = String::new();
        for _ in 0..2 {
            if left(1.0).as_secs_f64() < 0.05 {
                break;
            }
            if link.is_none() {
                let (connect, reply) = (left(self.config.connect_timeout_s), left(self.config.control_reply_timeout_s));
                return match self.connect(now_s, &mut link, connect, reply) {
                    Ok(()) => Outcome::Accepted(format!(
                        "motion stopped (STOP_MOTION, the first message on a new connection to {})",
                        self.peer
                    )),
                    Err(e) => Outcome::Rejected(format!("STOP_MOTION not confirmed: {e}")),
                };
            }
            let timeout = left(self.config.control_reply_timeout_s);
            match self.request_on(
                now_s,
                &mut link,
                &ctrl(Command::STOP_MOTION),
                Request::Control("STOP_MOTION"),
                timeout,
            ) {
                Ok(r) if r.result == ResultCode::SUCCESS => {
                    self.state().stop_pending = false;
                    return Outcome::Accepted("motion stopped (STOP_MOTION)".into());
                }
                Ok(r) => return Outcome::Rejected(format!("STOP_MOTION answered {}", r.describe())),
                Err(e) => last_error = e,
            }
        }
        Outcome::Rejected(format!("STOP_MOTION not confirmed within {} s: {last_error}", budget.as_secs_f64()))
    }

    /// `select_tool` (motoman_driver's service on the motion link): MOTOMAN_SELECT_TOOL (2018)
    /// for `group` and `tool` with sequence 0, its reply bound `control_reply_timeout_s`; the
    /// controller checks both (§2.8: INVALID 3004 for a group it does not have, 3017 for a tool
    /// outside 0..63). A value above `i32::MAX` goes out as MotoROS reads it (a negative int:
    /// refused). (success, message naming group, tool and the controller's result and subcode).
    pub fn select_tool(&self, now_s: f64, group: u32, tool: u32) -> (bool, String) {
        let request = Message::request(Body::SelectTool(SelectTool {
            group_number: group as i32,
            tool_number: tool as i32,
            sequence: 0,
        }));
        let what = format!("select_tool (group {group}, tool {tool})");
        match self.motion_request(now_s, &request, "MOTOMAN_SELECT_TOOL", self.config.control_reply_timeout_s) {
            Ok(r) if r.result == ResultCode::SUCCESS => (true, format!("{what}: the controller selected tool {tool}")),
            Ok(r) => (false, format!("{what}: MOTOMAN_SELECT_TOOL answered {}", r.describe())),
            Err(e) => (false, format!("{what}: {e}")),
        }
    }

    /// Ends any stream or path (queue cleared, nothing more sent). True if one was running.
    /// `why` is reported as a [`DriverEvent::StreamEnded`] when it is not the caller's own
    /// request (None: a stop asked for, reported as that command's outcome).
    pub(super) fn stop_routes(&self, why: Option<&str>) -> bool {
        let mut s = self.state();
        let was = s.route != Route::Idle;
        Self::clear_routes(&mut s);
        if let (true, Some(why)) = (was, why) {
            s.events.push(DriverEvent::StreamEnded(format!("streaming stopped: {why}")));
        }
        was
    }

    pub(super) fn clear_routes(s: &mut State) {
        s.route = Route::Idle;
        s.streamer.stop();
        s.stream_start = None;
        s.path.clear();
        s.busy = None;
        s.epoch += 1;
    }
}
