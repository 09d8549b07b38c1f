//! The ROS side of the `control_msgs/FollowJointTrajectory` action server on the driver, for
//! MoveIt's simple controller manager (`action_ns: joint_trajectory_action`, as
//! industrial_robot_client names it). rosrust has no actionlib, so the action protocol runs over
//! its five plain topics in the node's namespace:
//! - subscribed: `joint_trajectory_action/goal` (FollowJointTrajectoryActionGoal),
//!   `joint_trajectory_action/cancel` (actionlib_msgs/GoalID);
//! - published: `joint_trajectory_action/status` (GoalStatusArray, 10 Hz and on every change),
//!   `joint_trajectory_action/feedback` (FollowJointTrajectoryActionFeedback, each new joint
//!   feedback while a goal runs), `joint_trajectory_action/result`
//!   (FollowJointTrajectoryActionResult).
//!
//! Every decision is `motomini_dik::motoros::driver::trajectory_action` (fact sheet §4.7); here are only
//! the message conversions, the 50 Hz check thread, and `~command_result` lines for what the
//! action sends to the driver. Parameter: `~constraints/goal_threshold` (rad, 0.01).
//!
//! Threads: the goal and cancel callbacks and the check thread share one
//! [`TrajectoryAction`] behind a mutex; the driver's state thread only stores `in_motion` in
//! [`ActionServer::on_robot_status`] (its own small lock), so a slow driver call made under the
//! action's lock never delays `joint_states`.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use motomini_dik::kinematics::DOF;
use motomini_dik::motoros::driver::motoman::{Driver, Outcome};
use motomini_dik::motoros::driver::trajectory::Trajectory;
use motomini_dik::motoros::driver::trajectory_action::{
    ActionConfig, GoalId, GoalResult, GoalStatus, GoalTolerances, InMotion, JointTolerance, MotionExecutor, Step,
    TrajectoryAction,
};
use rosrust_msg::actionlib_msgs::{GoalID, GoalStatus as GoalStatusMsg, GoalStatusArray};
use rosrust_msg::control_msgs::{
    FollowJointTrajectoryActionFeedback, FollowJointTrajectoryActionGoal, FollowJointTrajectoryActionResult,
    FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal, FollowJointTrajectoryResult,
    JointTolerance as JointToleranceMsg,
};
use rosrust_msg::std_msgs::Header;
use rosrust_msg::trajectory_msgs::JointTrajectoryPoint;

use super::{to_trajectory, Clock, Reporter};

const NS: &str = "joint_trajectory_action";
/// The check thread's period (s): success, watchdog and refusal are seen within it.
const CHECK_PERIOD_S: f64 = 0.02;
/// The status list is published at least this often (s): 10 Hz, as actionlib's default.
const STATUS_PERIOD_S: f64 = 0.1;

struct Publishers {
    status: rosrust::Publisher<GoalStatusArray>,
    feedback: rosrust::Publisher<FollowJointTrajectoryActionFeedback>,
    result: rosrust::Publisher<FollowJointTrajectoryActionResult>,
}

/// `in_motion` as the state thread last saw it, and whether it was TRUE since the last check.
#[derive(Default)]
struct Motion {
    latest: Option<i32>,
    true_seen: bool,
}

/// The action server of one driver node.
pub struct ActionServer {
    action: Mutex<TrajectoryAction>,
    motion: Mutex<Motion>,
    driver: Arc<Driver>,
    clock: Clock,
    reporter: Reporter,
    publishers: Publishers,
    names: Vec<String>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The driver, with every command the action sends to it reported on `~command_result`.
struct Reported<'a> {
    driver: &'a Driver,
    reporter: &'a Reporter,
}

impl MotionExecutor for Reported<'_> {
    fn start_path(&self, now_s: f64, trajectory: &Trajectory) -> (Outcome, Option<u64>) {
        let (outcome, serial) = MotionExecutor::start_path(self.driver, now_s, trajectory);
        self.reporter.report(&format!("{NS} joint_path_command"), &outcome);
        (outcome, serial)
    }
    fn stop(&self, now_s: f64) -> Outcome {
        let outcome = MotionExecutor::stop(self.driver, now_s);
        self.reporter.report(&format!("{NS} stop_motion"), &outcome);
        outcome
    }
    fn path_refusal(&self, serial: u64) -> Option<String> {
        MotionExecutor::path_refusal(self.driver, serial)
    }
}

fn header(stamp: rosrust::Time) -> Header {
    Header { seq: 0, stamp, frame_id: String::new() }
}

fn goal_id_msg(id: &GoalId) -> GoalID {
    GoalID { stamp: rosrust::Time::from_nanos(id.stamp_ns.max(0)), id: id.id.clone() }
}

fn goal_id(msg: &GoalID) -> GoalId {
    GoalId { id: msg.id.clone(), stamp_ns: msg.stamp.nanos() }
}

fn tolerances(goal: &FollowJointTrajectoryGoal) -> GoalTolerances {
    let list = |v: &[JointToleranceMsg]| {
        v.iter()
            .map(|t| JointTolerance {
                name: t.name.clone(),
                position: t.position,
                velocity: t.velocity,
                acceleration: t.acceleration,
            })
            .collect()
    };
    GoalTolerances {
        path: list(&goal.path_tolerance),
        goal: list(&goal.goal_tolerance),
        goal_time_s: goal.goal_time_tolerance.seconds(),
    }
}

/// The goal's fields this server does not honour (beside the tolerances' velocity and
/// acceleration, which the core notes): the lines to log.
fn unhonoured_fields(goal: &FollowJointTrajectoryGoal) -> Vec<String> {
    let mut notes = Vec::new();
    let t = &goal.trajectory;
    if t.header.stamp.nanos() != 0 {
        notes.push(format!(
            "trajectory.header.stamp {:.3} s is not honoured: the trajectory starts when the goal is accepted",
            t.header.stamp.seconds()
        ));
    }
    if t.points.iter().any(|p| !p.accelerations.is_empty()) {
        notes.push(
            "points[].accelerations are not honoured (MotoROS interpolates from positions and velocities)".into(),
        );
    }
    if t.points.iter().any(|p| !p.effort.is_empty()) {
        notes.push("points[].effort is not honoured (position control)".into());
    }
    notes
}

fn status_msg(s: &GoalStatus) -> GoalStatusMsg {
    GoalStatusMsg { goal_id: goal_id_msg(&s.goal_id), status: s.state.code(), text: s.text.clone() }
}

impl ActionServer {
    /// The robot_status the state thread received (its `in_motion` TriState value).
    pub fn on_robot_status(&self, in_motion: i32) {
        let mut m = lock(&self.motion);
        m.latest = Some(in_motion);
        m.true_seen |= InMotion::from_tri_state(in_motion) == InMotion::True;
    }

    fn executor(&self) -> Reported<'_> {
        Reported { driver: &self.driver, reporter: &self.reporter }
    }

    /// Latest driver feedback and robot status into the state machine.
    fn refresh(&self, action: &mut TrajectoryAction) {
        if let Some((q, t)) = self.driver.latest_feedback() {
            action.on_feedback(q, t);
        }
        let (latest, true_seen) = {
            let mut m = lock(&self.motion);
            (m.latest, std::mem::take(&mut m.true_seen))
        };
        if true_seen {
            action.on_in_motion(InMotion::True);
        }
        if let Some(v) = latest {
            action.on_in_motion(InMotion::from_tri_state(v));
        }
    }

    fn on_goal(&self, msg: FollowJointTrajectoryActionGoal) {
        let id = goal_id(&msg.goal_id);
        rosrust::ros_info!("{}: goal {} ({} points)", NS, id.id, msg.goal.trajectory.points.len());
        let trajectory = to_trajectory(&msg.goal.trajectory);
        let tolerances = tolerances(&msg.goal);
        let goal_id = id.id.clone();
        let (step, list) = {
            let mut action = lock(&self.action);
            self.refresh(&mut action);
            let step = action.on_goal_with((self.clock)(), id, &trajectory, &tolerances, &self.executor());
            (step, action.status_list())
        };
        let accepted = step.results.iter().all(|r| r.status.goal_id.id != goal_id);
        if accepted {
            for note in unhonoured_fields(&msg.goal).iter().chain(&step.notes) {
                rosrust::ros_warn!("{}: goal {}: {}", NS, goal_id, note);
                self.reporter.line(format!("{NS}: goal {goal_id}: {note}"));
            }
        }
        self.publish(step, list);
    }

    fn on_cancel(&self, msg: GoalID) {
        let cancel = goal_id(&msg);
        rosrust::ros_info!("{}: cancel request (id `{}`, stamp {} ns)", NS, cancel.id, cancel.stamp_ns);
        let (step, list) = {
            let mut action = lock(&self.action);
            let step = action.on_cancel((self.clock)(), &cancel, &self.executor());
            (step, action.status_list())
        };
        self.publish(step, list);
    }

    /// One check: success, watchdog, refusal; feedback while a goal runs.
    fn check(&self, last_feedback_s: &mut f64) {
        let (step, list, feedback) = {
            let mut action = lock(&self.action);
            self.refresh(&mut action);
            let running = action.running();
            let step = action.update((self.clock)(), &self.executor());
            let feedback = match (running, self.driver.latest_feedback()) {
                (Some(status), Some((q, t))) if t > *last_feedback_s => {
                    *last_feedback_s = t;
                    Some((status, q))
                }
                _ => None,
            };
            (step, action.status_list(), feedback)
        };
        if let Some((status, q)) = feedback {
            let stamp = rosrust::now();
            let msg = FollowJointTrajectoryActionFeedback {
                header: header(stamp),
                status: status_msg(&status),
                feedback: FollowJointTrajectoryFeedback {
                    header: header(stamp),
                    joint_names: self.names.clone(),
                    desired: JointTrajectoryPoint::default(),
                    actual: JointTrajectoryPoint { positions: q.as_slice().to_vec(), ..Default::default() },
                    error: JointTrajectoryPoint::default(),
                },
            };
            if let Err(e) = self.publishers.feedback.send(msg) {
                rosrust::ros_warn!("cannot publish {}/feedback: {}", NS, e);
            }
        }
        self.publish(step, list);
    }

    /// Results first, then the status list when it changed.
    fn publish(&self, step: Step, list: Vec<GoalStatus>) {
        for r in &step.results {
            self.publish_result(r);
        }
        if step.status_changed {
            self.publish_status(&list);
        }
    }

    fn publish_result(&self, r: &GoalResult) {
        use motomini_dik::motoros::driver::trajectory_action::GoalState;
        let line = format!("{NS}: goal {} {:?}: {}", r.status.goal_id.id, r.status.state, r.error_string);
        match r.status.state {
            GoalState::Succeeded | GoalState::Preempted | GoalState::Recalled => {
                rosrust::ros_info!("{}", line);
            }
            _ => {
                rosrust::ros_warn!("{}", line);
            }
        }
        self.reporter.line(line);
        let msg = FollowJointTrajectoryActionResult {
            header: header(rosrust::now()),
            status: status_msg(&r.status),
            result: FollowJointTrajectoryResult { error_code: r.error_code, error_string: r.error_string.clone() },
        };
        if let Err(e) = self.publishers.result.send(msg) {
            rosrust::ros_warn!("cannot publish {}/result: {}", NS, e);
        }
    }

    fn publish_status(&self, list: &[GoalStatus]) {
        let msg =
            GoalStatusArray { header: header(rosrust::now()), status_list: list.iter().map(status_msg).collect() };
        if let Err(e) = self.publishers.status.send(msg) {
            rosrust::ros_warn!("cannot publish {}/status: {}", NS, e);
        }
    }
}

/// The action's settings for joints `names`: `~constraints/goal_threshold` read (both driver
/// nodes; their `--help` calls this too).
pub fn read_config(names: [String; DOF]) -> Result<ActionConfig, String> {
    let mut config = ActionConfig::new(names);
    config.goal_threshold_rad = crate::node::params::param_f64(
        "~constraints/goal_threshold",
        config.goal_threshold_rad,
        "joint_trajectory_action: a goal ends SUCCEEDED when every joint is within this of its final point (rad)",
    )?;
    Ok(config)
}

/// Creates the action's topics and its check thread. Returns the server (the state thread
/// calls [`ActionServer::on_robot_status`]) and its subscribers, to keep alive.
pub fn start(
    driver: Arc<Driver>,
    clock: Clock,
    reporter: Reporter,
) -> Result<(Arc<ActionServer>, Vec<rosrust::Subscriber>), String> {
    let e = |what: &str, err: rosrust::error::Error| format!("cannot create {NS}/{what}: {err}");
    let names: [String; DOF] = driver.config().joint_names.clone();
    let config = read_config(names.clone())?;
    let action = TrajectoryAction::new(config).map_err(|x| format!("parameter ~{x}"))?;
    let publishers = Publishers {
        status: rosrust::publish(&format!("{NS}/status"), 10).map_err(|x| e("status", x))?,
        feedback: rosrust::publish(&format!("{NS}/feedback"), 10).map_err(|x| e("feedback", x))?,
        result: rosrust::publish(&format!("{NS}/result"), 100).map_err(|x| e("result", x))?,
    };
    let server = Arc::new(ActionServer {
        action: Mutex::new(action),
        motion: Mutex::new(Motion::default()),
        driver,
        clock,
        reporter,
        publishers,
        names: names.to_vec(),
    });
    let mut subscribers = Vec::new();
    {
        let server = server.clone();
        subscribers.push(
            rosrust::subscribe(&format!("{NS}/goal"), 50, move |msg: FollowJointTrajectoryActionGoal| {
                server.on_goal(msg)
            })
            .map_err(|x| e("goal subscriber", x))?,
        );
    }
    {
        let server = server.clone();
        subscribers.push(
            rosrust::subscribe(&format!("{NS}/cancel"), 50, move |msg: GoalID| server.on_cancel(msg))
                .map_err(|x| e("cancel subscriber", x))?,
        );
    }
    {
        let server = server.clone();
        std::thread::Builder::new()
            .name("trajectory-action".into())
            .spawn(move || {
                let mut last_feedback_s = f64::NEG_INFINITY;
                let mut next_status_s = f64::NEG_INFINITY;
                while rosrust::is_ok() {
                    server.check(&mut last_feedback_s);
                    let now_s = (server.clock)();
                    if now_s >= next_status_s {
                        let list = lock(&server.action).status_list();
                        server.publish_status(&list);
                        next_status_s = now_s + STATUS_PERIOD_S;
                    }
                    std::thread::sleep(Duration::from_secs_f64(CHECK_PERIOD_S));
                }
            })
            .map_err(|x| format!("cannot start the {NS} thread: {x}"))?;
    }
    rosrust::ros_info!(
        "{}: FollowJointTrajectory action server up (goal threshold {} rad)",
        NS,
        lock(&server.action).config().goal_threshold_rad
    );
    Ok((server, subscribers))
}
