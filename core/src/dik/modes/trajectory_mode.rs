//! Trajectory mode: the closed-loop DIK computed ahead on an ideal plant ([`super::ahead`]:
//! the streaming law and limits) from the arm's position at rest, sent as ONE
//! `joint_path_command` (points every period), then watched until the goal: the measured arm
//! against the reference on `~tracking_error`, `~desired_pose`, `~actual_pose`, the planned
//! step's status on `~status`; the stop rules ([`super::path_mode::await_head`]) call
//! `stop_motion`. Behind [`PathIo`], so the tests run it against a simulated driver.
//!
//! Reference clock: the driver starts the trajectory at a time the node does not know
//! (motoman_driver's own overhead, the controller's latency), so the clock starts at the
//! motion's onset: the first joint state a joint of which is [`ONSET_RAD`] from the start (the
//! rule the streaming tracker uses), placed at the planned trajectory time at which the plan
//! crosses the same rule.
//!
//! Done: at the goal (`goal_tolerance` of the tracker's configuration, position and
//! orientation) and a `robot_status` received after the earliest possible end says the arm no
//! longer moves. Timeout: the planned duration plus `goal_timeout_s` after the command was
//! accepted. New live spheres: the rest of the trajectory, from where the arm is, is checked
//! against them; the controller executes what was sent, so a collision ahead stops the motion.

use nalgebra::Matrix3;

use crate::arm::feasibility::ArmSetup;
use crate::kinematics::{Chain, JointVector};
use crate::reference::Reference;

use super::ahead::{joint_trajectory, AheadTrajectory};
use super::path_mode::{await_head, halt, publish_stopped, JointPoint, LiveCheck, PathDone, PathIo, PathStop, Sent};
use super::path_mode::{shutdown_stop, SendError, POLL_S};
use super::session::{LogLevel, StatusMessage, StatusReport};
use super::status::StatusCode;
use super::timing::RunStats;
use crate::dik::law::task::task_error;
use crate::dik::law::tracker::{Measured, TrackerConfig, ONSET_RAD};

/// What a trajectory-mode run needs besides the driver.
pub struct TrajectoryRun<'a> {
    /// The arm: its chain, the loop's limiter and the held tool orientation R_d (base frame)
    /// when the reference has no orientation track.
    pub arm: ArmSetup<'a>,
    pub reference: &'a Reference,
    pub tracker: &'a TrackerConfig,
    /// The trajectory's point spacing (s, `~period`).
    pub period_s: f64,
    /// `~stale_state_timeout_s`.
    pub stale_state_s: f64,
    /// `~arrival_tolerance_m` (the run's figures).
    pub arrival_tolerance_m: f64,
}

impl TrajectoryRun<'_> {
    /// Runs the mode from the arm's resting position (the feedback's
    /// [`start_position`](super::supervisor::DriverFeedback::start_position)): computed, checked
    /// against `live` (every sphere known), sent, watched. Every stop is published and logged.
    pub fn run(&self, io: &mut impl PathIo, mut live: LiveCheck) -> Result<PathDone, PathStop> {
        await_head(io, self.stale_state_s, false)?;
        let Some(q_start) = io.feedback(|f| f.start_position()) else {
            return Err(halt(io, PathStop::NoJointStates, false));
        };
        let ahead = self.compute(io, &q_start)?;
        // The whole trajectory against every sphere known now, before it is sent (later live
        // spheres are checked against the rest of it while it runs).
        let q_points: Vec<JointVector> = ahead.samples.iter().map(|s| s.q_rad).collect();
        if let Err(c) = live.check(io, &q_points) {
            let why = match c.segment() {
                Some(k) => format!("trajectory mode: the computed trajectory would take the arm too close to a sphere at point {} (t = {:.3} s): {c}; nothing sent", k + 1, (k + 1) as f64 * self.period_s),
                None => format!("trajectory mode: {c}; nothing sent"),
            };
            return Err(halt(io, PathStop::Collision(why), false));
        }
        if io.shutdown_requested() {
            let stop = shutdown_stop(io);
            return Err(halt(io, stop, false));
        }
        let points: Vec<JointPoint> = ahead
            .samples
            .iter()
            .map(|s| JointPoint { time_s: s.time_s, q_rad: s.q_rad, qdot_rad_s: s.qdot_rad_s })
            .collect();
        let sent = Sent::Trajectory { points: points.len() };
        match io.send_path(&points) {
            Ok(()) => {}
            Err(SendError::Refused { code }) => return Err(halt(io, PathStop::Refused { sent, code }, false)),
            Err(SendError::Failed(error)) => return Err(halt(io, PathStop::SendFailed { sent, error }, false)),
        }
        let sent_s = io.now_s();
        io.log(
            LogLevel::Info,
            format_args!("joint_path_command accepted: {} points, {:.3} s", points.len(), ahead.duration_s()),
        );
        self.watch(io, &ahead, &q_start, sent_s, live)
    }

    fn compute(&self, io: &mut impl PathIo, q_start: &JointVector) -> Result<AheadTrajectory, PathStop> {
        let r = self.reference;
        let ahead = joint_trajectory(&self.arm, r, self.tracker, q_start, self.period_s)
            .map_err(|e| halt(io, PathStop::Computed(e), false))?;
        io.log(
            LogLevel::Info,
            format_args!(
                "trajectory computed ahead: {} points every {} s over {:.3} s (reference {:.3} s from {:.3} s), joint velocity at most {:.3} of the URDF limits",
                ahead.samples.len(),
                self.period_s,
                ahead.duration_s(),
                r.duration_s(),
                ahead.reference_start_s,
                ahead.max_velocity_fraction(&self.arm.chain.velocity_limits_rad_s())
            ),
        );
        Ok(ahead)
    }

    /// The await loop after the trajectory was accepted at `sent_s`.
    fn watch(
        &self,
        io: &mut impl PathIo,
        ahead: &AheadTrajectory,
        q_start: &JointVector,
        sent_s: f64,
        mut live: LiveCheck,
    ) -> Result<PathDone, PathStop> {
        let reference = self.reference;
        let goal = reference.goal_m();
        let duration_s = reference.duration_s();
        let (goal_m, goal_rad) = self.tracker.goal_tolerance;
        let planned_s = ahead.duration_s();
        let timeout_s = planned_s + self.tracker.goal_timeout_s;
        let plan_onset_s = ahead.onset_s(ONSET_RAD).unwrap_or(0.0);
        let mut stats = RunStats::default();
        let mut last_stamp = f64::NEG_INFINITY;
        // ROS time of the trajectory's time 0 on the arm, from the onset.
        let mut plan_origin_s: Option<f64> = None;
        loop {
            let (j, status) = await_head(io, self.stale_state_s, true)?;
            let now_s = io.now_s();
            if now_s - sent_s > timeout_s {
                let stop = PathStop::GoalTimeout {
                    after_s: now_s - sent_s,
                    planned_s,
                    goal_timeout_s: self.tracker.goal_timeout_s,
                };
                return Err(halt(io, stop, true));
            }
            if j.stamp_s <= last_stamp {
                io.sleep_s(POLL_S);
                continue;
            }
            last_stamp = j.stamp_s;
            let k = plan_origin_s.map(|o| ((j.stamp_s - o) / self.period_s).floor().max(0.0) as usize).unwrap_or(0);
            let rest = || std::iter::once(j.q).chain(ahead.samples.iter().skip(k).map(|s| s.q_rad)).collect();
            if let Some(why) = live.blocks(io, rest) {
                return Err(halt(io, PathStop::Collision(format!("trajectory mode: {why}")), true));
            }
            if plan_origin_s.is_none() && (j.q - q_start).amax() > ONSET_RAD {
                plan_origin_s = Some(j.stamp_s - plan_onset_s);
                io.log(
                    LogLevel::Info,
                    format_args!("motion onset {:.3} s after the joint_path_command was accepted", j.stamp_s - sent_s),
                );
            }
            let plan_t = plan_origin_s.map(|o| j.stamp_s - o);
            let (m, actual_rotation) = self.measure(ahead, &j.q, j.stamp_s, plan_t);
            io.measured(&m, &actual_rotation);
            stats.record_measured(&m, &goal, duration_s, self.arrival_tolerance_m);
            publish_planned_status(io, self.arm.chain, ahead, plan_t);
            let at_rest = status.is_some_and(|s| !s.in_motion && s.received_s > sent_s + planned_s);
            if m.goal_distance_m < goal_m && m.error.fixed_rows::<3>(3).norm() < goal_rad && at_rest {
                let summary = stats.accuracy_summary(m.goal_distance_m, self.arrival_tolerance_m, duration_s);
                io.log(LogLevel::Info, format_args!("goal reached: {summary}"));
                let done = PathDone::Trajectory {
                    onset_after_s: plan_origin_s.map(|o| o + plan_onset_s - sent_s),
                    done_after_s: j.stamp_s - sent_s,
                    planned_s,
                    final_error_m: m.goal_distance_m,
                };
                io.log(LogLevel::Info, format_args!("trajectory mode: {}", DoneLine(&done)));
                publish_stopped(io, StatusCode::Done, done.message());
                return Ok(done);
            }
        }
    }

    /// The arm at `q` (stamp `stamp_s`, trajectory time `plan_t`) against the reference, and
    /// the arm's rotation.
    fn measure(
        &self,
        ahead: &AheadTrajectory,
        q: &JointVector,
        stamp_s: f64,
        plan_t: Option<f64>,
    ) -> (Measured, Matrix3<f64>) {
        let pose = self.arm.chain.forward(q);
        let reference_time_s = plan_t.map(|t| ahead.reference_time_s(t)).filter(|t| *t >= 0.0);
        let desired = self.reference.sample_at(reference_time_s.unwrap_or(0.0));
        let desired_rotation = desired.rotation_or(self.arm.rotation_desired);
        let m = Measured {
            stamp_s,
            reference_time_s,
            desired_position_m: desired.position_m,
            desired_rotation,
            actual_position_m: pose.translation.vector,
            error: task_error(&desired.position_m, &desired_rotation, &pose),
            goal_distance_m: (self.reference.goal_m() - pose.translation.vector).norm(),
        };
        (m, *pose.rotation.matrix())
    }
}

/// The log line of a trajectory-mode goal.
struct DoneLine<'a>(&'a PathDone);

impl std::fmt::Display for DoneLine<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let PathDone::Trajectory { onset_after_s, done_after_s, planned_s, .. } = self.0 else { return Ok(()) };
        match onset_after_s {
            Some(s) => write!(f, "motion onset {s:.3} s after the joint_path_command")?,
            None => write!(f, "motion onset - after the joint_path_command")?,
        }
        write!(f, ", done {done_after_s:.3} s after it (trajectory {planned_s:.3} s)")
    }
}

/// `~status` in trajectory mode: the planned step the arm executes at trajectory time `plan_t`
/// (None: the motion has not started).
fn publish_planned_status(io: &mut impl PathIo, chain: &Chain, ahead: &AheadTrajectory, plan_t: Option<f64>) {
    let waiting = |code, text| StatusReport {
        velocity_scale: 1.0,
        ..StatusReport::stopped(code, StatusMessage::Text(text), 0.0, None)
    };
    let report = match plan_t {
        None => waiting(StatusCode::Waiting, "joint_path_command accepted: waiting for the motion to start"),
        Some(t) if t > ahead.duration_s() => {
            waiting(StatusCode::HoldingGoal, "trajectory executed: waiting for the arm to settle")
        }
        Some(t) => {
            let s = ahead.sample_at(t);
            let message = match s.limiting_joint {
                Some(j) => StatusMessage::Joint(s.status, chain.joint_names()[j]),
                None => StatusMessage::Name(s.status),
            };
            StatusReport {
                code: s.status,
                message,
                velocity_scale: s.velocity_scale,
                min_singular_value: s.min_singular_value,
                damping: s.damping,
                latency_used_s: 0.0,
                latency_estimate_s: None,
                limiting_joint: s.limiting_joint,
                clearance_m: f64::NAN,
            }
        }
    };
    io.status(&report);
}
