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

use crate::kinematics::{JointVector, DOF};

use super::motoman::{Driver, Outcome};
use super::trajectory::{joint_order, reorder, JointNamesError, Trajectory, TrajectoryPoint};
use super::NotPositive;

/// `actionlib_msgs/GoalStatus` states (values as the message defines them).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GoalState {
    Pending = 0,
    Active = 1,
    Preempted = 2,
    Succeeded = 3,
    Aborted = 4,
    Rejected = 5,
    Preempting = 6,
    Recalling = 7,
    Recalled = 8,
}

impl GoalState {
    /// The `uint8 status` value on the wire.
    pub fn code(self) -> u8 {
        self as u8
    }
    /// PREEMPTED, SUCCEEDED, ABORTED, REJECTED, RECALLED: nothing more will happen to the goal.
    pub fn is_terminal(self) -> bool {
        matches!(
            self,
            GoalState::Preempted
                | GoalState::Succeeded
                | GoalState::Aborted
                | GoalState::Rejected
                | GoalState::Recalled
        )
    }
}

/// `control_msgs/FollowJointTrajectoryResult` error codes (control_msgs 1.5).
pub mod error_code {
    pub const SUCCESSFUL: i32 = 0;
    pub const INVALID_GOAL: i32 = -1;
    pub const INVALID_JOINTS: i32 = -2;
    pub const OLD_HEADER_TIMESTAMP: i32 = -3;
    pub const PATH_TOLERANCE_VIOLATED: i32 = -4;
    pub const GOAL_TOLERANCE_VIOLATED: i32 = -5;
}

/// `actionlib_msgs/GoalID`: the client's id and its stamp (ns since the epoch; 0 = none).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GoalId {
    pub id: String,
    pub stamp_ns: i64,
}

/// `actionlib_msgs/GoalStatus`: one goal in the status list.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalStatus {
    pub goal_id: GoalId,
    pub state: GoalState,
    pub text: String,
}

/// A goal that reached a terminal state: publish it on `result`.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalResult {
    pub status: GoalStatus,
    /// One of [`error_code`].
    pub error_code: i32,
    pub error_string: String,
}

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

/// `control_msgs/JointTolerance` (one joint's bound): position (rad), velocity (rad/s),
/// acceleration (rad/s²); > 0 a bound, 0 the server's default, < 0 none.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointTolerance {
    pub name: String,
    pub position: f64,
    pub velocity: f64,
    pub acceleration: f64,
}

/// The tolerances of a `FollowJointTrajectoryGoal`, as received.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GoalTolerances {
    pub path: Vec<JointTolerance>,
    pub goal: Vec<JointTolerance>,
    /// `goal_time_tolerance` (s): > 0 a deadline after the last point's time, 0 none.
    pub goal_time_s: f64,
}

/// A goal's tolerances resolved per controller joint (rad; infinity: not checked).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Bounds {
    path_rad: JointVector,
    goal_rad: JointVector,
    /// Deadline after the last point's time_from_start (s), if any.
    goal_time_s: Option<f64>,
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

    /// §4.7's success rule for the running goal at feedback `q`, with the goal's tolerance.
    fn reached(&self, r: &Running, q: &JointVector, now_s: f64) -> bool {
        let checking = r.moved || now_s - r.accepted_s >= 0.5 * r.duration_s;
        checking && within_each(q, &r.target_q, &r.bounds.goal_rad) && self.in_motion != InMotion::True
    }

    /// A path or goal-time tolerance the running goal breaks at feedback `q` (received at
    /// `q_s`): (error code, text naming the joint, the error and the bound).
    fn violation(&self, r: &Running, q: &JointVector, q_s: f64, now_s: f64) -> Option<(i32, String)> {
        if let Some(t0) = r.started_s {
            if r.bounds.path_rad.iter().any(|b| b.is_finite()) {
                let t = (q_s - t0).max(0.0);
                if let Some(want) = desired_at(&r.trajectory, t) {
                    if let Some(j) = (0..DOF).find(|&j| (q[j] - want[j]).abs() > r.bounds.path_rad[j]) {
                        let text = format!(
                            "path tolerance violated: {} is {:.4} rad from the trajectory at {:.2} s after motion started (path_tolerance {} rad)",
                            self.config.joint_names[j],
                            (q[j] - want[j]).abs(),
                            t,
                            r.bounds.path_rad[j]
                        );
                        return Some((error_code::PATH_TOLERANCE_VIOLATED, text));
                    }
                }
            }
        }
        let limit = r.bounds.goal_time_s?;
        let late = now_s - r.accepted_s - r.duration_s;
        if late <= limit {
            return None;
        }
        let worst = (0..DOF)
            .filter(|&j| (q[j] - r.target_q[j]).abs() > r.bounds.goal_rad[j])
            .map(|j| {
                format!(
                    "{} {:.4} rad (goal_tolerance {})",
                    self.config.joint_names[j],
                    (q[j] - r.target_q[j]).abs(),
                    r.bounds.goal_rad[j]
                )
            })
            .collect::<Vec<_>>();
        let what = if worst.is_empty() { format!("still in motion ({:?})", self.in_motion) } else { worst.join(", ") };
        let text = format!(
            "goal tolerance violated: not at the last point {:.2} s after its time_from_start {:.2} s (goal_time_tolerance {} s, counted from acceptance): {}",
            late, r.duration_s, limit, what
        );
        Some((error_code::GOAL_TOLERANCE_VIOLATED, text))
    }

    /// The goal's tolerances per controller joint, joint_trajectory_controller's rules; Err
    /// (INVALID_JOINTS / INVALID_GOAL, text) for a name that is no controller joint or a NaN.
    fn bounds(&self, t: &GoalTolerances) -> Result<Bounds, (i32, String)> {
        if !(t.goal_time_s.is_finite() && t.goal_time_s >= 0.0) {
            return Err((
                error_code::INVALID_GOAL,
                format!("goal_time_tolerance {} s: expected a time >= 0", t.goal_time_s),
            ));
        }
        let resolve = |list: &[JointTolerance], field: &str, default: f64| -> Result<JointVector, (i32, String)> {
            let mut out = JointVector::repeat(default);
            for tol in list {
                let Some(j) = self.config.joint_names.iter().position(|n| n == &tol.name) else {
                    return Err((
                        error_code::INVALID_JOINTS,
                        format!("{field}: joint `{}` is not one of {}", tol.name, self.config.joint_names.join(", ")),
                    ));
                };
                for (what, v) in
                    [("position", tol.position), ("velocity", tol.velocity), ("acceleration", tol.acceleration)]
                {
                    if !v.is_finite() {
                        return Err((
                            error_code::INVALID_GOAL,
                            format!("{field} of {}: {what} = {v}: expected a number", tol.name),
                        ));
                    }
                }
                out[j] = match tol.position {
                    p if p > 0.0 => p,
                    p if p < 0.0 => f64::INFINITY,
                    _ => default,
                };
            }
            Ok(out)
        };
        Ok(Bounds {
            path_rad: resolve(&t.path, "path_tolerance", f64::INFINITY)?,
            goal_rad: resolve(&t.goal, "goal_tolerance", self.config.goal_threshold_rad)?,
            goal_time_s: (t.goal_time_s > 0.0).then_some(t.goal_time_s),
        })
    }

    /// The action server's own checks before a goal is accepted: the trajectory in controller
    /// joint order, or Err(error code, text).
    fn check_goal(&self, traj: &Trajectory) -> Result<Trajectory, (i32, String)> {
        if self.feedback.is_none() {
            return Err((error_code::INVALID_GOAL, "Waiting for (initialization) feedback".into()));
        }
        if traj.points.is_empty() {
            return Err((error_code::INVALID_GOAL, "Empty trajectory".into()));
        }
        controller_order(traj, &self.config.joint_names)
            .map_err(|e| (error_code::INVALID_JOINTS, format!("Joint names do not match: {e}")))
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

/// Every joint of `q` within `threshold_rad` of `target`.
pub fn within(q: &JointVector, target: &JointVector, threshold_rad: f64) -> bool {
    (q - target).amax() <= threshold_rad
}

/// Every joint of `q` within its own bound of `target` (rad; infinity: any).
fn within_each(q: &JointVector, target: &JointVector, bounds_rad: &JointVector) -> bool {
    (0..DOF).all(|j| (q[j] - target[j]).abs() <= bounds_rad[j])
}

/// The lines to log for the tolerances of an accepted goal that are not checked.
pub fn unhonoured(t: &GoalTolerances) -> Vec<String> {
    let mut notes = Vec::new();
    for (field, list) in [("path_tolerance", &t.path), ("goal_tolerance", &t.goal)] {
        for tol in list {
            for (what, v) in [("velocity", tol.velocity), ("acceleration", tol.acceleration)] {
                if v != 0.0 {
                    notes.push(format!(
                        "{field} of {}: {what} {v} is not checked (only position tolerances are)",
                        tol.name
                    ));
                }
            }
        }
    }
    notes
}

/// The trajectory's position `t_s` after its start (controller order): linear between points,
/// cubic Hermite where both ends give `DOF` velocities; the first point before it starts, the
/// last after it ends. None when a point has no `DOF` finite positions.
pub fn desired_at(traj: &Trajectory, t_s: f64) -> Option<JointVector> {
    let first = traj.points.first()?;
    if t_s <= first.time_from_start_s {
        return finite_vector(&first.positions);
    }
    for w in traj.points.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if t_s > b.time_from_start_s {
            continue;
        }
        let (qa, qb) = (finite_vector(&a.positions)?, finite_vector(&b.positions)?);
        let h = b.time_from_start_s - a.time_from_start_s;
        if h <= 0.0 {
            return Some(qb);
        }
        let s = (t_s - a.time_from_start_s) / h;
        return Some(match (finite_vector(&a.velocities), finite_vector(&b.velocities)) {
            (Some(va), Some(vb)) => {
                let (s2, s3) = (s * s, s * s * s);
                qa * (2.0 * s3 - 3.0 * s2 + 1.0)
                    + va * ((s3 - 2.0 * s2 + s) * h)
                    + qb * (-2.0 * s3 + 3.0 * s2)
                    + vb * ((s3 - s2) * h)
            }
            _ => qa + (qb - qa) * s,
        });
    }
    finite_vector(&traj.points.last()?.positions)
}

/// `traj` with its joints in controller order: names replaced, and every positions / velocities
/// vector of `DOF` values reordered (other lengths are left for the driver's validation to refuse).
pub fn controller_order(traj: &Trajectory, controller: &[String; DOF]) -> Result<Trajectory, JointNamesError> {
    let order = joint_order(&traj.joint_names, controller)?;
    let pick = |v: &Vec<f64>| reorder(v, &order).map(|x| x.as_slice().to_vec()).unwrap_or_else(|| v.clone());
    Ok(Trajectory {
        joint_names: controller.to_vec(),
        points: traj
            .points
            .iter()
            .map(|p| TrajectoryPoint {
                positions: pick(&p.positions),
                velocities: pick(&p.velocities),
                time_from_start_s: p.time_from_start_s,
            })
            .collect(),
    })
}

/// `DOF` finite values as a vector, else None.
fn finite_vector(v: &[f64]) -> Option<JointVector> {
    (v.len() == DOF && v.iter().all(|x| x.is_finite())).then(|| JointVector::from_row_slice(v))
}

#[cfg(test)]
mod tests {
    use std::cell::RefCell;
    use std::sync::{Arc, Mutex};

    use super::*;
    use crate::kinematics::Chain;
    use crate::motoros::driver::link::MotionLink;
    use crate::motoros::driver::motoman::DriverConfig;
    use crate::motoros::emulator::firmware::{Firmware, FirmwareConfig};
    use crate::motoros::emulator::sim_link::{Clock, SimMotionLink};
    use crate::robot::{paper_start_q, MOTOMINI_JOINT_NAMES};

    /// A driver stand-in: records every call, answers as told.
    #[derive(Default)]
    struct Fake {
        calls: RefCell<Vec<String>>,
        sent: RefCell<Vec<Trajectory>>,
        answer: RefCell<Option<Outcome>>,
        refused: RefCell<Option<(u64, String)>>,
        serial: RefCell<u64>,
    }

    impl MotionExecutor for Fake {
        fn start_path(&self, _now_s: f64, t: &Trajectory) -> (Outcome, Option<u64>) {
            self.calls.borrow_mut().push("path".into());
            self.sent.borrow_mut().push(t.clone());
            let outcome = self.answer.borrow().clone().unwrap_or(Outcome::Accepted("trajectory started".into()));
            let serial = outcome.is_accepted().then(|| {
                *self.serial.borrow_mut() += 1;
                *self.serial.borrow()
            });
            (outcome, serial)
        }
        fn stop(&self, _now_s: f64) -> Outcome {
            self.calls.borrow_mut().push("stop".into());
            Outcome::Accepted("motion stopped (STOP_MOTION)".into())
        }
        fn path_refusal(&self, serial: u64) -> Option<String> {
            self.refused.borrow().as_ref().filter(|(n, _)| *n == serial).map(|(_, t)| t.clone())
        }
    }

    impl Fake {
        fn calls(&self) -> Vec<String> {
            self.calls.borrow().clone()
        }
    }

    fn names() -> [String; DOF] {
        MOTOMINI_JOINT_NAMES.map(String::from)
    }

    fn id(name: &str, stamp_ns: i64) -> GoalId {
        GoalId { id: name.into(), stamp_ns }
    }

    fn q0() -> JointVector {
        JointVector::new(0.1, 0.2, -0.1, 0.0, 0.3, 0.0)
    }

    fn target() -> JointVector {
        let mut q = q0();
        q[0] += 0.2;
        q
    }

    fn point(q: &JointVector, t: f64) -> TrajectoryPoint {
        TrajectoryPoint { positions: q.as_slice().to_vec(), velocities: vec![0.0; DOF], time_from_start_s: t }
    }

    /// From q0 to q0 + 0.2 rad on joint 1 in 2 s.
    fn two_points() -> Trajectory {
        Trajectory { joint_names: names().to_vec(), points: vec![point(&q0(), 0.0), point(&target(), 2.0)] }
    }

    /// An action server with feedback at q0 received at t = 0.
    fn server() -> TrajectoryAction {
        let mut a = TrajectoryAction::new(ActionConfig::new(names())).unwrap();
        a.on_feedback(q0(), 0.0);
        a.on_in_motion(InMotion::False);
        a
    }

    fn state_of(a: &TrajectoryAction, name: &str) -> Option<GoalState> {
        a.status_list().into_iter().find(|s| s.goal_id.id == name).map(|s| s.state)
    }

    #[test]
    fn goals_are_rejected_until_feedback_arrives() {
        let mut a = TrajectoryAction::new(ActionConfig::new(names())).unwrap();
        let fake = Fake::default();
        let step = a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
        assert_eq!(step.results.len(), 1);
        let r = &step.results[0];
        assert_eq!((r.status.state, r.error_code), (GoalState::Rejected, error_code::INVALID_GOAL));
        assert_eq!(r.error_string, "Waiting for (initialization) feedback");
        assert_eq!(r.status.text, r.error_string);
        assert!(fake.calls().is_empty(), "nothing goes to the driver");
        assert!(step.status_changed);
    }

    #[test]
    fn wrong_joint_names_are_rejected_with_invalid_joints_and_leave_the_running_goal_alone() {
        let mut a = server();
        let fake = Fake::default();
        a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
        let mut bad = two_points();
        bad.joint_names[2] = "elbow".into();
        let step = a.on_goal(0.1, id("g2", 2), &bad, &fake);
        let r = &step.results[0];
        assert_eq!((r.status.state, r.error_code), (GoalState::Rejected, error_code::INVALID_JOINTS));
        assert!(r.error_string.starts_with("Joint names do not match"), "{}", r.error_string);
        assert!(r.error_string.contains("joint_3_u"), "{}", r.error_string);
        assert_eq!(state_of(&a, "g1"), Some(GoalState::Active));
        assert_eq!(fake.calls(), ["path"]);
    }

    #[test]
    fn an_empty_trajectory_is_rejected() {
        let mut a = server();
        let empty = Trajectory { joint_names: names().to_vec(), points: vec![] };
        let step = a.on_goal(0.0, id("g1", 1), &empty, &Fake::default());
        assert_eq!(step.results[0].status.state, GoalState::Rejected);
        assert_eq!(step.results[0].error_string, "Empty trajectory");
    }

    #[test]
    fn joints_in_any_order_are_reordered_to_the_controller_order() {
        let mut a = server();
        let fake = Fake::default();
        let mut t = two_points();
        t.joint_names.reverse();
        for p in &mut t.points {
            p.positions.reverse();
            p.velocities = vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.5]; // joint_1_s last
        }
        let step = a.on_goal(0.0, id("g1", 1), &t, &fake);
        assert!(step.results.is_empty());
        let sent = fake.sent.borrow()[0].clone();
        assert_eq!(sent.joint_names, names().to_vec());
        assert_eq!(sent.points[1].positions, target().as_slice().to_vec());
        assert_eq!(sent.points[1].velocities[0], 0.5);
        // The target is the reordered last point: at it, stopped, after half the duration: success.
        a.on_feedback(target(), 1.0);
        assert_eq!(a.update(1.0, &fake).results[0].status.state, GoalState::Succeeded);
    }

    #[test]
    fn success_needs_the_target_within_the_threshold_and_in_motion_false() {
        let mut a = server();
        let fake = Fake::default();
        a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
        assert_eq!(state_of(&a, "g1"), Some(GoalState::Active));
        a.on_in_motion(InMotion::True);
        let mut near = target();
        near[0] -= 0.011;
        a.on_feedback(near, 0.5);
        assert!(a.update(0.5, &fake).results.is_empty(), "0.011 rad away");
        near[0] += 0.002;
        a.on_feedback(near, 0.6);
        assert!(a.update(0.6, &fake).results.is_empty(), "within 0.01 rad but still in motion");
        a.on_in_motion(InMotion::False);
        let step = a.update(0.6, &fake);
        let r = &step.results[0];
        assert_eq!((r.status.state, r.error_code), (GoalState::Succeeded, error_code::SUCCESSFUL));
        assert!(step.status_changed);
        assert_eq!(fake.calls(), ["path"], "no stop on success");
        assert!(a.running().is_none());
    }

    #[test]
    fn in_motion_unknown_counts_as_stopped_as_upstream() {
        let mut a = server();
        let fake = Fake::default();
        a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
        a.on_in_motion(InMotion::True);
        a.on_in_motion(InMotion::Unknown);
        a.on_feedback(target(), 0.5);
        assert_eq!(a.update(0.5, &fake).results[0].status.state, GoalState::Succeeded);
    }

    #[test]
    fn without_in_motion_true_checking_starts_at_half_the_duration() {
        let mut a = server();
        let fake = Fake::default();
        a.on_goal(10.0, id("g1", 1), &two_points(), &fake);
        a.on_feedback(target(), 10.9);
        assert!(a.update(10.9, &fake).results.is_empty(), "0.9 s of a 2 s trajectory");
        a.on_feedback(target(), 11.0);
        assert_eq!(a.update(11.0, &fake).results[0].status.state, GoalState::Succeeded);
    }

    #[test]
    fn in_motion_true_before_the_goal_does_not_start_the_check() {
        let mut a = server();
        let fake = Fake::default();
        a.on_in_motion(InMotion::True);
        a.on_in_motion(InMotion::False);
        a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
        a.on_feedback(target(), 0.2);
        assert!(a.update(0.2, &fake).results.is_empty());
    }

    #[test]
    fn feedback_missing_for_a_second_aborts_and_stops() {
        let mut a = server();
        let fake = Fake::default();
        a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
        a.on_feedback(q0(), 0.5);
        assert!(a.update(1.5, &fake).results.is_empty(), "exactly 1.0 s old");
        let step = a.update(1.51, &fake);
        let r = &step.results[0];
        assert_eq!(r.status.state, GoalState::Aborted);
        assert!(r.error_string.starts_with("no joint feedback for 1.01 s (watchdog 1 s)"), "{}", r.error_string);
        assert_eq!(fake.calls(), ["path", "stop"]);
        assert!(a.update(3.0, &fake).results.is_empty(), "aborted once");
    }

    #[test]
    fn a_new_goal_preempts_the_running_one_after_stopping_it() {
        let mut a = server();
        let fake = Fake::default();
        a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
        let step = a.on_goal(0.3, id("g2", 2), &two_points(), &fake);
        assert_eq!(step.results.len(), 1);
        assert_eq!(step.results[0].status.goal_id.id, "g1");
        assert_eq!(step.results[0].status.state, GoalState::Preempted);
        assert!(step.results[0].error_string.contains("preempted by goal g2"));
        assert_eq!(fake.calls(), ["path", "stop", "path"], "stopped before the new path is sent");
        assert_eq!(a.running().unwrap().goal_id.id, "g2");
        assert_eq!(state_of(&a, "g1"), Some(GoalState::Preempted));
    }

    #[test]
    fn a_goal_the_driver_refuses_is_rejected_with_its_message() {
        let mut a = server();
        let fake = Fake::default();
        let text = "Validation failed: Trajectory doesn't start at current position.";
        *fake.answer.borrow_mut() = Some(Outcome::Rejected(text.into()));
        let step = a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
        let r = &step.results[0];
        assert_eq!((r.status.state, r.error_code), (GoalState::Rejected, error_code::INVALID_GOAL));
        assert_eq!((r.status.text.as_str(), r.error_string.as_str()), (text, text));
        assert!(a.running().is_none());
        *fake.answer.borrow_mut() =
            Some(Outcome::Stopped("Trajectory splicing not yet implemented, stopping current motion.".into()));
        let step = a.on_goal(0.1, id("g2", 2), &two_points(), &fake);
        assert_eq!(step.results[0].status.state, GoalState::Aborted);
        assert!(step.results[0].error_string.starts_with("Trajectory splicing"));
    }

    fn tol(name: &str, position: f64) -> JointTolerance {
        JointTolerance { name: name.into(), position, ..Default::default() }
    }

    #[test]
    fn a_goal_tolerance_per_joint_replaces_the_threshold_and_minus_one_frees_a_joint() {
        let mut a = server();
        let fake = Fake::default();
        let n = names();
        let t = GoalTolerances { goal: vec![tol(&n[0], 0.05), tol(&n[1], -1.0)], ..Default::default() };
        assert!(a.on_goal_with(0.0, id("g1", 1), &two_points(), &t, &fake).results.is_empty());
        let mut q = target();
        q[0] -= 0.04; // inside joint 1's 0.05 rad, outside the default 0.01
        q[1] += 3.0; // joint 2 is free
        q[2] += 0.011; // joint 3 keeps the default 0.01 rad
        a.on_feedback(q, 1.5);
        assert!(a.update(1.5, &fake).results.is_empty(), "joint 3 is 0.011 rad away");
        q[2] -= 0.002;
        a.on_feedback(q, 1.6);
        let r = a.update(1.6, &fake).results.pop().expect("a result");
        assert_eq!((r.status.state, r.error_code), (GoalState::Succeeded, error_code::SUCCESSFUL));
    }

    #[test]
    fn goal_time_tolerance_aborts_with_goal_tolerance_violated_after_the_deadline() {
        let mut a = server();
        let fake = Fake::default();
        let t = GoalTolerances { goal_time_s: 0.5, ..Default::default() };
        a.on_goal_with(10.0, id("g1", 1), &two_points(), &t, &fake);
        a.on_in_motion(InMotion::True);
        let mut q = target();
        q[0] -= 0.1;
        a.on_feedback(q, 12.5);
        assert!(a.update(12.5, &fake).results.is_empty(), "2.0 s + 0.5 s: not yet late");
        a.on_feedback(q, 12.52);
        let r = a.update(12.52, &fake).results.pop().expect("a result");
        assert_eq!((r.status.state, r.error_code), (GoalState::Aborted, error_code::GOAL_TOLERANCE_VIOLATED));
        assert!(r.error_string.contains("joint_1_s 0.1000 rad"), "{}", r.error_string);
        assert!(r.error_string.contains("goal_time_tolerance 0.5 s"), "{}", r.error_string);
        assert_eq!(fake.calls(), ["path", "stop"]);
        // Without goal_time_tolerance there is no deadline (industrial_robot_client).
        let mut a = server();
        a.on_goal(10.0, id("g2", 2), &two_points(), &fake);
        a.on_feedback(q, 30.0);
        assert!(a.update(30.0, &fake).results.is_empty());
    }

    #[test]
    fn path_tolerance_is_checked_from_the_motion_start_and_aborts_with_path_tolerance_violated() {
        let mut a = server();
        let fake = Fake::default();
        let n = names();
        let t = GoalTolerances { path: vec![tol(&n[0], 0.02)], ..Default::default() };
        a.on_goal_with(0.0, id("g1", 1), &two_points(), &t, &fake);
        // 0.7 s of start latency at q0: no path error (the check starts with the motion).
        a.on_feedback(q0(), 0.7);
        assert!(a.update(0.7, &fake).results.is_empty());
        a.on_in_motion(InMotion::True);
        // 1 s after the start the linear trajectory is half-way (q0 + 0.1 rad on joint 1).
        let mut q = q0();
        q[0] += 0.1 - 0.019;
        a.on_feedback(q, 1.7);
        assert!(a.update(1.7, &fake).results.is_empty(), "0.019 rad behind, within 0.02");
        q[0] -= 0.002;
        a.on_feedback(q, 1.7 + 1e-9);
        let r = a.update(1.71, &fake).results.pop().expect("a result");
        assert_eq!((r.status.state, r.error_code), (GoalState::Aborted, error_code::PATH_TOLERANCE_VIOLATED));
        assert!(r.error_string.starts_with("path tolerance violated: joint_1_s is 0.0210 rad"), "{}", r.error_string);
        assert_eq!(fake.calls(), ["path", "stop"]);
    }

    #[test]
    fn bad_tolerances_are_rejected_and_unchecked_fields_are_noted() {
        let mut a = server();
        let fake = Fake::default();
        let t = GoalTolerances { path: vec![tol("elbow", 0.1)], ..Default::default() };
        let r = a.on_goal_with(0.0, id("g1", 1), &two_points(), &t, &fake).results.pop().unwrap();
        assert_eq!((r.status.state, r.error_code), (GoalState::Rejected, error_code::INVALID_JOINTS));
        assert!(
            r.error_string.starts_with("path_tolerance: joint `elbow` is not one of joint_1_s"),
            "{}",
            r.error_string
        );
        let t = GoalTolerances { goal_time_s: -1.0, ..Default::default() };
        let r = a.on_goal_with(0.0, id("g2", 2), &two_points(), &t, &fake).results.pop().unwrap();
        assert_eq!((r.status.state, r.error_code), (GoalState::Rejected, error_code::INVALID_GOAL));
        let t = GoalTolerances { goal: vec![tol(&names()[0], f64::NAN)], ..Default::default() };
        let r = a.on_goal_with(0.0, id("g3", 3), &two_points(), &t, &fake).results.pop().unwrap();
        assert_eq!(r.status.state, GoalState::Rejected);
        assert!(fake.calls().is_empty(), "nothing sent for a rejected goal");
        let mut v = tol(&names()[2], 0.1);
        v.velocity = 0.5;
        let t = GoalTolerances { path: vec![v], ..Default::default() };
        let step = a.on_goal_with(0.0, id("g4", 4), &two_points(), &t, &fake);
        assert!(step.results.is_empty());
        assert_eq!(
            step.notes,
            ["path_tolerance of joint_3_u: velocity 0.5 is not checked (only position tolerances are)"]
        );
    }

    #[test]
    fn desired_positions_interpolate_linearly_or_cubically() {
        let mut t = two_points();
        let mid = desired_at(&t, 1.0).unwrap();
        assert!((mid[0] - (q0()[0] + 0.1)).abs() < 1e-12);
        assert_eq!(desired_at(&t, -1.0).unwrap(), q0());
        assert_eq!(desired_at(&t, 5.0).unwrap(), target());
        // Zero end velocities (given): the cubic is also half-way at the middle, slower near the ends.
        t.points[0].velocities = vec![0.0; DOF];
        t.points[1].velocities = vec![0.0; DOF];
        let quarter = desired_at(&t, 0.5).unwrap();
        assert!((quarter[0] - (q0()[0] + 0.2 * 0.15625)).abs() < 1e-12, "{}", quarter[0]);
    }

    #[test]
    fn a_point_refused_by_the_controller_aborts_the_goal_and_stops() {
        let mut a = server();
        let fake = Fake::default();
        a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
        *fake.refused.borrow_mut() = Some((99, "another path's refusal".into()));
        assert!(a.update(0.1, &fake).results.is_empty(), "not this goal's path");
        let text = "MotoROS refused joint_path_command point 0: INVALID (3) / 3011 DATA_START_POS";
        *fake.refused.borrow_mut() = Some((1, text.into()));
        let step = a.update(0.2, &fake);
        let r = &step.results[0];
        assert_eq!((r.status.state, r.error_code), (GoalState::Aborted, error_code::INVALID_GOAL));
        assert!(r.error_string.starts_with(text), "{}", r.error_string);
        assert_eq!(fake.calls(), ["path", "stop"]);
    }

    #[test]
    fn cancel_by_id_stops_and_preempts_only_that_goal() {
        let mut a = server();
        let fake = Fake::default();
        a.on_goal(0.0, id("g1", 100), &two_points(), &fake);
        assert!(a.on_cancel(0.1, &id("other", 0), &fake).results.is_empty());
        assert_eq!(fake.calls(), ["path"]);
        let step = a.on_cancel(0.2, &id("g1", 0), &fake);
        let r = &step.results[0];
        assert_eq!((r.status.goal_id.id.as_str(), r.status.state), ("g1", GoalState::Preempted));
        assert!(r.error_string.starts_with("canceled"));
        assert_eq!(fake.calls(), ["path", "stop"]);
        assert!(a.on_cancel(0.3, &id("g1", 0), &fake).results.is_empty(), "already finished");
    }

    #[test]
    fn cancel_all_and_cancel_by_stamp_follow_actionlib() {
        let fake = Fake::default();
        let mut a = server();
        a.on_goal(0.0, id("g1", 100), &two_points(), &fake);
        assert_eq!(a.on_cancel(0.1, &id("", 0), &fake).results[0].status.state, GoalState::Preempted);

        let mut a = server();
        a.on_goal(0.0, id("g1", 100), &two_points(), &fake);
        assert!(a.on_cancel(0.1, &id("", 99), &fake).results.is_empty(), "stamped after the cancel");
        assert_eq!(a.on_cancel(0.1, &id("", 100), &fake).results[0].status.state, GoalState::Preempted);
        // A goal stamped at or before the last cancel is recalled on arrival.
        let step = a.on_goal(0.2, id("late", 50), &two_points(), &fake);
        assert_eq!(step.results[0].status.state, GoalState::Recalled);
        assert!(a.running().is_none());
        let step = a.on_goal(0.2, id("new", 101), &two_points(), &fake);
        assert!(step.results.is_empty());
        assert_eq!(state_of(&a, "new"), Some(GoalState::Active));
    }

    #[test]
    fn a_repeated_goal_id_is_ignored() {
        let mut a = server();
        let fake = Fake::default();
        a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
        assert_eq!(a.on_goal(0.1, id("g1", 1), &two_points(), &fake), Step::default());
        assert_eq!(fake.calls(), ["path"]);
    }

    #[test]
    fn finished_goals_leave_the_status_list_after_five_seconds() {
        let mut a = server();
        let fake = Fake::default();
        a.on_goal(0.0, id("g1", 1), &two_points(), &fake);
        a.on_feedback(target(), 1.0);
        a.update(1.0, &fake);
        assert_eq!(state_of(&a, "g1"), Some(GoalState::Succeeded));
        a.on_feedback(target(), 5.9);
        assert!(!a.update(5.9, &fake).status_changed);
        assert_eq!(a.status_list().len(), 1);
        a.on_feedback(target(), 6.0);
        assert!(a.update(6.0, &fake).status_changed);
        assert!(a.status_list().is_empty());
    }

    #[test]
    fn bad_config_is_refused_and_states_have_actionlib_codes() {
        let mut c = ActionConfig::new(names());
        c.goal_threshold_rad = f64::NAN;
        let e = TrajectoryAction::new(c).err().unwrap();
        assert_eq!(e.field, "constraints/goal_threshold");
        assert_eq!(e.to_string(), "constraints/goal_threshold = NaN must be a positive number");
        let codes = [
            GoalState::Pending,
            GoalState::Active,
            GoalState::Preempted,
            GoalState::Succeeded,
            GoalState::Aborted,
            GoalState::Rejected,
            GoalState::Preempting,
            GoalState::Recalling,
            GoalState::Recalled,
        ];
        assert_eq!(codes.map(GoalState::code), [0, 1, 2, 3, 4, 5, 6, 7, 8]);
        assert_eq!(InMotion::from_tri_state(1), InMotion::True);
        assert_eq!(InMotion::from_tri_state(0), InMotion::False);
        assert_eq!(InMotion::from_tri_state(-1), InMotion::Unknown);
        assert_eq!(InMotion::from_tri_state(7), InMotion::Unknown);
    }

    /// The real driver on the emulated firmware, in simulated time.
    struct Rig {
        fw: Arc<Mutex<Firmware>>,
        clock: Clock,
        driver: Driver,
        action: TrajectoryAction,
        t_s: f64,
    }

    impl Rig {
        fn new() -> Rig {
            let chain = Chain::motomini().unwrap();
            let fw =
                Arc::new(Mutex::new(Firmware::new(FirmwareConfig::motomini(&chain), paper_start_q(), 0.0).unwrap()));
            let clock = Clock::manual(0.0);
            let connector = {
                let (fw, clock) = (fw.clone(), clock.clone());
                Box::new(move |_| Ok(Box::new(SimMotionLink::new(fw.clone(), clock.clone())) as Box<dyn MotionLink>))
            };
            let driver = Driver::new(DriverConfig::motomini(chain.limits().clone()), "firmware", connector).unwrap();
            let mut rig =
                Rig { fw, clock, driver, action: TrajectoryAction::new(ActionConfig::new(names())).unwrap(), t_s: 0.0 };
            assert!(rig.driver.enable(0.0).0);
            rig.step();
            rig
        }

        /// One 4 ms cycle: pump the driver, state to driver and action, action update.
        fn step(&mut self) -> Step {
            self.t_s += 0.004;
            self.clock.advance_to(self.t_s);
            while matches!(self.driver.pump(self.t_s), crate::motoros::driver::motoman::Pump::Sent) {}
            let state = self.fw.lock().unwrap().state(self.t_s);
            if let Some((fb, status)) = state {
                let q = JointVector::from_fn(|j, _| f64::from(fb.positions[j]));
                self.driver.on_feedback(self.t_s, q);
                self.action.on_feedback(q, self.t_s);
                self.action.on_in_motion(InMotion::from_tri_state(status.in_motion));
            }
            self.action.update(self.t_s, &self.driver)
        }

        fn q(&self) -> JointVector {
            self.driver.latest_feedback().unwrap().0
        }

        /// Steps until a result comes or `max_s` passes.
        fn run(&mut self, max_s: f64) -> Option<GoalResult> {
            let end = self.t_s + max_s;
            while self.t_s < end {
                if let Some(r) = self.step().results.pop() {
                    return Some(r);
                }
            }
            None
        }

        fn goal_from(&self, start: JointVector, dq0_rad: f64) -> Trajectory {
            let mut end = start;
            end[0] += dq0_rad;
            Trajectory { joint_names: names().to_vec(), points: vec![point(&start, 0.0), point(&end, 2.0)] }
        }
    }

    #[test]
    fn with_the_driver_a_goal_succeeds_at_its_end_point() {
        let mut rig = Rig::new();
        let start = rig.q();
        let goal = rig.goal_from(start, 0.2);
        let step = rig.action.on_goal(rig.t_s, id("g1", 1), &goal, &rig.driver);
        assert!(step.results.is_empty(), "{step:?}");
        let t0 = rig.t_s;
        let r = rig.run(5.0).expect("a result");
        assert_eq!(r.status.state, GoalState::Succeeded, "{r:?}");
        assert!(within(&rig.q(), &JointVector::from_row_slice(&goal.points[1].positions), 0.01));
        assert!(rig.t_s - t0 >= 2.0, "not before the trajectory's end ({} s)", rig.t_s - t0);
    }

    #[test]
    fn with_the_driver_a_goal_off_the_current_position_is_rejected_with_its_text() {
        let mut rig = Rig::new();
        let mut start = rig.q();
        start[1] += 0.01;
        let goal = rig.goal_from(start, 0.2);
        let step = rig.action.on_goal(rig.t_s, id("g1", 1), &goal, &rig.driver);
        let r = &step.results[0];
        assert_eq!((r.status.state, r.error_code), (GoalState::Rejected, error_code::INVALID_GOAL));
        assert_eq!(r.error_string, "Validation failed: Trajectory doesn't start at current position.");
    }

    #[test]
    fn with_the_driver_a_start_point_refused_by_motoros_aborts_the_goal() {
        // 5e-5 rad passes the driver's 1e-4 rad check, not MotoROS' 30 pulses (3011, §4.2).
        let mut rig = Rig::new();
        let mut start = rig.q();
        start[0] += 5e-5;
        let goal = rig.goal_from(start, 0.2);
        assert!(rig.action.on_goal(rig.t_s, id("g1", 1), &goal, &rig.driver).results.is_empty());
        let r = rig.run(1.0).expect("a result");
        assert_eq!((r.status.state, r.error_code), (GoalState::Aborted, error_code::INVALID_GOAL));
        assert!(r.error_string.contains("3011"), "{}", r.error_string);
        assert!(r.error_string.starts_with("MotoROS refused joint_path_command point 0"), "{}", r.error_string);
    }

    #[test]
    fn with_the_driver_a_cancel_stops_the_arm_short_of_the_target() {
        let mut rig = Rig::new();
        let start = rig.q();
        let goal = rig.goal_from(start, 0.2);
        rig.action.on_goal(rig.t_s, id("g1", 1), &goal, &rig.driver);
        assert!(rig.run(1.0).is_none());
        let step = rig.action.on_cancel(rig.t_s, &id("g1", 0), &rig.driver);
        assert_eq!(step.results[0].status.state, GoalState::Preempted);
        assert!(rig.run(0.5).is_none());
        let stopped = rig.q();
        assert!(rig.run(0.5).is_none());
        assert!((rig.q() - stopped).amax() < 1e-6, "the arm stands still after the cancel");
        assert!(rig.q()[0] - start[0] < 0.15, "short of the target: moved {}", rig.q()[0] - start[0]);
        assert!(!rig.driver.is_streaming());
    }
}
