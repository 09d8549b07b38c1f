//! The state reader: the arm's JOINT_FEEDBACK -> `joint_states` + `feedback_states`, ROBOT_STATUS ->
//! `robot_status` (as motoman_driver's robot_state node), over a state connection remade with
//! the motion link's back-off. Another control group's JOINT_FEEDBACK goes to its `topic_list`
//! topic or, unconfigured, nowhere (named, throttled); a JOINT_FEEDBACK_EX is split per group
//! and checked the same way ([`motomini_dik::motoros::driver::groups`]).

use std::sync::{Arc, Mutex};
use std::time::Duration;

use motomini_dik::kinematics::JointVector;
use motomini_dik::motoros::driver::groups::{feedback_ex_blocks, GroupMap, Route, UnconfiguredLog};
use motomini_dik::motoros::driver::link::{Backoff, LogLimiter, StateSource};
use motomini_dik::motoros::driver::motoman::Driver;
use motomini_dik::motoros::wire::simple_message::{
    msg_type, robot_mode, valid_fields, Body, JointFeedback, RobotStatus as WireStatus,
};
use rosrust_msg::control_msgs::FollowJointTrajectoryFeedback;
use rosrust_msg::industrial_msgs::{RobotMode, RobotStatus};
use rosrust_msg::sensor_msgs::JointState;
use rosrust_msg::trajectory_msgs::JointTrajectoryPoint;

use super::trajectory_action::ActionServer;
use super::{header, tri, Clock, StateConnector};
use crate::node::cannot_create;

/// ROBOT_STATUS as industrial_msgs/RobotStatus (values outside their sets are UNKNOWN, §5).
pub fn status_msg(s: &WireStatus, stamp: rosrust::Time) -> RobotStatus {
    let mode = match s.mode {
        robot_mode::MANUAL => RobotMode::MANUAL,
        robot_mode::AUTO => RobotMode::AUTO,
        _ => RobotMode::UNKNOWN,
    };
    RobotStatus {
        header: header(stamp),
        mode: RobotMode { val: mode },
        e_stopped: tri(s.e_stopped),
        drives_powered: tri(s.drives_powered),
        motion_possible: tri(s.motion_possible),
        in_motion: tri(s.in_motion),
        in_error: tri(s.in_error),
        error_code: s.error_code,
    }
}

/// The feedback's positions (and velocities when bit 4 is set) of the first `DOF` joints, as
/// motoman_driver's joint_feedback_relay_handler fills them (§2.3).
pub fn feedback_vectors(fb: &JointFeedback) -> (JointVector, Option<JointVector>) {
    let q = JointVector::from_fn(|j, _| f64::from(fb.positions[j]));
    let qd = (fb.valid_fields & valid_fields::VELOCITY != 0)
        .then(|| JointVector::from_fn(|j, _| f64::from(fb.velocities[j])));
    (q, qd)
}

/// The last `robot_status` published, for `/diagnostics`.
pub(super) type LastStatus = Arc<Mutex<Option<RobotStatus>>>;

/// The state topics and the joint names they carry.
pub(super) struct StateOut {
    names: Vec<String>,
    /// The control groups besides the arm's and, per [`GroupMap::others`] entry, its
    /// `<ns>/<name>/joint_states`.
    groups: GroupMap,
    group_states: Vec<rosrust::Publisher<JointState>>,
    joint_states: rosrust::Publisher<JointState>,
    feedback_states: rosrust::Publisher<FollowJointTrajectoryFeedback>,
    robot_status: rosrust::Publisher<RobotStatus>,
    pub(super) last_status: LastStatus,
}

impl StateOut {
    pub(super) fn advertise(names: Vec<String>, groups: GroupMap) -> Result<StateOut, String> {
        let joint_states =
            rosrust::publish::<JointState>("joint_states", 10).map_err(|x| cannot_create("joint_states", x))?;
        let feedback_states = rosrust::publish::<FollowJointTrajectoryFeedback>("feedback_states", 10)
            .map_err(|x| cannot_create("feedback_states", x))?;
        let robot_status =
            rosrust::publish::<RobotStatus>("robot_status", 10).map_err(|x| cannot_create("robot_status", x))?;
        let mut group_states = Vec::with_capacity(groups.others().len());
        for g in groups.others() {
            let topic = g.joint_states_topic();
            group_states.push(rosrust::publish::<JointState>(&topic, 10).map_err(|x| cannot_create(&topic, x))?);
            rosrust::ros_info!("control group {} ({}): joints {:?} on {}", g.group, g.name, g.joints, topic);
        }
        Ok(StateOut {
            names,
            groups,
            group_states,
            joint_states,
            feedback_states,
            robot_status,
            last_status: LastStatus::default(),
        })
    }

    /// Group `others[k]`'s JOINT_FEEDBACK on its own `joint_states`: its joints' positions
    /// (and velocities when bit 4 is set), in controller order.
    fn group_feedback(&self, k: usize, fb: &JointFeedback) {
        let (Some(g), Some(publisher)) = (self.groups.others().get(k), self.group_states.get(k)) else { return };
        let n = g.joints.len();
        let velocity = if fb.valid_fields & valid_fields::VELOCITY != 0 {
            fb.velocities[..n].iter().map(|v| f64::from(*v)).collect()
        } else {
            Vec::new()
        };
        let js = JointState {
            header: header(rosrust::now()),
            name: g.joints.clone(),
            position: fb.positions[..n].iter().map(|p| f64::from(*p)).collect(),
            velocity,
            effort: Vec::new(),
        };
        if let Err(r) = publisher.send(js) {
            rosrust::ros_warn!("publishing {} failed: {}", g.joint_states_topic(), r);
        }
    }

    /// One JOINT_FEEDBACK as `joint_states` and `feedback_states` (`actual` only).
    fn feedback(&self, q: &JointVector, qd: Option<JointVector>) {
        let stamp = rosrust::now();
        let velocity = qd.map(|v| v.as_slice().to_vec()).unwrap_or_default();
        let js = JointState {
            header: header(stamp),
            name: self.names.clone(),
            position: q.as_slice().to_vec(),
            velocity: velocity.clone(),
            effort: Vec::new(),
        };
        let actual = JointTrajectoryPoint {
            positions: q.as_slice().to_vec(),
            velocities: velocity,
            accelerations: Vec::new(),
            effort: Vec::new(),
            time_from_start: rosrust::Duration::default(),
        };
        let fbm = FollowJointTrajectoryFeedback {
            header: header(stamp),
            joint_names: self.names.clone(),
            desired: JointTrajectoryPoint::default(),
            actual,
            error: JointTrajectoryPoint::default(),
        };
        for r in [self.joint_states.send(js).err(), self.feedback_states.send(fbm).err()].into_iter().flatten() {
            rosrust::ros_warn!("publishing state failed: {}", r);
        }
    }

    fn status(&self, st: &WireStatus) {
        let msg = status_msg(st, rosrust::now());
        *self.last_status.lock().unwrap_or_else(|p| p.into_inner()) = Some(msg.clone());
        if let Err(r) = self.robot_status.send(msg) {
            rosrust::ros_warn!("publishing robot_status failed: {}", r);
        }
    }
}

/// What the state thread owns.
pub(super) struct StateReader {
    pub driver: Arc<Driver>,
    pub clock: Clock,
    /// `host:port` of the state port, for messages.
    pub peer: String,
    pub connect: StateConnector,
    pub action: Arc<ActionServer>,
    pub out: StateOut,
}

/// Starts the state thread: connect (with back-off), read until the connection is lost, again.
pub(super) fn spawn_reader(mut r: StateReader) -> Result<(), String> {
    std::thread::Builder::new()
        .name("motoros-state".into())
        .spawn(move || {
            // The same back-off as the motion link: a connection that closes at once counts
            // as a failure; repeated lines are rate-limited.
            let config = r.driver.config();
            let mut backoff = Backoff::new(config.reconnect_initial_s, config.reconnect_max_s);
            let mut log = LogLimiter::new();
            let mut up_log = LogLimiter::new();
            while rosrust::is_ok() {
                let now = (r.clock)();
                if !backoff.ready(now) {
                    std::thread::sleep(Duration::from_secs_f64((backoff.next_attempt_s() - now).clamp(0.001, 0.05)));
                    continue;
                }
                match (r.connect)() {
                    Ok(source) => {
                        backoff.connected((r.clock)());
                        if up_log.admit((r.clock)(), "state connection up").is_some() {
                            rosrust::ros_info!("state connection to {} up", r.peer);
                        }
                        r.read_until_lost(source, &mut backoff, &mut log);
                    }
                    Err(err) => {
                        let text = err.to_string();
                        backoff.failed((r.clock)());
                        if let Some(line) = log.admit((r.clock)(), &text) {
                            rosrust::ros_err!(
                                "state: {}; retrying with back-off (at most every {} s)",
                                line,
                                config.reconnect_max_s
                            );
                        }
                    }
                }
            }
        })
        .map(|_| ())
        .map_err(|x| format!("cannot start the state thread: {x}"))
}

impl StateReader {
    /// Publishes every state message of `source` until it fails (or ROS shuts down).
    fn read_until_lost(&self, mut source: Box<dyn StateSource>, backoff: &mut Backoff, log: &mut LogLimiter) {
        // One limiter per message type: a group's JOINT_FEEDBACK and its EX block alternate.
        let (mut fb_log, mut ex_log, mut ex_error_log) =
            (UnconfiguredLog::new(), UnconfiguredLog::new(), LogLimiter::new());
        while rosrust::is_ok() {
            match source.recv() {
                Ok(Body::JointFeedback(fb)) => match self.out.groups.route(fb.robot_id) {
                    Route::Arm => {
                        let (q, qd) = feedback_vectors(&fb);
                        self.driver.on_feedback((self.clock)(), q);
                        self.out.feedback(&q, qd);
                    }
                    Route::Other(k) => self.out.group_feedback(k, &fb),
                    Route::Unconfigured { group } => self.unconfigured(msg_type::JOINT_FEEDBACK, group, &mut fb_log),
                },
                // The same cycle's JOINT_FEEDBACK messages carried these blocks: only checked.
                Ok(Body::JointFeedbackEx(ex)) => match feedback_ex_blocks(&ex) {
                    Ok(blocks) => {
                        for b in blocks {
                            if let Route::Unconfigured { group } = self.out.groups.route(b.robot_id) {
                                self.unconfigured(msg_type::JOINT_FEEDBACK_EX, group, &mut ex_log);
                            }
                        }
                    }
                    Err(e) => {
                        if let Some(line) = ex_error_log.admit((self.clock)(), &e.to_string()) {
                            rosrust::ros_warn!("state: {}: not published", line);
                        }
                    }
                },
                Ok(Body::RobotStatus(st)) => {
                    // Values outside the enum: named, rate-limited, streaming ended (the sender
                    // thread publishes the events).
                    self.driver.on_status((self.clock)(), &self.peer, &st);
                    self.action.on_robot_status(st.in_motion);
                    self.out.status(&st);
                }
                Ok(_) => {}
                Err(err) => {
                    let text = err.to_string();
                    backoff.lost((self.clock)());
                    if let Some(line) = log.admit((self.clock)(), &text) {
                        rosrust::ros_err!("state: {}", line);
                    }
                    self.driver.on_state_lost((self.clock)(), &text);
                    return;
                }
            }
        }
    }

    /// A state message of a group `topic_list` does not configure: named (rate-limited),
    /// published nowhere, never as the arm.
    fn unconfigured(&self, ty: i32, group: i32, log: &mut UnconfiguredLog) {
        if let Some(count) = log.admit((self.clock)(), ty, group) {
            rosrust::ros_warn!(
                "state: {} groupNo = {} is not a configured control group (configured: {:?}; topic_list sets the others): not published ({} message(s) since the last such line)",
                msg_type::name(ty).unwrap_or("?"),
                group,
                self.out.groups.groups(),
                count
            );
        }
    }
}
