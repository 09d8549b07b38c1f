//! The streaming session: one DIK run streamed to MotoROS point by point, with the rules that
//! stop, wait and restart it. What the trajectory node's streaming mode does every `~period`,
//! as plain library code behind [`StreamIo`] (the driver as the session sees it), so the
//! closed-loop tests and benches run the very same cycle against a simulated driver
//! ([`crate::sim::SimDriver`]).
//!
//! Every [`StreamingSession::cycle`]:
//! 1. the stop rules ([`DriverFeedback::stop_reason_counted`]: a refused point, stale `joint_states`
//!    (older than `stale_state_s` after as many of the loop's cycles without a new one, or older
//!    than [`STALE_HARD_FACTOR`] times it: missed controller cycles, not a stalled node) or
//!    `robot_status`, e-stop, alarm, drives off): a new fault ends the stream at once (the empty
//!    message), pauses the tracker, logs `stopping the arm: <why>` and either ends the session
//!    ([`OnFault::Exit`]: [`SessionStep::Stopped`]) or waits ([`OnFault::Wait`]: the fault's
//!    status every cycle until the stop rules are clear and the controller has been ready
//!    again for [`RESUME_READY_S`] ([`DriverFeedback::resume_blocker`]: `motion_possible`, so
//!    never while robot_enable's START_TRAJ_MODE runs, the controller's queue empty, state
//!    received since the stop); the node never re-enables the servos itself; DONE's message
//!    then names the faults recovered from);
//! 2. after a recovery, or a silence longer than the stream's `max_gap_s`
//!    ([`PointClock::is_stale`]), a new stream at the current position: the mean of the joint
//!    states at rest ([`DriverFeedback::start_position`]) as a zero-velocity first point;
//! 3. new live obstacles ([`StreamIo::take_live`]) go to the tracker's guard (or make it hold
//!    the arm while they cannot be used safely);
//! 4. a streaming cycle: the tracker's step timed by the [`PointClock`], the point sent, the
//!    loop's timing and accuracy recorded ([`RunStats`]), and the diagnostics to publish
//!    returned; at the goal the stream is ended and the run's figures logged.
//!
//! No allocation in a streaming cycle (fixed-size nalgebra types; status messages are
//! [`StatusMessage`]s formatted by the caller); faults, starts and the end allocate their texts.

use std::fmt;

use nalgebra::{Matrix3, Vector3};

use crate::kinematics::JointVector;

use super::status::StatusCode;
use super::stream::{PointClock, PointClockError, DEFAULT_STREAM_LEAD_S, DEFAULT_STREAM_MAX_GAP_S};
use super::supervisor::DriverFeedback;
use super::timing::RunStats;
use crate::dik::guard::{GuardStep, LiveUpdate};
use crate::dik::law::tracker::{Cycle, Measured, Phase, Tracker, TrackerError};

/// `~on_fault`: what a stop rule does to the session.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnFault {
    /// The session ends ([`SessionStep::Stopped`]; the node exits with status 1).
    Exit,
    /// The session waits until the feedback is healthy again, then restarts the stream at the
    /// current position.
    Wait,
}

/// Severity of a session log line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogLevel {
    Info,
    Warn,
    Error,
}

/// What the session needs from the driver (the node: `joint_command`, the callbacks' feedback,
/// rosout; the tests: [`crate::sim::SimDriver`]).
pub trait StreamIo {
    /// Sends one streamed point (`joint_command` with one point): positions (rad), velocities
    /// (rad/s), `time_from_start` (s; 0 opens a stream).
    fn send_point(&mut self, q_rad: &JointVector, qdot_rad_s: &JointVector, time_from_start_s: f64);
    /// Ends the stream (the empty `joint_command`: MotoROS stops at once).
    fn end_stream(&mut self);
    /// Runs `f` on the driver's feedback as the callbacks last filled it (the latest joint
    /// sample, the recent ones, `robot_status`, a refusal); the session may clear `refused`.
    fn feedback<R>(&mut self, f: impl FnOnce(&mut DriverFeedback) -> R) -> R;
    /// A monotonic wall clock (s) for the loop's own timing (compute time, period jitter).
    fn wall_s(&mut self) -> f64;
    /// The live obstacle set ([`crate::dik::guard::LiveSet::snapshot`]: its spheres, or why it holds
    /// the arm), when it changed since the last call (None: unchanged).
    fn take_live(&mut self) -> Option<LiveUpdate> {
        None
    }
    /// A log line of the session.
    fn log(&mut self, level: LogLevel, message: fmt::Arguments<'_>);
}

mod config;
mod report;

pub use config::{
    ConfigError, SessionConfig, DEFAULT_ARRIVAL_TOLERANCE_M, DEFAULT_PERIOD_S, DEFAULT_STALE_STATE_S, PERIOD_RANGE_S,
};
pub use report::{Diagnostics, StatusMessage, StatusReport};

/// How the session ended after a stop (a fault, a collision, a shutdown).
#[derive(Clone, Debug, PartialEq)]
pub struct Stop {
    pub code: StatusCode,
    /// The reason, as logged (`stopping the arm: <why>`) and published.
    pub why: String,
    pub latency_used_s: f64,
    pub latency_estimate_s: Option<f64>,
}

impl Stop {
    /// The stop's `~status`.
    pub fn status(&self) -> StatusReport<'_> {
        StatusReport::stopped(self.code, StatusMessage::Text(&self.why), self.latency_used_s, self.latency_estimate_s)
    }
}

/// What the caller does after a cycle.
#[derive(Debug)]
pub enum SessionStep<'a> {
    /// Publish the diagnostics; call again next period.
    Continue(Diagnostics<'a>),
    /// The stream was stopped and the session is over (`~on_fault: exit`, a tracker fault, a
    /// collision stop, a failed start): publish [`Stop::status`], exit with status 1.
    Stopped(Stop),
    /// The goal was reached with `exit_when_done`: publish the diagnostics, exit with status 0.
    Done(Diagnostics<'a>),
}

/// The message and log of every `~on_fault: wait` stop.
pub const WAIT_MESSAGE: &str = "~on_fault: wait: waiting until the robot is ready again (fresh state, no alarm, no e-stop, servos on, motion_possible after robot_enable's START_TRAJ_MODE, the controller's queue empty: clear the cause, then `rosservice call /robot_enable`); the stream restarts at the current position";
/// How long (s) the controller must be ready again ([`DriverFeedback::resume_blocker`] clear on
/// every cycle) before a `~on_fault: wait` session restarts its stream: 8 state messages at
/// 40 Hz, so that a restart never follows a single healthy message.
pub const RESUME_READY_S: f64 = 0.2;
/// The reason of a shutdown ([`StreamingSession::shutdown`]).
pub const SHUTDOWN_MESSAGE: &str = "shutdown requested (SIGINT/SIGTERM)";
/// The message of DONE.
pub const GOAL_REACHED: &str = "goal reached";

/// One streaming run: the tracker, the stream's clock, the fault state and the run's figures.
pub struct StreamingSession {
    tracker: Tracker,
    config: SessionConfig,
    clock: PointClock,
    stats: RunStats,
    goal_m: Vector3<f64>,
    duration_s: f64,
    last_stamp_s: f64,
    last_wake_s: Option<f64>,
    fault_active: Option<StatusCode>,
    last_code: Option<StatusCode>,
    /// The reason of the fault held now (its status message).
    why: String,
    /// Since when (s) the fault held now is held; the stops since the stream ended (each code
    /// with its first reason); the cycles in a row the controller has been ready again since
    /// ([`RESUME_READY_S`]).
    fault_since_s: f64,
    stopped_why: String,
    ready_cycles: usize,
    /// DONE's message: [`GOAL_REACHED`], naming the faults the run recovered from, if any.
    done_message: String,
    /// The newest joint-state stamp seen and the loop's cycles since it changed.
    seen_stamp_s: f64,
    cycles_without_new: usize,
    /// The same for `robot_status` (its receive time).
    seen_status_s: f64,
    status_cycles_without_new: usize,
}

/// The stale rule's hard limit, in `~stale_state_timeout_s`: a joint state this old is stale
/// whatever the loop's cycle count ([`DriverFeedback::stop_reason_counted`]).
pub const STALE_HARD_FACTOR: f64 = 5.0;

impl StreamingSession {
    /// A session for `tracker` (configured, with its guard if any; no stream open). Refuses
    /// stream settings [`PointClock::new`] refuses (its message).
    pub fn new(tracker: Tracker, config: SessionConfig) -> Result<StreamingSession, PointClockError> {
        let clock = PointClock::new(config.stream_lead_s, config.stream_max_gap_s)?;
        let goal_m = tracker.reference().goal_m();
        let duration_s = tracker.reference().duration_s();
        Ok(StreamingSession {
            tracker,
            config,
            clock,
            stats: RunStats::default(),
            goal_m,
            duration_s,
            last_stamp_s: f64::NEG_INFINITY,
            last_wake_s: None,
            fault_active: None,
            last_code: None,
            why: String::new(),
            fault_since_s: f64::NEG_INFINITY,
            stopped_why: String::new(),
            ready_cycles: 0,
            done_message: GOAL_REACHED.to_string(),
            seen_stamp_s: f64::NEG_INFINITY,
            cycles_without_new: 0,
            seen_status_s: f64::NEG_INFINITY,
            status_cycles_without_new: 0,
        })
    }

    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    pub fn tracker_mut(&mut self) -> &mut Tracker {
        &mut self.tracker
    }

    pub fn into_tracker(self) -> Tracker {
        self.tracker
    }

    pub fn config(&self) -> &SessionConfig {
        &self.config
    }

    /// The run's figures so far.
    pub fn stats(&self) -> &RunStats {
        &self.stats
    }

    /// True while a stream is open.
    pub fn is_streaming(&self) -> bool {
        self.clock.is_streaming()
    }

    /// The fault held now (`~on_fault: wait`), if any.
    pub fn fault(&self) -> Option<StatusCode> {
        self.fault_active
    }

    /// The loop's timing line ([`RunStats::timing_summary`] at the nominal period).
    pub fn timing_summary(&self) -> String {
        self.stats.timing_summary(self.config.period_s)
    }

    fn stop(&self, code: StatusCode, why: String) -> Stop {
        Stop {
            code,
            why,
            latency_used_s: self.tracker.latency_s(),
            latency_estimate_s: self.tracker.latency_estimate_s(),
        }
    }

    fn stopped_status<'a>(&'a self, code: StatusCode, message: StatusMessage<'a>) -> StatusReport<'a> {
        StatusReport::stopped(code, message, self.tracker.latency_s(), self.tracker.latency_estimate_s())
    }

    /// Stops the arm (the empty message) and logs why.
    fn halt(io: &mut impl StreamIo, why: &str) {
        io.end_stream();
        io.log(LogLevel::Error, format_args!("stopping the arm: {why}"));
    }

    fn log_timing(&self, io: &mut impl StreamIo) {
        io.log(LogLevel::Info, format_args!("{}", self.timing_summary()));
    }

    /// SIGINT/SIGTERM: stops the arm (the empty message), logs why and the loop's timing; the
    /// caller publishes [`Stop::status`] (STOPPED_SHUTDOWN) and exits.
    pub fn shutdown(&mut self, io: &mut impl StreamIo) -> Stop {
        self.end_at_shutdown(io, StatusCode::StoppedShutdown, SHUTDOWN_MESSAGE.to_string())
    }

    /// A shutdown something else brought (the driver found dead, a second launch on the master,
    /// `why` naming it): the arm stopped as by [`StreamingSession::shutdown`], the stop `code`
    /// with `why` (STOPPED_FAULT for a driver's death: the path abandoned for the fault).
    pub fn shutdown_for(&mut self, io: &mut impl StreamIo, code: StatusCode, why: String) -> Stop {
        self.end_at_shutdown(io, code, why)
    }

    fn end_at_shutdown(&mut self, io: &mut impl StreamIo, code: StatusCode, why: String) -> Stop {
        Self::halt(io, &why);
        self.log_timing(io);
        self.stop(code, why)
    }

    /// One period of the session at `now_s` (the clock of the feedback's stamps and receive
    /// times, ROS time in the node). See the module's documentation.
    pub fn cycle(&mut self, now_s: f64, io: &mut impl StreamIo) -> SessionStep<'_> {
        let wake_s = io.wall_s();
        let period_s = self.last_wake_s.map(|w| wake_s - w);
        self.last_wake_s = Some(wake_s);
        let stale_s = self.config.stale_state_s;
        self.count_cycles_without_news(io);
        let cycles_limit = (stale_s / self.config.period_s).ceil().max(1.0) as usize;
        let hard_s = STALE_HARD_FACTOR * stale_s;
        let missed = (self.cycles_without_new, self.status_cycles_without_new);
        let (check, joint) =
            io.feedback(|f| (f.stop_reason_counted(now_s, stale_s, missed, cycles_limit, hard_s), f.joint));
        if let Some((code, why)) = check {
            return self.stop_for(code, why, now_s, io);
        }
        if let Some(code) = self.fault_active {
            if !self.ready_to_resume(io) {
                return SessionStep::Continue(Diagnostics::status(
                    self.stopped_status(code, StatusMessage::Text(&self.why)),
                ));
            }
            self.resumed(code, io);
        }
        let joint = joint.expect("checked by stop_reason");
        self.apply_live_obstacles(io);
        if joint.stamp_s > self.last_stamp_s {
            self.tracker.on_measurement(joint.stamp_s, &joint.q);
            self.last_stamp_s = joint.stamp_s;
        }
        if self.tracker.phase() == Phase::Done {
            return SessionStep::Continue(Diagnostics::status(
                self.stopped_status(StatusCode::Done, StatusMessage::Text(&self.done_message)),
            ));
        }
        if self.clock.is_stale(now_s) {
            io.log(LogLevel::Warn, format_args!("no point sent for {:.2} s (> ~stream_max_gap_s): ending the stream and restarting at the current position", self.config.stream_max_gap_s));
            io.end_stream();
            self.clock.stop();
            self.tracker.pause(now_s);
        }
        let compute_start_s = io.wall_s();
        if !self.clock.is_streaming() {
            return self.start_stream(now_s, io);
        }
        let (time_from_start_s, dt_s) = self.clock.next(now_s).expect("streaming");
        let cycle = match self.tracker.step(now_s, dt_s) {
            Ok(c) => c,
            Err(e) => return SessionStep::Stopped(self.tracker_stopped(e, io)),
        };
        io.send_point(&cycle.q_rad, &cycle.qdot_rad_s, time_from_start_s);
        self.stats.push_timing(io.wall_s() - compute_start_s, period_s);
        self.report(cycle, &joint.q, io)
    }

    /// Missed controller cycles, not wall time alone: counts the loop's own cycles without a
    /// new joint state and without a new robot status (after a stall of the node the backlog
    /// is read first).
    fn count_cycles_without_news(&mut self, io: &mut impl StreamIo) {
        let (newest_s, status_s) = io.feedback(|f| (f.joint.map(|j| j.stamp_s), f.status.map(|s| s.received_s)));
        if newest_s.is_some_and(|s| s > self.seen_stamp_s) {
            self.seen_stamp_s = newest_s.expect("checked");
            self.cycles_without_new = 0;
        } else {
            self.cycles_without_new += 1;
        }
        if status_s.is_some_and(|s| s > self.seen_status_s) {
            self.seen_status_s = status_s.expect("checked");
            self.status_cycles_without_new = 0;
        } else {
            self.status_cycles_without_new += 1;
        }
    }

    /// The robot cannot follow (stale state, alarm, e-stop, servos off, a refused point): on a
    /// new fault the stream stops and the arm with it; `~on_fault: exit` ends the session, `wait`
    /// reports the stop every period until the robot is ready again.
    fn stop_for(&mut self, code: StatusCode, why: String, now_s: f64, io: &mut impl StreamIo) -> SessionStep<'_> {
        if self.fault_active != Some(code) {
            if self.clock.is_streaming() {
                self.clock.stop();
                self.tracker.pause(now_s);
            }
            Self::halt(io, &why);
            if self.fault_active.is_none() {
                self.stopped_why.clear();
            } else {
                self.stopped_why.push_str(", then ");
            }
            self.stopped_why.push_str(&format!("{} ({why})", code.name()));
            self.fault_active = Some(code);
            self.fault_since_s = now_s;
            self.ready_cycles = 0;
            if self.config.on_fault == OnFault::Exit {
                self.log_timing(io);
                return SessionStep::Stopped(self.stop(code, why));
            }
            // A refused point ended that stream; the next one starts at the current position.
            io.feedback(|f| f.refused = None);
            // The node never re-enables the servos itself: after an alarm or an e-stop an
            // operator clears it and calls robot_enable; stale state recovers by itself.
            io.log(LogLevel::Warn, format_args!("{WAIT_MESSAGE}"));
        }
        self.why = why;
        SessionStep::Continue(Diagnostics::status(self.stopped_status(code, StatusMessage::Text(&self.why))))
    }

    /// `~on_fault: wait`, the stop rules clear: true once the controller has been ready again
    /// ([`DriverFeedback::resume_blocker`]) for [`RESUME_READY_S`]; meanwhile the status says
    /// what it waits for.
    fn ready_to_resume(&mut self, io: &mut impl StreamIo) -> bool {
        let since_s = self.fault_since_s;
        match io.feedback(|f| f.resume_blocker(since_s)) {
            Some(blocker) => {
                self.ready_cycles = 0;
                self.why =
                    format!("waiting for the controller to be ready again: {blocker} (stopped: {})", self.stopped_why);
                false
            }
            None => {
                self.ready_cycles += 1;
                let needed = (RESUME_READY_S / self.config.period_s).ceil().max(1.0) as usize;
                if self.ready_cycles < needed {
                    self.why = format!(
                        "the controller is ready again: restarting after {RESUME_READY_S} s of it (stopped: {})",
                        self.stopped_why
                    );
                }
                self.ready_cycles >= needed
            }
        }
    }

    /// The fault held is over: said, and named in DONE's message.
    fn resumed(&mut self, code: StatusCode, io: &mut impl StreamIo) {
        self.fault_active = None;
        io.log(
            LogLevel::Info,
            format_args!(
                "recovered from {}: restarting the stream at the current position (stopped: {})",
                code.name(),
                self.stopped_why
            ),
        );
        let first = self.done_message == GOAL_REACHED;
        self.done_message.push_str(if first { " after recovering from " } else { "; and from " });
        self.done_message.push_str(&self.stopped_why);
    }

    /// A new live set: the guard checks against it from now, or holds the arm while the
    /// obstacles input cannot be used safely (every step halts, said on `~status`).
    fn apply_live_obstacles(&mut self, io: &mut impl StreamIo) {
        let Some(live) = io.take_live() else {
            return;
        };
        let Some(guard) = self.tracker.guard_mut() else {
            return;
        };
        let was_holding = guard.hold().is_some();
        // A camera's cloud changes every frame: its counts are logged when they change.
        let counts = (guard.live().len(), guard.live_shapes().len());
        match guard.apply_update(live) {
            Ok(()) => match guard.hold() {
                Some(why) => {
                    io.log(LogLevel::Error, format_args!("obstacles: holding the arm until a usable message: {why}"))
                }
                None if !was_holding && counts == (guard.live().len(), guard.live_shapes().len()) => {}
                None => {
                    if was_holding {
                        io.log(LogLevel::Info, format_args!("obstacles: usable again, the hold is lifted"));
                    }
                    match guard.live_shapes().len() {
                        0 => io.log(
                            LogLevel::Info,
                            format_args!("clearance guard: {} live sphere(s) from `obstacles`", guard.live().len()),
                        ),
                        n => io.log(
                            LogLevel::Info,
                            format_args!(
                                "clearance guard: {} live sphere(s) and {n} live box(es) or cylinder(s) from `obstacles`",
                                guard.live().len()
                            ),
                        ),
                    }
                }
            },
            Err(e) => io.log(LogLevel::Error, format_args!("obstacles: {e}: holding the arm until a usable message")),
        }
    }

    /// A new stream from the current position (the first point: it, at zero velocity); a
    /// tracker that cannot begin ends the session.
    fn start_stream(&mut self, now_s: f64, io: &mut impl StreamIo) -> SessionStep<'_> {
        let q_start = io.feedback(|f| f.start_position()).expect("checked by stop_reason");
        match self.tracker.begin_at(now_s, &q_start) {
            Ok(q0) => {
                let t0 = self.clock.start(now_s);
                io.send_point(&q0, &JointVector::zeros(), t0);
                io.log(
                    LogLevel::Info,
                    format_args!("stream started at the current position {:?} (zero velocity)", q0.as_slice()),
                );
                SessionStep::Continue(Diagnostics::default())
            }
            Err(e) => {
                let why = format!("cannot start: {e}");
                Self::halt(io, &why);
                SessionStep::Stopped(self.stop(StatusCode::StoppedFault, why))
            }
        }
    }

    /// The tracker's fault or collision stop ends the stream and the session.
    fn tracker_stopped(&mut self, e: TrackerError, io: &mut impl StreamIo) -> Stop {
        self.clock.stop();
        let code = if matches!(e, TrackerError::Collision(_) | TrackerError::Contact(_)) {
            StatusCode::StoppedCollision
        } else {
            StatusCode::StoppedFault
        };
        let why = e.to_string();
        Self::halt(io, &why);
        self.log_timing(io);
        self.stop(code, why)
    }

    /// Diagnostics of a step: the measured arm against the reference, the status (logged on a
    /// new collision halt) and, at the goal, the stream's end with the accuracy and timing.
    /// (Shared borrows of the tracker: the message's joint name, the guard's verdict.)
    fn report(&mut self, cycle: Cycle, q_measured: &JointVector, io: &mut impl StreamIo) -> SessionStep<'_> {
        let m = self.tracker.measured().expect("measured");
        if cycle.status == StatusCode::HaltForCollision && self.last_code != Some(StatusCode::HaltForCollision) {
            io.log(LogLevel::Warn, format_args!("{}", self.status_message(&cycle)));
        }
        self.last_code = Some(cycle.status);
        let actual_rotation = *self.tracker.chain().forward(q_measured).rotation.matrix();
        self.stats.record_measured(&m, &self.goal_m, self.duration_s, self.config.arrival_tolerance_m);
        let done = self.tracker.phase() == Phase::Done;
        if done {
            self.finish(&m, io);
        }
        let message = self.status_message(&cycle);
        let tracker = &self.tracker;
        let diagnostics = Diagnostics {
            status: Some(StatusReport {
                code: cycle.status,
                message,
                velocity_scale: cycle.velocity_scale,
                min_singular_value: cycle.min_singular_value,
                damping: cycle.damping,
                latency_used_s: cycle.latency_s,
                latency_estimate_s: tracker.latency_estimate_s(),
                limiting_joint: cycle.limiting_joint,
                clearance_m: cycle.clearance_m,
            }),
            cycle: Some(cycle),
            measured: Some((m, actual_rotation)),
            done: done.then(|| {
                StatusReport::stopped(
                    StatusCode::Done,
                    StatusMessage::Text(&self.done_message),
                    tracker.latency_s(),
                    tracker.latency_estimate_s(),
                )
            }),
        };
        if done && self.config.exit_when_done {
            SessionStep::Done(diagnostics)
        } else {
            SessionStep::Continue(diagnostics)
        }
    }

    /// The status message of a step: the guard's verdict, the limiting joint or the code alone.
    fn status_message(&self, cycle: &Cycle) -> StatusMessage<'_> {
        // The dampers' word, unless the guard itself slowed or halted the command.
        let guard_acted = self.tracker.guard_step().is_some_and(|g| g.status_code().is_some());
        if let Some(a) = self.tracker.avoiding().filter(|_| !guard_acted) {
            return StatusMessage::Text(a.text());
        }
        match (cycle.status, cycle.limiting_joint, self.tracker.guard_step()) {
            (StatusCode::DecelerateForCollision | StatusCode::HaltForCollision, _, Some(g)) => {
                StatusMessage::Guard(cycle.status, g)
            }
            (_, Some(j), _) => StatusMessage::Joint(cycle.status, self.tracker.chain().joint_names()[j]),
            _ => StatusMessage::Name(cycle.status),
        }
    }

    /// The goal is reached: ends the stream and logs the accuracy and the loop's timing.
    fn finish(&mut self, m: &Measured, io: &mut impl StreamIo) {
        io.end_stream();
        self.clock.stop();
        let final_m = (self.goal_m - m.actual_position_m).norm();
        io.log(
            LogLevel::Info,
            format_args!(
                "goal reached: {}, latency estimate {}",
                self.stats.accuracy_summary(final_m, self.config.arrival_tolerance_m, self.duration_s),
                self.tracker.latency_estimate_s().map(|d| format!("{d:.3} s")).unwrap_or_else(|| "none".into())
            ),
        );
        io.log(LogLevel::Info, format_args!("{}", self.stats.timing_summary(self.config.period_s)));
    }
}
