//! Position mode (paper Fig. 13, the traditional route): each data-file point as its own
//! `joint_path_command` (where the controller's command stands -> the point's IK solution,
//! zero velocities; the rules of one move are [`super::position`]), awaited until the arm is
//! there and at rest. Behind [`PathIo`], so the tests run it against a simulated driver.
//!
//! Stops: the await head's rules ([`super::path_mode::await_head`], `stop_motion` once a move
//! was sent), a point without IK solution, a move that would take the arm within the margin of
//! a sphere (not sent), a live sphere that blocks the move in execution (`stop_motion`), a
//! refused or failed command, a point not reached within `timeout_s` plus its move's duration
//! (`stop_motion`). Done: every point reached, DONE published once.

use nalgebra::{Matrix3, UnitQuaternion};

use crate::datafile::PathPoint;
use crate::kinematics::{Chain, JointVector};

use super::path_mode::{await_head, halt, publish_stopped, JointPoint, LiveCheck, PathDone, PathIo, PathStop, Sent};
use super::path_mode::{SendError, POLL_S};
use super::position;
use super::session::LogLevel;
use super::supervisor::DriverFeedback;

/// `~position_mode_tolerance_rad`: a point counts as reached within this on every joint.
pub const DEFAULT_POSITION_TOLERANCE_RAD: f64 = 0.001;
/// `~position_mode_timeout_s`: a point must be reached this long after its move's duration.
pub const DEFAULT_POSITION_TIMEOUT_S: f64 = 20.0;

/// What a position-mode run needs besides the driver.
pub struct PositionRun<'a> {
    pub chain: &'a Chain,
    /// The data file's points (positions, planned Δt, the rpy of a line that has them).
    pub points: &'a [PathPoint],
    /// The held tool orientation R_d (base frame).
    pub rotation_desired: &'a Matrix3<f64>,
    /// Each point with its own orientation (the data file's rpy) instead of the held one.
    pub per_point_orientation: bool,
    /// The joints' speed limits in force (rad/s: the URDF's times `~velocity_limit_fraction`).
    pub velocity_limits_rad_s: JointVector,
    /// The joints' acceleration limits (rad/s², `~max_accel_rad_s2`: the limiter's).
    pub accel_limits_rad_s2: JointVector,
    /// The start tolerance of the driver (rad: motoman_driver's, see [`position::move_start`]).
    pub start_tolerance_rad: f64,
    /// `~position_mode_tolerance_rad`, `~position_mode_timeout_s`, `~stale_state_timeout_s`.
    pub tolerance_rad: f64,
    pub timeout_s: f64,
    pub stale_state_s: f64,
}

/// One move: where it starts, where it goes, how long it takes.
struct Move {
    point: usize,
    q_start: JointVector,
    q_goal: JointVector,
    rotation: Matrix3<f64>,
    duration_s: f64,
}

impl PositionRun<'_> {
    /// Runs the points in order (each awaited); every stop is published and logged.
    pub fn run(&self, io: &mut impl PathIo, mut live: LiveCheck) -> Result<PathDone, PathStop> {
        let started_s = io.now_s();
        // The last point sent and reached: the controller's commanded position.
        let mut last_sent: Option<JointVector> = None;
        let Some(mut seed) = io.feedback(|f| f.joint.map(|j| j.q)) else {
            return Err(halt(io, PathStop::NoJointStates, false));
        };
        for i in 0..self.points.len() {
            let Some(mv) = self.next_move(io, i, &mut seed, last_sent)? else { continue };
            if let Err(c) = live.check(io, &[mv.q_start, mv.q_goal]) {
                let p = self.points[i].position_m;
                let why = format!("position mode: the move to path point {i} ({:.4}, {:.4}, {:.4}) would take the arm too close to a sphere: {c}; not sent", p.x, p.y, p.z);
                return Err(halt(io, PathStop::Collision(why), false));
            }
            self.send(io, &mv, last_sent.is_some())?;
            last_sent = Some(mv.q_goal);
            self.await_move(io, &mv, &mut live)?;
        }
        let total_s = io.now_s() - started_s;
        let planned_s: f64 = self.points.iter().rev().skip(1).map(|p| p.dt_s).sum();
        let n = self.points.len();
        io.log(
            LogLevel::Info,
            format_args!(
                "position mode: {n} points in {total_s:.2} s (planned {planned_s:.2} s, {:.2} s per point)",
                total_s / n.max(1) as f64
            ),
        );
        let done = PathDone::Position { points: n, total_s, planned_s };
        publish_stopped(io, super::status::StatusCode::Done, done.message());
        Ok(done)
    }

    /// The move to point `i` from where the controller's command stands, or None when the arm
    /// is there already (the path's first point, typically).
    fn next_move(
        &self,
        io: &mut impl PathIo,
        i: usize,
        seed: &mut JointVector,
        last_sent: Option<JointVector>,
    ) -> Result<Option<Move>, PathStop> {
        let point = &self.points[i];
        // The point's own orientation (the data file's rpy) when the reference tracks them.
        let rotation = match point.rpy_rad.filter(|_| self.per_point_orientation) {
            Some(a) => *UnitQuaternion::from_euler_angles(a.x, a.y, a.z).to_rotation_matrix().matrix(),
            None => *self.rotation_desired,
        };
        let q_goal = match position::point_configuration(self.chain, &point.position_m, &rotation, seed) {
            Ok(q) => q,
            Err(e) => {
                let stop = PathStop::IkFailed { point: i, position_m: point.position_m, error: e };
                return Err(halt(io, stop, last_sent.is_some()));
            }
        };
        *seed = q_goal;
        let at = |f: &DriverFeedback| f.joint.map(|j| j.q).zip(f.start_position());
        let Some((q_measured, q_rest)) = io.feedback(at) else {
            return Err(halt(io, PathStop::NoJointStates, last_sent.is_some()));
        };
        if (q_goal - q_measured).amax() < self.tolerance_rad {
            return Ok(None);
        }
        // The trajectory must start where the controller's command stands (MotoROS: 30 pulses,
        // else 3011); the driver checks it against the feedback (position::move_start).
        let q_start = position::move_start(last_sent, &q_measured, &q_rest, self.start_tolerance_rad);
        // The planned Δt, or longer if a joint would exceed its velocity limit.
        let planned = (i > 0).then(|| self.points[i - 1].dt_s);
        let duration_s = position::move_duration_s(
            planned,
            &q_start,
            &q_goal,
            &self.velocity_limits_rad_s,
            &self.accel_limits_rad_s2,
        );
        Ok(Some(Move { point: i, q_start, q_goal, rotation, duration_s }))
    }

    fn send(&self, io: &mut impl PathIo, mv: &Move, moving: bool) -> Result<(), PathStop> {
        let points = [
            JointPoint { time_s: 0.0, q_rad: mv.q_start, qdot_rad_s: JointVector::zeros() },
            JointPoint { time_s: mv.duration_s, q_rad: mv.q_goal, qdot_rad_s: JointVector::zeros() },
        ];
        let sent = Sent::Point(mv.point);
        match io.send_path(&points) {
            Ok(()) => Ok(()),
            Err(SendError::Refused { code }) => Err(halt(io, PathStop::Refused { sent, code }, moving)),
            Err(SendError::Failed(error)) => Err(halt(io, PathStop::SendFailed { sent, error }, moving)),
        }
    }

    /// Await: the arm at the point and no longer in motion (`position::move_settled`).
    fn await_move(&self, io: &mut impl PathIo, mv: &Move, live: &mut LiveCheck) -> Result<(), PathStop> {
        let sent_s = io.now_s();
        let goal_m = self.points[mv.point].position_m;
        let limit_s = self.timeout_s + mv.duration_s;
        loop {
            let (j, status) = await_head(io, self.stale_state_s, true)?;
            if let Some(why) = live.blocks(io, || vec![j.q, mv.q_goal]) {
                let why = format!("position mode: the move to path point {}: {why}", mv.point);
                return Err(halt(io, PathStop::Collision(why), true));
            }
            let pose = self.chain.forward(&j.q);
            io.poses(j.stamp_s, (&goal_m, &mv.rotation), (&pose.translation.vector, pose.rotation.matrix()));
            // Done: the move's time has passed, and a robot_status received since then says
            // the arm is at rest at the point (robot_status lags the motion start).
            let elapsed_s = io.now_s() - sent_s;
            let at_rest_since = status.filter(|s| !s.in_motion).map(|s| s.received_s);
            let tol = self.tolerance_rad;
            if position::move_settled(elapsed_s, mv.duration_s, &j.q, &mv.q_goal, tol, sent_s, at_rest_since) {
                return Ok(());
            }
            if elapsed_s > limit_s {
                return Err(halt(io, PathStop::PointTimeout { point: mv.point, limit_s }, true));
            }
            io.sleep_s(POLL_S);
        }
    }
}
