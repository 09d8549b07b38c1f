//! `joint_command`: point streaming with the ROS-side rules of the point-streaming patch
//! (motoman PR #215): one point, checked (joint names, all six values or none, finite, within
//! the limits), then the start of a stream or queued.

use super::{Driver, Outcome, Route};
use crate::kinematics::{JointVector, DOF};
use crate::motoros::driver::streaming::StreamState;
use crate::motoros::driver::trajectory::{
    check_segment, joint_order, limit_violation, reorder, JointPoint, Trajectory, TrajectoryPoint,
};

impl Driver {
    /// One `joint_command` message (point streaming: exactly one point, or none to stop).
    pub fn joint_command(&self, now_s: f64, traj: &Trajectory) -> Outcome {
        if traj.points.is_empty() {
            let streaming = self.state().route == Route::Stream;
            return if streaming {
                self.stop_motion(now_s);
                Outcome::Accepted("empty joint_command: point streaming stopped".into())
            } else {
                Outcome::Accepted("empty joint_command while not streaming: nothing to stop".into())
            };
        }
        if traj.points.len() != 1 {
            return Outcome::Rejected(format!(
                "joint_command must carry exactly one point (got {}); use joint_path_command for trajectories",
                traj.points.len()
            ));
        }
        let order = match joint_order(&traj.joint_names, &self.config.joint_names) {
            Ok(o) => o,
            Err(e) => return Outcome::Rejected(e.to_string()),
        };
        if self.state().route == Route::Path {
            self.stop_motion(now_s);
            return Outcome::Stopped("Trajectory splicing not yet implemented, stopping current motion.".into());
        }
        let raw = &traj.points[0];
        let point = match stream_point(raw, &order) {
            Ok(p) => p,
            Err(refused) => return refused,
        };
        self.ensure_connected(now_s);
        if let Some(e) = limit_violation(&point.q, &self.config.limits).filter(|_| !raw.positions.is_empty()) {
            let streaming = self.state().route == Route::Stream;
            if streaming {
                self.stop_motion(now_s);
                return Outcome::Stopped(format!("{e}; streaming stopped"));
            }
            return Outcome::Rejected(e.to_string());
        }
        self.stream(now_s, point)
    }

    /// A checked `joint_command` point into the PR #215 state machine: the start of a stream
    /// (connected, zero velocity) when IDLE, else queued (a full queue or a bad time stops).
    fn stream(&self, now_s: f64, point: JointPoint) -> Outcome {
        let mut s = self.state();
        s.streamer.check_timeout(now_s);
        let idle = s.route != Route::Stream || s.streamer.state() == StreamState::Idle;
        if idle {
            if !s.link_up {
                let why = s.last_link_error.clone().unwrap_or_else(|| "not connected yet".into());
                return Outcome::Rejected(format!("no connection to the controller at {}: {why}", self.peer));
            }
            if point.qd.iter().any(|v| v.abs() > self.config.stream_start_velocity_tolerance_rad_s) {
                return Outcome::Rejected("Starting joint point must contain zero velocity".into());
            }
            Self::clear_routes(&mut s);
            s.route = Route::Stream;
            s.streamer.start(now_s, &point);
            s.stream_start = Some(point);
            s.sequence = 0;
            return Outcome::Accepted(format!(
                "point streaming started at time_from_start {} s",
                point.time_from_start_s
            ));
        }
        // The motion to this point as the controller would play it: refused before it is sent.
        if let Some((index, from)) = s.streamer.last_point() {
            if let Err(e) = check_segment(index + 1, &from, &point, &self.config.limits) {
                s.streamer.stop();
                Self::clear_routes(&mut s);
                drop(s);
                let _ = self.stop_motion(now_s);
                return Outcome::Stopped(format!("{e}; streaming stopped"));
            }
        }
        match s.streamer.push(now_s, point) {
            Ok(()) => Outcome::Accepted(format!("point at time_from_start {} s queued", point.time_from_start_s)),
            Err(stop) => {
                Self::clear_routes(&mut s);
                drop(s);
                let _ = self.stop_motion(now_s);
                Outcome::Stopped(stop.to_string())
            }
        }
    }
}

/// A `joint_command` point in controller order, or the refusal: positions and velocities all
/// six or none, every given number finite. None is sent as such (its valid_fields bit clear,
/// as motoman_driver does) and MotoROS refuses it with 3015 (§4.2); inside the driver a missing
/// array is NaN ([`point_message`](super::point_message) clears the bit).
fn stream_point(raw: &TrajectoryPoint, order: &[usize; DOF]) -> Result<JointPoint, Outcome> {
    let given = |values: &[f64]| -> Option<JointVector> {
        if values.is_empty() {
            Some(JointVector::repeat(f64::NAN))
        } else {
            reorder(values, order)
        }
    };
    let (Some(q), Some(qd)) = (given(&raw.positions), given(&raw.velocities)) else {
        return Err(Outcome::Rejected(format!(
            "joint_command point needs {DOF} positions and {DOF} velocities (got {} and {})",
            raw.positions.len(),
            raw.velocities.len()
        )));
    };
    let finite_or_missing = |v: &JointVector, raw: &[f64]| raw.is_empty() || v.iter().all(|x| x.is_finite());
    if !(finite_or_missing(&q, &raw.positions)
        && finite_or_missing(&qd, &raw.velocities)
        && raw.time_from_start_s.is_finite())
    {
        return Err(Outcome::Rejected(
            "joint_command point: a position, velocity or time is not a finite number".into(),
        ));
    }
    Ok(JointPoint { q, qd, time_from_start_s: raw.time_from_start_s })
}
