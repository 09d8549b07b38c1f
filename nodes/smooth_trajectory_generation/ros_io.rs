//! The messages out (`joint_command`, `~status`, `~tracking_error`, `~desired_pose`,
//! `~actual_pose`, allocation-free on the node's side: `hot_msgs`) and the driver as the library's modes see it: [`NodeIo`] for the streaming
//! session (`StreamIo`), [`PathNodeIo`] for trajectory and position mode (`PathIo`: the
//! `joint_path_command` and `stop_motion` services).

use std::fmt::Write as _;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use motomini_dik::dik::guard::LiveUpdate;
use motomini_dik::dik::modes::path_mode::{JointPoint, PathIo, SendError};
use motomini_dik::dik::modes::session::{Diagnostics, LogLevel, StatusMessage, StatusReport, StreamIo};
use motomini_dik::dik::modes::supervisor::DriverFeedback;
use motomini_dik::dik::{Measured, StatusCode};
use motomini_dik::kinematics::JointVector;
use motomini_dik_ros::guard_view::GuardState;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rosrust_msg::industrial_msgs::{CmdJointTrajectory, CmdJointTrajectoryReq, StopMotion, StopMotionReq};
use rosrust_msg::std_msgs::Header;
use rosrust_msg::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};

use crate::hot_msgs::{CommandPoint, Error, HotHeader, JointCommand, Pose, Status, Text};
use crate::{now_s, shutdown_requested, Node};

pub struct Outputs {
    pub command: rosrust::Publisher<JointCommand>,
    status: rosrust::Publisher<Status>,
    error: rosrust::Publisher<Error>,
    desired: rosrust::Publisher<Pose>,
    actual: rosrust::Publisher<Pose>,
    joint_names: Arc<[String]>,
    frame_id: Arc<str>,
    /// The empty frame of `joint_command`.
    no_frame: Arc<str>,
    /// What the messages said last, for `~guarded_scene` and `/diagnostics` (read off the loop).
    pub reported: Arc<Mutex<Reported>>,
}

/// What the last `~status` and `~tracking_error` said: recorded on the loop without allocating
/// (the message text is written into a kept buffer), read by the publishing threads.
#[derive(Default)]
pub struct Reported {
    /// What the guard did (`guard_view`).
    pub guard: GuardState,
    pub code: Option<StatusCode>,
    pub message: String,
    /// The position norm of the last `~tracking_error` (m).
    pub tracking_error_m: Option<f64>,
}

fn duration(seconds: f64) -> rosrust::Duration {
    rosrust::Duration::from_nanos((seconds * 1e9).round() as i64)
}

impl Outputs {
    pub fn advertise(joint_names: &[String], frame_id: &str) -> Result<Outputs, String> {
        Ok(Outputs {
            command: rosrust::publish("joint_command", 1).map_err(|e| format!("advertise joint_command: {e}"))?,
            status: rosrust::publish("~status", 10).map_err(|e| format!("advertise ~status: {e}"))?,
            error: rosrust::publish("~tracking_error", 10).map_err(|e| format!("advertise ~tracking_error: {e}"))?,
            desired: rosrust::publish("~desired_pose", 10).map_err(|e| format!("advertise ~desired_pose: {e}"))?,
            actual: rosrust::publish("~actual_pose", 10).map_err(|e| format!("advertise ~actual_pose: {e}"))?,
            joint_names: joint_names.into(),
            frame_id: frame_id.into(),
            no_frame: "".into(),
            reported: Arc::default(),
        })
    }

    /// `joint_path_command`'s trajectory of `points` (built once a command, not per cycle).
    fn trajectory(&self, points: &[JointPoint]) -> JointTrajectory {
        JointTrajectory {
            header: Header::default(),
            joint_names: self.joint_names.to_vec(),
            points: points
                .iter()
                .map(|p| JointTrajectoryPoint {
                    positions: p.q_rad.iter().copied().collect(),
                    velocities: p.qdot_rad_s.iter().copied().collect(),
                    accelerations: vec![],
                    effort: vec![],
                    time_from_start: duration(p.time_s),
                })
                .collect(),
        }
    }

    /// One `joint_command` (no point: the empty message, MotoROS stops streaming at once).
    /// Allocation-free on the node's side (`hot_msgs`).
    fn command(&self, point: Option<CommandPoint>) {
        let header = HotHeader { seq: 0, stamp: rosrust::now(), frame_id: Arc::clone(&self.no_frame) };
        let _ = self.command.send(JointCommand { header, joint_names: Arc::clone(&self.joint_names), point });
    }

    fn point(&self, q: &JointVector, qdot: &JointVector, time_from_start_s: f64) {
        let (positions, velocities) = ((*q).into(), (*qdot).into());
        self.command(Some(CommandPoint { positions, velocities, time_from_start: duration(time_from_start_s) }));
    }

    fn stop_stream(&self) {
        self.command(None);
    }

    fn header(&self, stamp_s: f64) -> HotHeader {
        HotHeader {
            seq: 0,
            stamp: rosrust::Time::from_nanos((stamp_s * 1e9) as i64),
            frame_id: Arc::clone(&self.frame_id),
        }
    }

    fn pose(&self, stamp_s: f64, position: &Vector3<f64>, rotation: &Matrix3<f64>) -> Pose {
        let q = UnitQuaternion::from_matrix(rotation);
        Pose { header: self.header(stamp_s), position: (*position).into(), orientation: [q.i, q.j, q.k, q.w] }
    }

    /// One `~status` (every mode's: the library's `StatusReport`), recorded for
    /// `~guarded_scene` and `/diagnostics` too.
    pub fn report(&self, r: &StatusReport) {
        if let Ok(mut g) = self.reported.lock() {
            g.guard.record(r);
            g.code = Some(r.code);
            g.message.clear();
            let _ = write!(g.message, "{}", r.message);
        }
        let _ = self.status.send(Status {
            header: self.header(now_s()),
            code: r.code.code(),
            message: Text::of(&r.message),
            velocity_scale: r.velocity_scale,
            min_singular_value: r.min_singular_value,
            damping: r.damping,
            latency_used_s: r.latency_used_s,
            latency_estimate_s: r.latency_estimate_s.unwrap_or(-1.0),
            limiting_joint: r.limiting_joint.map(|j| j as i8).unwrap_or(-1),
            clearance_m: r.clearance_m,
        });
    }

    /// The `~status` of a run that stopped, or ended, before or without a motion.
    pub fn stopped(&self, code: StatusCode, message: &str) {
        self.report(&StatusReport::stopped(code, StatusMessage::Text(message), 0.0, None));
    }

    /// `~desired_pose` and `~actual_pose`.
    fn poses(&self, stamp_s: f64, desired: (&Vector3<f64>, &Matrix3<f64>), actual: (&Vector3<f64>, &Matrix3<f64>)) {
        let _ = self.desired.send(self.pose(stamp_s, desired.0, desired.1));
        let _ = self.actual.send(self.pose(stamp_s, actual.0, actual.1));
    }

    /// `~tracking_error`, `~desired_pose` (with the measurement's R_d: the reference's R_d(t),
    /// or the held one) and `~actual_pose` (with the arm's rotation `actual_rotation`) of one
    /// measurement.
    fn measured(&self, m: &Measured, actual_rotation: &Matrix3<f64>) {
        if let Ok(mut g) = self.reported.lock() {
            g.tracking_error_m = Some(m.error.fixed_rows::<3>(0).norm());
        }
        let _ = self.error.send(Error {
            header: self.header(m.stamp_s),
            position_m: [m.error[0], m.error[1], m.error[2]],
            position_norm_m: m.error.fixed_rows::<3>(0).norm(),
            orientation_rad: [m.error[3], m.error[4], m.error[5]],
            orientation_norm_rad: m.error.fixed_rows::<3>(3).norm(),
            reference_time_s: m.reference_time_s.unwrap_or(-1.0),
        });
        self.poses(m.stamp_s, (&m.desired_position_m, &m.desired_rotation), (&m.actual_position_m, actual_rotation));
    }

    /// What a session cycle leaves to publish, in its order: the cycle's `~status`, the
    /// measurement (`~tracking_error`, `~desired_pose`, `~actual_pose`), DONE at the goal.
    pub fn diagnostics(&self, d: &Diagnostics) {
        if let Some(r) = &d.status {
            self.report(r);
        }
        if let Some((m, actual_rotation)) = &d.measured {
            self.measured(m, actual_rotation);
        }
        if let Some(r) = &d.done {
            self.report(r);
        }
    }
}

/// A library log line on rosout.
fn ros_log(level: LogLevel, message: std::fmt::Arguments<'_>) {
    match level {
        LogLevel::Info => {
            rosrust::ros_info!("{message}");
        }
        LogLevel::Warn => {
            rosrust::ros_warn!("{message}");
        }
        LogLevel::Error => {
            rosrust::ros_err!("{message}");
        }
    }
}

impl Node {
    /// The live obstacle set (the `obstacles` markers' and the `obstacle_cloud`'s,
    /// [`crate::shared::Shared::obstacles`]) when it changed since version `seen` (then updated).
    fn take_live(&self, seen: &mut u64) -> Option<LiveUpdate> {
        let (version, live) = self.shared.lock().unwrap().obstacles(now_s());
        if version == *seen {
            return None;
        }
        *seen = version;
        Some((*live).clone())
    }

    pub fn live_version(&self) -> u64 {
        self.shared.lock().unwrap().obstacles(now_s()).0
    }
}

/// The driver as the streaming session sees it: `joint_command`, the callbacks' feedback, the
/// live obstacles of `obstacles`, rosout.
pub struct NodeIo<'a> {
    pub node: &'a Node,
    /// The version of the live obstacle set the guard has.
    pub live_version: u64,
    /// The origin of the loop's own wall clock.
    pub wall: std::time::Instant,
}

impl StreamIo for NodeIo<'_> {
    fn send_point(&mut self, q_rad: &JointVector, qdot_rad_s: &JointVector, time_from_start_s: f64) {
        self.node.out.point(q_rad, qdot_rad_s, time_from_start_s);
    }

    fn end_stream(&mut self) {
        self.node.out.stop_stream();
    }

    fn feedback<R>(&mut self, f: impl FnOnce(&mut DriverFeedback) -> R) -> R {
        f(&mut self.node.shared.lock().unwrap().feedback)
    }

    fn wall_s(&mut self) -> f64 {
        self.wall.elapsed().as_secs_f64()
    }

    fn take_live(&mut self) -> Option<LiveUpdate> {
        self.node.take_live(&mut self.live_version)
    }

    fn log(&mut self, level: LogLevel, message: std::fmt::Arguments<'_>) {
        ros_log(level, message);
    }
}

/// How long a `stop_motion` call is waited for ([`PathIo::stop_motion`] of [`PathNodeIo`]).
const STOP_MOTION_WAIT: Duration = Duration::from_secs(2);

/// The driver as trajectory and position mode see it: `joint_path_command`, `stop_motion`,
/// the callbacks' feedback and live obstacles, ROS time, the shutdown flag, the diagnostics.
pub struct PathNodeIo<'a> {
    node: &'a Node,
    path: Option<rosrust::Client<CmdJointTrajectory>>,
    stop: Option<rosrust::Client<StopMotion>>,
    live_version: u64,
}

impl<'a> PathNodeIo<'a> {
    /// Without the services (a run that sends nothing: the DONE hold at the goal).
    pub fn unconnected(node: &'a Node) -> PathNodeIo<'a> {
        PathNodeIo { node, path: None, stop: None, live_version: node.live_version() }
    }

    /// With `joint_path_command` (waited for up to ~service_timeout_s) and `stop_motion`, both
    /// looked up now: the stop then reaches the driver also after the master is gone (the
    /// launch's death takes the Ctrl-C path, which calls stop_motion).
    pub fn connect(node: &'a Node) -> Result<PathNodeIo<'a>, String> {
        let timeout_s = node.params.service_timeout_s;
        let path = rosrust::wait_for_service("joint_path_command", Some(Duration::from_secs_f64(timeout_s)))
            .and_then(|_| rosrust::client::<CmdJointTrajectory>("joint_path_command"))
            .map_err(|e| {
                format!("service joint_path_command not available within ~service_timeout_s {timeout_s} s: {e}")
            })?;
        let stop = rosrust::client::<StopMotion>("stop_motion").map_err(|e| format!("stop_motion: {e}"))?;
        // The probe resolves the service's address through the master and keeps it.
        if let Err(e) = stop.probe(Duration::from_secs_f64(timeout_s)) {
            rosrust::ros_warn!("stop_motion not reachable now ({e}): a stop looks it up again when it is needed");
        }
        Ok(PathNodeIo { node, path: Some(path), stop: Some(stop), live_version: node.live_version() })
    }
}

impl PathIo for PathNodeIo<'_> {
    fn send_path(&mut self, points: &[JointPoint]) -> Result<(), SendError> {
        let Some(client) = &self.path else { return Err(SendError::Failed("joint_path_command not connected".into())) };
        let trajectory = self.node.out.trajectory(points);
        match client.req(&CmdJointTrajectoryReq { trajectory }) {
            Ok(Ok(res)) if res.code.val == 1 => Ok(()),
            Ok(Ok(res)) => Err(SendError::Refused { code: res.code.val }),
            Ok(Err(e)) => Err(SendError::Failed(e.to_string())),
            Err(e) => Err(SendError::Failed(e.to_string())),
        }
    }

    /// The call waits at most [`STOP_MOTION_WAIT`]: rosrust's client retries a refused
    /// connection 15 times with a doubling delay (about 33 s), and a dead driver must not keep the
    /// node from ending (roslaunch would kill it, and the run would end without its status).
    fn stop_motion(&mut self) {
        let Some(client) = self.stop.clone() else { return };
        let (answer, answered) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = answer.send(client.req(&StopMotionReq {}).map(drop).map_err(|e| e.to_string()));
        });
        match answered.recv_timeout(STOP_MOTION_WAIT) {
            Ok(Ok(())) => {}
            Ok(Err(e)) => {
                rosrust::ros_err!("stop_motion call failed: {e}");
            }
            Err(_) => {
                let wait_s = STOP_MOTION_WAIT.as_secs_f64();
                rosrust::ros_err!("stop_motion: no answer within {wait_s} s (is the driver gone?); not waiting longer");
            }
        }
    }

    fn feedback<R>(&mut self, f: impl FnOnce(&DriverFeedback) -> R) -> R {
        f(&self.node.shared.lock().unwrap().feedback)
    }

    fn now_s(&mut self) -> f64 {
        now_s()
    }

    fn sleep_s(&mut self, s: f64) {
        std::thread::sleep(Duration::from_secs_f64(s));
    }

    fn shutdown_requested(&mut self) -> bool {
        shutdown_requested()
    }

    fn shutdown_cause(&mut self) -> Option<(StatusCode, String)> {
        crate::causes::shutdown_cause()
    }

    fn take_live(&mut self) -> Option<LiveUpdate> {
        self.node.take_live(&mut self.live_version)
    }

    fn log(&mut self, level: LogLevel, message: std::fmt::Arguments<'_>) {
        ros_log(level, message);
    }

    fn status(&mut self, report: &StatusReport<'_>) {
        self.node.out.report(report);
    }

    fn measured(&mut self, m: &Measured, actual_rotation: &Matrix3<f64>) {
        self.node.out.measured(m, actual_rotation);
    }

    fn poses(&mut self, stamp_s: f64, desired: (&Vector3<f64>, &Matrix3<f64>), actual: (&Vector3<f64>, &Matrix3<f64>)) {
        self.node.out.poses(stamp_s, desired, actual);
    }
}
