//! `joint_path_command`: motoman_driver's validation of a whole trajectory against fresh
//! feedback, CHECK_MOTION_READY, then its points queued for the sender.

use super::{Driver, Outcome, Route};
use crate::motoros::driver::trajectory::{validate_path, Trajectory};
use crate::motoros::wire::simple_message::{not_ready, Command, ResultCode};

impl Driver {
    /// A whole trajectory (`joint_path_command` topic or service; the service answers
    /// SUCCESS exactly when this is accepted).
    pub fn joint_path_command(&self, now_s: f64, traj: &Trajectory) -> Outcome {
        if traj.points.is_empty() {
            let moving = self.state().route != Route::Idle;
            if moving {
                self.stop_motion(now_s);
                return Outcome::Accepted("Empty trajectory received, canceling current trajectory".into());
            }
            return Outcome::Accepted("Empty trajectory received while idle: nothing to cancel".into());
        }
        if self.state().route != Route::Idle {
            self.stop_motion(now_s);
            return Outcome::Stopped("Trajectory splicing not yet implemented, stopping current motion.".into());
        }
        let (current, age_s) = match self.state().feedback {
            Some((q, t)) => (q, now_s - t),
            None => return Outcome::Rejected("Validation failed: no joint feedback received yet".into()),
        };
        if age_s > self.config.max_state_age_s {
            return Outcome::Rejected(format!(
                "Validation failed: current robot position is {age_s:.2} s old (more than {} s)",
                self.config.max_state_age_s
            ));
        }
        let points = match validate_path(
            traj,
            &self.config.joint_names,
            &self.config.limits,
            &current,
            self.config.path_start_tolerance_rad,
        ) {
            Ok(p) => p,
            Err(e) => return Outcome::Rejected(e.to_string()),
        };
        // Right after robot_enable the sender's wait for a stable motion-ready checks instead
        // (a check now may fall into INIT_ROS' OT#889 pulse, [`super::settle`]).
        let settling = self.state().settle.is_some();
        match self.control(
            now_s,
            Command::CHECK_MOTION_READY,
            "CHECK_MOTION_READY",
            self.config.control_reply_timeout_s,
        ) {
            Ok(r) if r.result == ResultCode::SUCCESS => {}
            Ok(r) if settling && r.subcode == not_ready::WAITING_ROS => {}
            Ok(r) => {
                return Outcome::Rejected(format!(
                    "Robot is not ready for motion (CHECK_MOTION_READY answered {}): call robot_enable",
                    r.describe()
                ))
            }
            Err(e) => return Outcome::Rejected(e),
        }
        let mut s = self.state();
        Self::clear_routes(&mut s);
        s.route = Route::Path;
        s.path_serial += 1;
        s.path = points.into();
        s.path_not_before_s = now_s + self.config.path_start_delay_s;
        s.sequence = 0;
        Outcome::Accepted(format!("trajectory of {} points started", s.path.len()))
    }
}
