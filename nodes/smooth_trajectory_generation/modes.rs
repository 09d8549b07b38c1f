//! The servos enabled, then one of the three modes, each the library's (its stop, done and
//! timeout rules): the streaming session (`dik::modes::session`) called once a period, trajectory
//! mode (`dik::modes::trajectory_mode`) and position mode (`dik::modes::position_mode`) behind
//! [`PathNodeIo`]; or, for a degenerate path the arm is at, the DONE hold alone.

use std::time::{Duration, Instant};

use motomini_dik::arm::feasibility::ArmSetup;
use motomini_dik::controller::PATH_START_TOLERANCE_RAD;
use motomini_dik::datafile::PathPoint;
use motomini_dik::dik::modes::path_mode::{hold_done, publish_stopped, PathDone, PathStop};
use motomini_dik::dik::modes::position_mode::PositionRun;
use motomini_dik::dik::modes::session::{OnFault, SessionStep, StreamingSession};
use motomini_dik::dik::modes::status::StatusCode;
use motomini_dik::dik::modes::supervisor::RECENT_LEN;
use motomini_dik::dik::modes::trajectory_mode::TrajectoryRun;
use motomini_dik::dik::Tracker;
use motomini_dik::reference::Reference;
use rosrust_msg::motomini_dik::Reference as ReferenceMsg;
use rosrust_msg::std_srvs::{Trigger, TriggerReq};

use crate::causes::{shutdown_cause, stop_cause};
use crate::ros_io::{NodeIo, PathNodeIo};
use crate::{now_s, shutdown_requested, wait_until, Exit, Node};

/// The DONE message of a degenerate path the arm is at.
const AT_GOAL: &str = "already at the goal (degenerate path)";

impl Node {
    /// The end of a run that needed no motion: DONE, then as after any goal (exit or stay).
    pub fn finish_at_goal(&self) -> Exit {
        self.out.stopped(motomini_dik::dik::StatusCode::Done, AT_GOAL);
        self.after_goal(&mut PathNodeIo::unconnected(self), AT_GOAL)
    }

    /// After the goal: exit (`~exit_when_done`), or DONE every period until a shutdown (the
    /// goal was reached all the same: `Exit::Done`).
    fn after_goal(&self, io: &mut PathNodeIo, message: &str) -> Exit {
        if !self.params.session.exit_when_done {
            hold_done(io, self.params.session.period_s, message);
        }
        Exit::Done
    }

    pub fn enable(&self) -> Result<(), String> {
        let p = &self.params;
        rosrust::wait_for_service("robot_enable", Some(Duration::from_secs_f64(p.startup_timeout_s)))
            .map_err(|e| format!("service robot_enable not available: {e}"))?;
        let client = rosrust::client::<Trigger>("robot_enable").map_err(|e| format!("robot_enable: {e}"))?;
        let res = client
            .req(&TriggerReq {})
            .map_err(|e| format!("robot_enable call failed: {e}"))?
            .map_err(|e| format!("robot_enable failed: {e}"))?;
        if !res.success {
            return Err(format!("robot_enable refused: {}", res.message));
        }
        rosrust::ros_info!("robot_enable: {}", res.message);
        let ok = wait_until(&self.shared, p.enable_timeout_s, |s| {
            s.feedback.status.is_some_and(|st| st.motion_possible && st.drives_powered)
        });
        if !ok {
            let st = self.shared.lock().unwrap().feedback.status;
            return Err(match st {
                Some(s) => format!("motion not possible {} s (~enable_timeout_s) after robot_enable (drives_powered {}, e_stopped {}, in_error {} code {})", p.enable_timeout_s, s.drives_powered, s.e_stopped, s.in_error, s.error_code),
                None => "no robot_status".into(),
            });
        }
        Ok(())
    }

    /// A full window of joint states for the averaged start point (a stream's, a trajectory's).
    fn wait_for_window(&self) {
        wait_until(&self.shared, 3.0, |s| s.feedback.recent_len() >= RECENT_LEN);
    }

    /// Streaming mode: the library's session (`dik::modes::session`: stop rules, `~on_fault`, restarts,
    /// the stream's clock, the tracker, the run's figures) called once a period; the node moves
    /// its messages (`NodeIo`) and publishes what each cycle returns.
    pub fn run_streaming(&self, tracker: Tracker) -> Exit {
        let p = &self.params;
        let mut session = match StreamingSession::new(tracker, p.session.clone()) {
            Ok(s) => s,
            Err(e) => return Exit::Fault(format!("parameters ~stream_lead_s/~stream_max_gap_s: {e}")),
        };
        self.wait_for_window();
        // A message published before the driver's subscription is connected is lost, and a lost
        // start point makes the next one an invalid start: wait for the connection first.
        if !wait_until(&self.shared, p.startup_timeout_s, |_| self.out.command.subscriber_count() > 0) {
            return Exit::Fault(format!(
                "nobody subscribes joint_command within {} s: is the driver running?",
                p.startup_timeout_s
            ));
        }
        std::thread::sleep(Duration::from_millis(100));
        let rate = rosrust::rate(1.0 / p.session.period_s);
        let mut io = NodeIo { node: self, live_version: self.live_version(), wall: Instant::now() };
        // The goal reached and held (without `~exit_when_done`): a shutdown then ends a run done.
        let mut reached = false;
        loop {
            if shutdown_requested() {
                let stop = match shutdown_cause() {
                    Some((code, why)) if !reached => session.shutdown_for(&mut io, code, why),
                    _ => session.shutdown(&mut io),
                };
                self.out.report(&stop.status());
                return match stop.code {
                    _ if reached => Exit::Done,
                    StatusCode::StoppedShutdown => Exit::Signal,
                    _ => Exit::Fault(stop.why),
                };
            }
            match session.cycle(now_s(), &mut io) {
                SessionStep::Continue(d) => {
                    reached |= d.done.is_some();
                    self.out.diagnostics(&d)
                }
                SessionStep::Done(d) => {
                    self.out.diagnostics(&d);
                    return Exit::Done;
                }
                SessionStep::Stopped(mut stop) => {
                    if let Some(why) = stop_cause(stop.code, &stop.why) {
                        stop.why = why;
                    }
                    self.out.report(&stop.status());
                    return Exit::Fault(stop.why);
                }
            }
            rate.sleep();
        }
    }

    /// Trajectory mode (`dik::modes::trajectory_mode`): the closed-loop DIK computed ahead from the
    /// arm's position at rest, sent as ONE joint_path_command, watched to the goal.
    pub fn run_trajectory(&self, reference: &Reference) -> Exit {
        let mut io = match PathNodeIo::connect(self) {
            Ok(io) => io,
            Err(why) => return Exit::Fault(why),
        };
        let p = &self.params;
        if p.session.on_fault == OnFault::Wait {
            rosrust::ros_warn!(
                "~on_fault: wait does not apply to ~mode: trajectory: a fault stops the arm and the node exits"
            );
        }
        self.wait_for_window();
        let run = TrajectoryRun {
            arm: ArmSetup::new(&self.chain, &self.rd, &self.limiter),
            reference,
            tracker: &p.tracker,
            period_s: p.session.period_s,
            stale_state_s: p.session.stale_state_s,
            arrival_tolerance_m: p.session.arrival_tolerance_m,
        };
        let result = run.run(&mut io, self.live_check());
        self.path_end(&mut io, result)
    }

    /// Position mode (`dik::modes::position_mode`): each data-file point its own awaited move.
    pub fn run_position(&self, msg: &ReferenceMsg, points: &[PathPoint]) -> Exit {
        let mut io = match PathNodeIo::connect(self) {
            Ok(io) => io,
            Err(why) => return Exit::Fault(why),
        };
        let p = &self.params;
        let run = PositionRun {
            chain: &self.chain,
            points,
            rotation_desired: &self.rd,
            per_point_orientation: msg.per_point_orientation,
            velocity_limits_rad_s: self.chain.velocity_limits_rad_s() * p.velocity_fraction,
            accel_limits_rad_s2: *self.limiter.accel_limits_rad_s2(),
            start_tolerance_rad: PATH_START_TOLERANCE_RAD,
            tolerance_rad: p.position_tolerance_rad,
            timeout_s: p.position_timeout_s,
            stale_state_s: p.session.stale_state_s,
        };
        let result = run.run(&mut io, self.live_check());
        self.path_end(&mut io, result)
    }

    /// How a path mode's run ends the node: position mode exits at the goal; trajectory mode as
    /// after any goal; a shutdown with status 3, any other stop with status 1.
    fn path_end(&self, io: &mut PathNodeIo, result: Result<PathDone, PathStop>) -> Exit {
        match result {
            Ok(PathDone::Position { .. }) => Exit::Done,
            Ok(done) => self.after_goal(io, done.message()),
            Err(stop) if stop.code() == StatusCode::StoppedShutdown => Exit::Signal,
            Err(stop) => {
                let why = stop.to_string();
                match stop_cause(stop.code(), &why) {
                    Some(named) => {
                        publish_stopped(io, stop.code(), &named);
                        Exit::Fault(named)
                    }
                    None => Exit::Fault(why),
                }
            }
        }
    }
}
