//! Controller status (§3.1, §3.4, §5): motion-ready and the NOT_READY subcodes, the queue,
//! `in_motion`, ROBOT_STATUS, and the state port's cycle.

use super::wire::to_wire;
use super::{Firmware, ReplyMode, StatusField};
use crate::kinematics::DOF;
use crate::motoros::wire::simple_message::{not_ready, valid_fields, JointFeedback, RobotStatus, WIRE_JOINTS};

impl Firmware {
    /// Motion-ready (§3.1): what CHECK_MOTION_READY and `motion_possible` report.
    pub fn motion_ready(&self) -> bool {
        self.not_ready_subcode().is_none()
    }

    /// The NOT_READY subcode, first match in §3.4's order; None when motion-ready.
    /// 5011 (PFL: collaborative robots only) and 5010 (STOP_MOTION is instantaneous here) never
    /// occur; 5012 after a refused increment (`bMpIncMoveError`, Controller.c
    /// `Ros_Controller_GetNotReadySubcode`, which `Ros_Controller_IsMotionReady` also checks);
    /// 5008 while INIT_ROS does not run, 5009 while it runs with OT#889 off (its pulse), 5010
    /// with OT#889 on but `bRobotJobReady` false (~605-615; [`super::init_ros`]).
    pub fn not_ready_subcode(&self) -> Option<i32> {
        use not_ready::*;
        let code = if self.alarm.is_some() {
            ALARM
        } else if self.error {
            ERROR
        } else if self.estop {
            ESTOP
        } else if !self.play {
            NOT_PLAY
        } else if !self.remote {
            NOT_REMOTE
        } else if !self.servo_on {
            SERVO_OFF
        } else if self.hold {
            HOLD
        } else if self.inc_move_error.is_some() {
            INC_MOVE_ERROR
        } else if !self.init_ros {
            NOT_STARTED
        } else if !self.ot889 {
            WAITING_ROS
        } else if !self.job_ready {
            SKILLSEND
        } else {
            return None;
        };
        Some(code)
    }

    /// True while the increment queue holds data (§4.2 STOP_TRAJ_MODE, §5 in_motion).
    pub fn queue_has_data(&self) -> bool {
        self.plant.is_busy()
    }

    /// CHECK_QUEUE_CNT's count: queue entries as MotoROS cuts them (the partial one included,
    /// [`crate::motoros::emulator::increments`]), 0..=`queue_increments` (§3.1).
    pub fn queue_count(&self) -> usize {
        self.plant.picked_up_entries().min(self.config.queue_increments)
    }

    /// True while a point waits to be decomposed (the next point gets BUSY; §4.4).
    pub fn point_pending(&self) -> bool {
        self.pending
    }

    /// `in_motion` (§5): the queue holds data, or some axis' feedback is more than 30 pulses
    /// ([`FirmwareConfig::start_tolerance_rad`](super::FirmwareConfig::start_tolerance_rad)) from its command.
    pub fn in_motion(&self) -> bool {
        let lag = (self.plant.q() - self.plant.commanded_q()).abs();
        self.queue_has_data() || (0..DOF).any(|j| lag[j] > self.config.start_tolerance_rad[j])
    }

    /// ROBOT_STATUS (§5) as of the last advance.
    pub fn robot_status(&self) -> RobotStatus {
        use crate::motoros::wire::simple_message::{robot_mode, tri_state::from_bool};
        RobotStatus {
            // Servo on and not in energy saving (Controller.c `Ros_Controller_IsServoOn`).
            drives_powered: from_bool(self.servo_on && !self.eco),
            e_stopped: from_bool(self.estop),
            error_code: self.alarm.unwrap_or(0),
            in_error: from_bool(self.alarm.is_some()),
            in_motion: from_bool(self.in_motion()),
            mode: if self.play { robot_mode::AUTO } else { robot_mode::MANUAL },
            motion_possible: from_bool(self.motion_ready()),
        }
    }

    pub fn servo_on(&self) -> bool {
        self.servo_on
    }
    pub fn alarm_code(&self) -> Option<i32> {
        self.alarm
    }
    /// INIT_ROS is running (at its WAIT): trajectory mode is on.
    pub fn trajectory_mode(&self) -> bool {
        self.init_ros
    }
    /// A motion connection exists (increments are fed to the arm).
    pub fn motion_connected(&self) -> bool {
        self.motion_connected
    }
    /// A START_TRAJ_MODE is in progress (the motion port is busy with it).
    pub fn start_in_progress(&self) -> bool {
        self.starting.is_some()
    }
    pub fn init_ros_job(&self) -> bool {
        self.init_ros_job
    }
    pub fn reply_mode(&self) -> ReplyMode {
        self.reply_mode
    }
    /// The raw ROBOT_STATUS overrides in force: (field, value).
    pub fn wire_status(&self) -> Vec<(StatusField, i32)> {
        StatusField::ALL.iter().zip(&self.wire_status).filter_map(|(f, v)| v.map(|v| (*f, v))).collect()
    }

    // ----------------------------------------------------------------------------------------
    // state port

    /// One state cycle (§4.8): JOINT_FEEDBACK (§2.3: group 0, valid_fields 6, time 0, measured
    /// positions and velocities with the plant's noise, elements 6..9 and accelerations 0)
    /// and ROBOT_STATUS (§5). None while stale state is injected.
    pub fn state(&mut self, now_s: f64) -> Option<(JointFeedback, RobotStatus)> {
        self.advance(now_s);
        if self.t_s < self.stale_until_s {
            return None;
        }
        let (q, qd) = self.plant.measure();
        let q = q + self.feedback_offset_rad;
        let mut status = self.robot_status();
        for (field, value) in StatusField::ALL.iter().zip(self.wire_status) {
            if let Some(v) = value {
                *field.slot(&mut status) = v;
            }
        }
        let feedback = JointFeedback {
            robot_id: 0,
            valid_fields: valid_fields::POSITION | valid_fields::VELOCITY,
            time_s: 0.0,
            positions: to_wire(&q),
            velocities: to_wire(&qd),
            accelerations: [0.0; WIRE_JOINTS],
        };
        Some((feedback, status))
    }
}
