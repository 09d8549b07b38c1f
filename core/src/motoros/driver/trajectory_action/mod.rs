//! # The `FollowJointTrajectory` action server, ROS-free
//!
//! The goal state machine of industrial_robot_client's `joint_trajectory_action` (the node
//! MoveIt's simple controller manager talks to on a Motoman), over the [`Driver`] in-process
//! instead of the `joint_path_command` topic, with actionlib's goal bookkeeping. The ROS side
//! (topics `joint_trajectory_action/{goal,cancel,status,feedback,result}`) is
//! `src/driver_node/trajectory_action.rs`; every decision is here, with times as `now_s`.
//!
//! Rules (fact sheet `/work/shared/motoros-simple-message.md` §4.7, §4.6):
//! - a goal is **rejected** (REJECTED) until joint feedback has been received, when its
//!   trajectory is empty (INVALID_GOAL), or when its joint names are not exactly
//!   `controller_joint_names` in some order (INVALID_JOINTS); a rejected goal leaves the
//!   running one alone;
//! - otherwise it is **accepted**: a running goal is preempted first (STOP_MOTION and an empty
//!   trajectory, old goal PREEMPTED), then the trajectory goes to the driver as a
//!   `joint_path_command` in controller joint order. If the driver's validation refuses it
//!   (start position, velocities, limits, not enabled, ...) the goal is REJECTED at once with
//!   the driver's message and INVALID_GOAL, as ros_control's joint_trajectory_controller
//!   rejects a goal that fails its validation (nothing was sent; a goal the driver answers by
//!   stopping the running motion is ABORTED);
//! - the goal's **tolerances** (`control_msgs/FollowJointTrajectoryGoal`), with
//!   joint_trajectory_controller's meaning of each value: a `JointTolerance.position` > 0 is a
//!   bound (rad), 0 the server's default, < 0 none. `goal_tolerance`: each joint within its
//!   bound of the last point for success (default `goal_threshold_rad`, industrial_robot_client's
//!   0.01 rad). `path_tolerance`: while the goal runs, each joint within its bound of the
//!   trajectory's own position at that time (linear between points, cubic where both points
//!   give velocities; default: not checked), the time counted from when `in_motion` first went
//!   TRUE (the controller's start latency is not a path error), else ABORTED with
//!   PATH_TOLERANCE_VIOLATED and STOP_MOTION. `goal_time_tolerance` > 0: the goal must succeed
//!   within the last point's time_from_start plus it, counted from acceptance (the start latency
//!   is inside: docs/moveit.md), else ABORTED with GOAL_TOLERANCE_VIOLATED and STOP_MOTION; 0:
//!   no deadline (industrial_robot_client's behaviour; joint_trajectory_controller's default
//!   `constraints/goal_time` is 0 too). A tolerance naming no controller joint, or a NaN, is
//!   REJECTED (INVALID_JOINTS / INVALID_GOAL). Velocity and acceleration tolerances are not
//!   checked: [`Step::notes`] says so for a goal that sets them, for the node to log;
//! - it **succeeds** when the feedback positions are within the goal tolerance of the last
//!   point and `robot_status.in_motion` is FALSE (or UNKNOWN, as upstream); checking starts
//!   once in_motion has been TRUE since the goal was accepted or half the trajectory's duration
//!   has passed;
//! - it is **aborted** when feedback stops for `feedback_timeout_s` (1.0 s, the upstream
//!   watchdog), with STOP_MOTION. control_msgs has no error code for lost feedback (upstream
//!   leaves 0, SUCCESSFUL): we give PATH_TOLERANCE_VIOLATED, as the path can no longer be checked;
//! - a **cancel** of the running goal sends STOP_MOTION and an empty trajectory; the goal
//!   becomes PREEMPTED (actionlib's setCanceled on an ACTIVE goal). Cancels follow actionlib's
//!   GoalID rules (empty id and zero stamp: all goals; an id: that goal; a stamp: every goal
//!   stamped at or before it), and a later goal stamped at or before the last cancel stamp is
//!   RECALLED on arrival, as actionlib's ActionServer does;
//! - a point of this goal **refused by the controller** (the driver's
//!   [`DriverEvent::Refused`](super::motoman::DriverEvent::Refused), published on
//!   `motion_refused`) aborts the goal with the refusal's text (INVALID_GOAL) and STOP_MOTION.
//!   This is better than upstream, where a refused point leaves the goal ACTIVE until the
//!   client cancels or times out (§4.7, last point).
//!
//! Finished goals stay in the status list for `status_keep_s` (actionlib's 5 s
//! `status_list_timeout`), so a client always sees its goal's final state before it goes.
//!
//! | module | one idea |
//! |---|---|
//! | [`goal`] | actionlib's goal bookkeeping types: states, ids, statuses, results, error codes |
//! | [`validation`] | the server's checks before a goal is accepted, the trajectory in controller joint order |
//! | [`tolerances`] | the goal's tolerances resolved per joint, success, path and goal-time violations |
//!
//! The action's state machine (goals, cancels, the periodic check) is here.

use crate::kinematics::{JointVector, DOF};

use super::motoman::{Driver, Outcome};
use super::trajectory::Trajectory;
use super::NotPositive;

mod goal;
mod tolerances;
mod validation;

pub use goal::{error_code, GoalId, GoalResult, GoalState, GoalStatus};
pub use tolerances::{desired_at, unhonoured, within, GoalTolerances, JointTolerance};
pub use validation::controller_order;

use tolerances::Bounds;
use validation::finite_vector;

/// `robot_status.in_motion` (industrial_msgs/TriState, fact sheet §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InMotion {
    True,
    False,
    Unknown,
}

impl InMotion {
    /// From the TriState value: 1 TRUE, 0 FALSE, anything else UNKNOWN.
    pub fn from_tri_state(v: i32) -> InMotion {
        match v {
            1 => InMotion::True,
            0 => InMotion::False,
            _ => InMotion::Unknown,
        }
    }
}

/// The action's numbers; [`ActionConfig::new`] gives industrial_robot_client's.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionConfig {
    /// `controller_joint_names`, in controller order.
    pub joint_names: [String; DOF],
    /// `~constraints/goal_threshold` (rad): 0.01.
    pub goal_threshold_rad: f64,
    /// The watchdog: no feedback for this long aborts the goal (s): 1.0.
    pub feedback_timeout_s: f64,
    /// How long a finished goal stays in the status list (s): actionlib's 5.0.
    pub status_keep_s: f64,
}

impl ActionConfig {
    pub fn new(joint_names: [String; DOF]) -> ActionConfig {
        ActionConfig { joint_names, goal_threshold_rad: 0.01, feedback_timeout_s: 1.0, status_keep_s: 5.0 }
    }

    /// Checks every number; Err names it.
    pub fn validate(&self) -> Result<(), NotPositive> {
        for (name, v) in [
            ("constraints/goal_threshold", self.goal_threshold_rad),
            ("feedback_timeout_s", self.feedback_timeout_s),
            ("status_keep_s", self.status_keep_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(NotPositive { field: name, value: v });
            }
        }
        Ok(())
    }
}

/// What the action server needs of the driver. [`Driver`] implements it; the node wraps it to
/// report each command on `~command_result`, tests use a fake.
pub trait MotionExecutor {
    /// Sends `trajectory` (controller joint order) as a `joint_path_command`. Returns the
    /// driver's outcome and, when it was accepted, the path's serial for [`Self::path_refusal`].
    fn start_path(&self, now_s: f64, trajectory: &Trajectory) -> (Outcome, Option<u64>);
    /// Stops the arm: STOP_MOTION, then an empty trajectory (upstream's stop, §4.6).
    fn stop(&self, now_s: f64) -> Outcome;
    /// The text of the controller's refusal of a point of path `serial`, if there was one.
    fn path_refusal(&self, serial: u64) -> Option<String>;
}

impl MotionExecutor for Driver {
    fn start_path(&self, now_s: f64, trajectory: &Trajectory) -> (Outcome, Option<u64>) {
        let outcome = self.joint_path_command(now_s, trajectory);
        // The serial is read just after the acceptance: only another client's path accepted in
        // between (after all of ours was sent) could be mistaken for ours.
        let serial = outcome.is_accepted().then(|| self.path_serial());
        (outcome, serial)
    }
    fn stop(&self, now_s: f64) -> Outcome {
        let stopped = self.stop_motion(now_s);
        let empty = Trajectory { joint_names: self.config().joint_names.to_vec(), points: Vec::new() };
        let _ = self.joint_path_command(now_s, &empty);
        stopped
    }
    fn path_refusal(&self, serial: u64) -> Option<String> {
        Driver::path_refusal(self, serial).map(|r| r.to_string())
    }
}

/// The goal being executed.
#[derive(Clone, Debug)]
struct Running {
    goal_id: GoalId,
    /// The last point's positions, controller order (rad).
    target_q: JointVector,
    /// The trajectory as sent (controller order), for the path tolerance.
    trajectory: Trajectory,
    bounds: Bounds,
    accepted_s: f64,
    /// When in_motion first went TRUE after acceptance (s): time zero of the path check.
    started_s: Option<f64>,
    /// The last point's time_from_start (s).
    duration_s: f64,
    /// in_motion was TRUE at least once since acceptance.
    moved: bool,
    /// The driver's serial of this goal's path.
    path: Option<u64>,
}

#[derive(Clone, Debug)]
struct Tracked {
    status: GoalStatus,
    /// When a terminal goal leaves the status list (s).
    drop_at_s: Option<f64>,
}

/// What one call changed: results to publish, and whether the status list changed (publish it now).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Step {
    pub results: Vec<GoalResult>,
    pub status_changed: bool,
    /// Lines to log: fields of an accepted goal that are not honoured (velocity / acceleration
    /// tolerances).
    pub notes: Vec<String>,
}

/// The action server's state: the status list, the running goal, the latest feedback.
pub struct TrajectoryAction {
    config: ActionConfig,
    goals: Vec<Tracked>,
    running: Option<Running>,
    /// Latest feedback position (controller order, rad) and its receive time (s).
    feedback: Option<(JointVector, f64)>,
    in_motion: InMotion,
    /// The latest stamp of a cancel request (ns): goals stamped at or before it are recalled.
    last_cancel_ns: i64,
}

impl TrajectoryAction {
    pub fn new(config: ActionConfig) -> Result<TrajectoryAction, NotPositive> {
        config.validate()?;
        Ok(TrajectoryAction {
            config,
            goals: Vec::new(),
            running: None,
            feedback: None,
            in_motion: InMotion::Unknown,
            last_cancel_ns: 0,
        })
    }

    pub fn config(&self) -> &ActionConfig {
        &self.config
    }

    /// Latest joint feedback (controller order) and the time it was received (s).
    pub fn on_feedback(&mut self, q: JointVector, received_s: f64) {
        self.feedback = Some((q, received_s));
    }

    /// Latest `robot_status.in_motion`.
    pub fn on_in_motion(&mut self, in_motion: InMotion) {
        self.in_motion = in_motion;
        if in_motion == InMotion::True {
            if let Some(r) = self.running.as_mut() {
                r.moved = true;
                if r.started_s.is_none() {
                    r.started_s = Some(self.feedback.map_or(r.accepted_s, |(_, t)| t.max(r.accepted_s)));
                }
            }
        }
    }

    /// The running goal's status (for feedback messages).
    pub fn running(&self) -> Option<GoalStatus> {
        let r = self.running.as_ref()?;
        self.goals.iter().find(|g| g.status.goal_id == r.goal_id).map(|g| g.status.clone())
    }

    /// Every tracked goal, oldest first (the `status` topic's list).
    pub fn status_list(&self) -> Vec<GoalStatus> {
        self.goals.iter().map(|g| g.status.clone()).collect()
    }

    /// A new goal (`goal` topic) with its trajectory as received and no tolerances set.
    pub fn on_goal(&mut self, now_s: f64, goal_id: GoalId, traj: &Trajectory, exec: &dyn MotionExecutor) -> Step {
        self.on_goal_with(now_s, goal_id, traj, &GoalTolerances::default(), exec)
    }

    /// A new goal (`goal` topic): its trajectory and tolerances as received.
    pub fn on_goal_with(
        &mut self,
        now_s: f64,
        goal_id: GoalId,
        traj: &Trajectory,
        tolerances: &GoalTolerances,
        exec: &dyn MotionExecutor,
    ) -> Step {
        let mut step = Step::default();
        if self.goals.iter().any(|g| g.status.goal_id.id == goal_id.id) {
            return step; // actionlib: "Goal already received, ignoring"
        }
        step.status_changed = true;
        if goal_id.stamp_ns != 0 && goal_id.stamp_ns <= self.last_cancel_ns {
            let text = "This goal handle was canceled by the action server because its timestamp is before the timestamp of the last cancel request";
            self.track(now_s, &goal_id, GoalState::Recalled, text, error_code::SUCCESSFUL, &mut step);
            return step;
        }
        let (ordered, bounds) = match self.check_goal(traj).and_then(|t| Ok((t, self.bounds(tolerances)?))) {
            Ok(x) => x,
            Err((code, text)) => {
                self.track(now_s, &goal_id, GoalState::Rejected, &text, code, &mut step);
                return step;
            }
        };
        if let Some(old) = self.running.take() {
            let stop = exec.stop(now_s);
            let text = format!("preempted by goal {}: {}", goal_id.id, stop.message());
            self.finish(now_s, &old.goal_id, GoalState::Preempted, &text, error_code::SUCCESSFUL, &mut step);
        }
        self.goals.push(Tracked {
            status: GoalStatus { goal_id: goal_id.clone(), state: GoalState::Pending, text: String::new() },
            drop_at_s: None,
        });
        let (outcome, path) = exec.start_path(now_s, &ordered);
        if outcome.is_accepted() {
            self.set_state(&goal_id, GoalState::Active);
            step.notes = unhonoured(tolerances);
        }
        let target = ordered.points.last().and_then(|p| finite_vector(&p.positions));
        match (&outcome, target) {
            (Outcome::Accepted(m), Some(target_q)) => {
                self.set_text(&goal_id, m);
                let duration_s = ordered.points.last().map(|p| p.time_from_start_s).unwrap_or(0.0);
                self.running = Some(Running {
                    goal_id,
                    target_q,
                    trajectory: ordered.clone(),
                    bounds,
                    accepted_s: now_s,
                    started_s: None,
                    duration_s: if duration_s.is_finite() { duration_s.max(0.0) } else { 0.0 },
                    moved: false,
                    path,
                });
            }
            (Outcome::Accepted(_), None) => {
                // The driver validates every point; a target it let through is still checked.
                let stop = exec.stop(now_s);
                let text = format!("the last point has no {DOF} positions; {}", stop.message());
                self.finish(now_s, &goal_id, GoalState::Aborted, &text, error_code::INVALID_GOAL, &mut step);
            }
            (Outcome::Rejected(m), _) => {
                self.finish(now_s, &goal_id, GoalState::Rejected, m, error_code::INVALID_GOAL, &mut step);
            }
            (Outcome::Stopped(m), _) => {
                self.finish(now_s, &goal_id, GoalState::Aborted, m, error_code::INVALID_GOAL, &mut step);
            }
        }
        step
    }

    /// A cancel request (`cancel` topic), actionlib's GoalID rules.
    pub fn on_cancel(&mut self, now_s: f64, cancel: &GoalId, exec: &dyn MotionExecutor) -> Step {
        let mut step = Step::default();
        if cancel.stamp_ns > self.last_cancel_ns {
            self.last_cancel_ns = cancel.stamp_ns;
        }
        let Some(running) = self.running.as_ref() else {
            return step; // every other tracked goal is already finished
        };
        let g = &running.goal_id;
        let all = cancel.id.is_empty() && cancel.stamp_ns == 0;
        let by_id = !cancel.id.is_empty() && cancel.id == g.id;
        let by_stamp = cancel.stamp_ns != 0 && g.stamp_ns <= cancel.stamp_ns;
        if all || by_id || by_stamp {
            let id = g.clone();
            self.running = None;
            let stop = exec.stop(now_s);
            let text = format!("canceled: {}", stop.message());
            self.finish(now_s, &id, GoalState::Preempted, &text, error_code::SUCCESSFUL, &mut step);
            step.status_changed = true;
        }
        step
    }

    /// The periodic check: refusal, watchdog, success; finished goals leave the list after
    /// `status_keep_s`. Call at least every 0.1 s and after new feedback.
    pub fn update(&mut self, now_s: f64, exec: &dyn MotionExecutor) -> Step {
        let mut step = Step::default();
        let before = self.goals.len();
        self.goals.retain(|g| g.drop_at_s.map_or(true, |t| now_s < t));
        step.status_changed = self.goals.len() != before;
        let Some(r) = self.running.clone() else {
            return step;
        };
        let end = if let Some(text) = r.path.and_then(|serial| exec.path_refusal(serial)) {
            let stop = exec.stop(now_s);
            Some((GoalState::Aborted, format!("{text}; {}", stop.message()), error_code::INVALID_GOAL))
        } else {
            match self.feedback {
                Some((_, t)) if now_s - t > self.config.feedback_timeout_s => {
                    let stop = exec.stop(now_s);
                    let text = format!(
                        "no joint feedback for {:.2} s (watchdog {} s); {}",
                        now_s - t,
                        self.config.feedback_timeout_s,
                        stop.message()
                    );
                    Some((GoalState::Aborted, text, error_code::PATH_TOLERANCE_VIOLATED))
                }
                Some((q, _)) if self.reached(&r, &q, now_s) => {
                    let text = format!(
                        "within the goal tolerance of the last point and stopped (in_motion {:?})",
                        self.in_motion
                    );
                    Some((GoalState::Succeeded, text, error_code::SUCCESSFUL))
                }
                Some((q, t)) => self.violation(&r, &q, t, now_s).map(|text| {
                    let stop = exec.stop(now_s);
                    (GoalState::Aborted, format!("{}; {}", text.1, stop.message()), text.0)
                }),
                None => None,
            }
        };
        if let Some((state, text, code)) = end {
            self.running = None;
            self.finish(now_s, &r.goal_id, state, &text, code, &mut step);
            step.status_changed = true;
        }
        step
    }

    /// A goal that never runs: tracked in its terminal state and its result published.
    fn track(&mut self, now_s: f64, goal_id: &GoalId, state: GoalState, text: &str, code: i32, step: &mut Step) {
        self.goals.push(Tracked {
            status: GoalStatus { goal_id: goal_id.clone(), state: GoalState::Pending, text: String::new() },
            drop_at_s: None,
        });
        self.finish(now_s, goal_id, state, text, code, step);
    }

    /// Moves a tracked goal to a terminal state and queues its result.
    fn finish(&mut self, now_s: f64, goal_id: &GoalId, state: GoalState, text: &str, code: i32, step: &mut Step) {
        let keep_s = self.config.status_keep_s;
        if let Some(g) = self.goals.iter_mut().find(|g| &g.status.goal_id == goal_id) {
            g.status.state = state;
            g.status.text = text.to_string();
            g.drop_at_s = Some(now_s + keep_s);
            step.results.push(GoalResult {
                status: g.status.clone(),
                error_code: code,
                error_string: text.to_string(),
            });
        }
    }

    fn set_state(&mut self, goal_id: &GoalId, state: GoalState) {
        if let Some(g) = self.goals.iter_mut().find(|g| &g.status.goal_id == goal_id) {
            g.status.state = state;
        }
    }

    fn set_text(&mut self, goal_id: &GoalId, text: &str) {
        if let Some(g) = self.goals.iter_mut().find(|g| &g.status.goal_id == goal_id) {
            g.status.text = text.to_string();
        }
    }
}

#[cfg(test)]
#[path = "trajectory_action_tests.rs"]
mod tests;
