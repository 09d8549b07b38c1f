//! Fault injection and operator actions: E-stop, alarm, error, HOLD, REMOTE, PLAY, servo
//! power, feedback offset, stale state, hostile replies, raw ROBOT_STATUS fields, a missing
//! INIT_ROS job, the START_TRAJ_MODE time.

use super::config::{check_start_traj_mode_s, joint_array};
use super::{Firmware, ReplyMode, StartTrajModeError, StatusField};
use crate::kinematics::{JointVector, DOF};

/// A feedback offset [`Firmware::set_feedback_offset`] refuses (rad, joint order).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("feedback offset {offset_rad:?}: each must be finite and below 0.1 rad")]
pub struct FeedbackOffsetError {
    pub offset_rad: [f64; DOF],
}

impl Firmware {
    /// Press (true) or release (false) an E-stop. Pressing stops motion, switches the servos
    /// off and ends INIT_ROS; releasing leaves them off (START_TRAJ_MODE turns them on).
    pub fn set_estop(&mut self, now_s: f64, pressed: bool) {
        self.advance(now_s);
        if pressed {
            self.stop_job();
            self.servo_on = false;
        }
        self.estop = pressed;
    }

    /// Raise alarm `code`: motion stops, servos off, INIT_ROS ends, `in_error` 1 and
    /// `error_code` = code (§5). START_TRAJ_MODE or RESET_ALARM resets it.
    pub fn raise_alarm(&mut self, now_s: f64, code: i32) {
        self.advance(now_s);
        self.stop_job();
        self.servo_on = false;
        self.alarm = Some(code);
    }

    /// Set (true) or cancel an error (input 50014, NOT_READY 5002): the job stops; servos stay
    /// on. START_TRAJ_MODE or RESET_ALARM cancels it.
    pub fn set_error(&mut self, now_s: f64, on: bool) {
        self.advance(now_s);
        if on {
            self.stop_job();
        }
        self.error = on;
    }

    /// The controller refuses the next increment fed (`mpExRcsIncrementMove` fails for a
    /// reason of its own): the firmware stops and answers NOT_READY 5012 until START_TRAJ_MODE.
    pub fn reject_next_increment(&mut self, now_s: f64) {
        self.advance(now_s);
        self.plant.reject_next_increment();
    }

    /// The pendant's HOLD: holding stops motion and the job (it must be started again).
    pub fn set_hold(&mut self, now_s: f64, on: bool) {
        self.advance(now_s);
        if on {
            self.stop_job();
        }
        self.hold = on;
    }

    /// The REMOTE key: leaving REMOTE empties the queues (§4.6) and ends INIT_ROS.
    pub fn set_remote(&mut self, now_s: f64, on: bool) {
        self.advance(now_s);
        if !on {
            self.stop_job();
        }
        self.remote = on;
    }

    /// PLAY (true) or TEACH: leaving PLAY empties the queues (§4.6) and stops the job.
    pub fn set_play(&mut self, now_s: f64, on: bool) {
        self.advance(now_s);
        if !on {
            self.stop_job();
        }
        self.play = on;
    }

    /// Servo power from outside (the pendant). On fails while an E-stop is pressed; off stops
    /// motion and the job.
    pub fn set_servo_power(&mut self, now_s: f64, on: bool) {
        self.advance(now_s);
        if on {
            self.servo_on = !self.estop;
        } else {
            self.stop_job();
            self.servo_on = false;
        }
        self.end_energy_saving();
    }

    /// Fault injection: publish feedback positions off the true (commanded, at rest) position
    /// by `offset_rad` (non-finite values refused). A start point computed from such feedback
    /// is what MotoROS answers with INVALID 3011.
    pub fn set_feedback_offset(&mut self, offset_rad: JointVector) -> Result<(), FeedbackOffsetError> {
        if offset_rad.iter().any(|x| !(x.is_finite() && x.abs() < 0.1)) {
            return Err(FeedbackOffsetError { offset_rad: joint_array(&offset_rad) });
        }
        self.feedback_offset_rad = offset_rad;
        Ok(())
    }

    /// Publish no state for `duration_s` from now ([`Firmware::state`] gives None).
    pub fn inject_stale_state(&mut self, now_s: f64, duration_s: f64) {
        self.advance(now_s);
        if duration_s.is_finite() && duration_s > 0.0 {
            self.stale_until_s = self.t_s + duration_s;
        }
    }

    /// Fault injection: from now on each motion-port reply is sent normally, with a bad header,
    /// or not at all ([`ReplyMode`]); the requests are processed as always.
    pub fn set_reply_mode(&mut self, mode: ReplyMode) {
        self.reply_mode = mode;
    }

    /// Fault injection: send `value` (any int32, e.g. 7 or -1) for `field` of every ROBOT_STATUS
    /// on the state port instead of the real value; None: the real value again. The firmware's
    /// own status ([`Firmware::robot_status`]) is unchanged.
    pub fn set_wire_status(&mut self, field: StatusField, value: Option<i32>) {
        if let Some(i) = StatusField::ALL.iter().position(|f| *f == field) {
            self.wire_status[i] = value;
        }
    }

    /// Every raw ROBOT_STATUS override removed.
    pub fn clear_wire_status(&mut self) {
        self.wire_status = [None; 7];
    }

    /// The INIT_ROS job present (true, as installed with MotoROS) or missing: a later
    /// START_TRAJ_MODE still switches the servos on but cannot start the job and answers
    /// NOT_READY 5008 (`mpStartJob` fails; §3.1 step 8). An INIT_ROS already running is not
    /// affected.
    pub fn set_init_ros_job(&mut self, present: bool) {
        self.init_ros_job = present;
    }

    /// How long a later START_TRAJ_MODE takes (s, 0..=60); Err names the range.
    pub fn set_start_traj_mode_s(&mut self, s: f64) -> Result<(), StartTrajModeError> {
        check_start_traj_mode_s(s)?;
        self.config.start_traj_mode_s = s;
        Ok(())
    }
}
