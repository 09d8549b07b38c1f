//! MOTOMAN_MOTION_CTRL (§3.1): motion-ready and queue checks, STOP_MOTION, the servos, alarm
//! reset, START_TRAJ_MODE (at once or deferred) and STOP_TRAJ_MODE / DISCONNECT.

use super::motion::{motion_reply, Handled};
use super::Firmware;
use crate::motoros::wire::simple_message::{CommType, Command, Message, MotionCtrl, MotionReply, ResultCode};

/// What a start in progress answers when it ends.
#[derive(Clone, Copy, Debug)]
pub(super) enum StartReply {
    /// START_TRAJ_MODE: SUCCESS or NOT_READY as the controller then is.
    TrajMode(MotionCtrl),
    /// A sequence 0 that woke the servos from energy saving ([`super::eco`]): its own reply.
    Point(Message),
}

/// A START_TRAJ_MODE in progress (§3.1 steps 8-9: INIT_ROS started, motion-ready awaited).
#[derive(Clone, Copy, Debug)]
pub(super) struct Starting {
    pub(super) ready_at_s: f64,
    /// The motion connection whose handler is busy with it.
    pub(super) connection: u64,
    /// What answers when it ends.
    pub(super) reply: StartReply,
    /// The request's comm_type (3: processed, not answered; §1.4).
    pub(super) comm_type: i32,
    /// Something stopped the job meanwhile (E-stop, alarm, ...): INIT_ROS does not reach its WAIT.
    pub(super) job_stopped: bool,
    /// False once the connection that asked is gone: the reply is not sent.
    pub(super) reply_wanted: bool,
}

impl Firmware {
    /// MOTOMAN_MOTION_CTRL (§3.1); the reply echoes group, sequence and command (1.9.11+, §2.5).
    pub(super) fn motion_ctrl(&mut self, c: &MotionCtrl) -> Handled {
        use ResultCode as R;
        let ok = |b: bool| if b { (R::SUCCESS, 0) } else { (R::FAILURE, 0) };
        let (result, subcode) = match c.command {
            Command::CHECK_MOTION_READY => match self.not_ready_subcode() {
                None => (R::SUCCESS, 0),
                Some(s) => (R::FAILURE, s),
            },
            Command::CHECK_QUEUE_CNT => {
                if c.robot_id == 0 {
                    (R::SUCCESS, self.queue_count() as i32)
                } else {
                    self.external_queue_count(c.robot_id)
                }
            }
            Command::STOP_MOTION => {
                self.clear_queue();
                (R::SUCCESS, 0)
            }
            Command::START_SERVOS => ok(self.start_servos()),
            Command::STOP_SERVOS => {
                self.stop_job();
                self.servo_on = false;
                self.end_energy_saving();
                (R::SUCCESS, 0)
            }
            Command::RESET_ALARM => {
                self.alarm = None;
                self.error = false;
                (R::SUCCESS, 0)
            }
            Command::START_TRAJ_MODE => {
                if let Some(ready_at_s) = self.start_traj_mode(c) {
                    return Handled::Deferred(ready_at_s);
                }
                self.start_traj_mode_result()
            }
            Command::STOP_TRAJ_MODE | Command::DISCONNECT => {
                if self.stop_traj_mode() {
                    if c.command == Command::DISCONNECT {
                        return Handled::Close;
                    }
                    (R::SUCCESS, 0)
                } else {
                    (R::FAILURE, 0)
                }
            }
            _ => return Handled::Stale(*c),
        };
        Handled::Reply(motion_reply(MotionReply::new(c.robot_id, c.sequence, c.command.0, result, subcode)))
    }

    /// START_SERVOS: servo on, unless an E-stop, an alarm or TEACH prevents it.
    fn start_servos(&mut self) -> bool {
        if !self.estop && self.alarm.is_none() && self.play {
            self.servo_on = true;
            self.end_energy_saving();
        }
        self.servo_on
    }

    /// START_TRAJ_MODE, the steps of §3.1 (`Ros_MotionServer_StartTrajMode`). Some(time) when
    /// the reply is due later (steps 8-9 take [`FirmwareConfig::start_traj_mode_s`](super::FirmwareConfig::start_traj_mode_s)); None when
    /// it is due now ([`Firmware::start_traj_mode_result`]).
    fn start_traj_mode(&mut self, request: &MotionCtrl) -> Option<f64> {
        // A refused increment's flag is reset first (`bMpIncMoveError = FALSE`), so a
        // controller whose INIT_ROS still waits answers SUCCESS at once.
        self.inc_move_error = None;
        // 1-2: already in the proper mode: SUCCESS at once.
        if self.motion_ready() {
            return None;
        }
        // 3: INIT_ROS is the only job here, so "operating but not ready" cannot happen.
        // 4: conditions that need the operator: NOT_READY at once.
        if self.estop || self.hold || !self.remote {
            return None;
        }
        // 5: cancel the error, reset the alarm.
        self.error = false;
        self.alarm = None;
        // 6: servo on (fails in TEACH: the job cannot be started from remote either).
        if !self.start_servos() {
            return None;
        }
        // 7: empty the queue and latch the commanded position.
        self.clear_queue();
        // 8-9: start INIT_ROS (a missing job fails to start) and wait for motion-ready.
        if self.config.start_traj_mode_s > 0.0 {
            let ready_at_s = self.t_s + self.config.start_traj_mode_s;
            self.starting = Some(Starting {
                ready_at_s,
                connection: self.connection_id,
                reply: StartReply::TrajMode(*request),
                comm_type: CommType::ServiceRequest as i32,
                job_stopped: false,
                reply_wanted: true,
            });
            return Some(ready_at_s);
        }
        self.init_ros = self.init_ros_job;
        None
    }

    /// START_TRAJ_MODE's reply: SUCCESS when motion-ready, else NOT_READY and the subcode.
    fn start_traj_mode_result(&self) -> (ResultCode, i32) {
        match self.not_ready_subcode() {
            None => (ResultCode::SUCCESS, 0),
            Some(sub) => (ResultCode::NOT_READY, sub),
        }
    }

    /// The end of a deferred START_TRAJ_MODE: INIT_ROS at its WAIT unless the job is missing
    /// or something stopped it meanwhile; the reply kept for [`Firmware::motion_deferred`].
    pub(super) fn finish_start_traj_mode(&mut self) {
        let Some(s) = self.starting.take() else { return };
        if self.init_ros_job && !s.job_stopped {
            self.init_ros = true;
        }
        self.end_energy_saving();
        let reply = match s.reply {
            StartReply::TrajMode(c) => {
                let (result, subcode) = self.start_traj_mode_result();
                motion_reply(MotionReply::new(c.robot_id, c.sequence, c.command.0, result, subcode))
            }
            StartReply::Point(reply) => reply,
        };
        self.last_reply = Some(reply);
        if s.reply_wanted {
            self.deferred = Some(self.outgoing(reply, s.comm_type));
        }
    }

    /// STOP_TRAJ_MODE: FAILURE while the queue holds data, else STOP_MOTION and set OT#890,
    /// which lets INIT_ROS pass its WAIT and end (§3.1).
    fn stop_traj_mode(&mut self) -> bool {
        if self.queue_has_data() {
            return false;
        }
        self.clear_queue();
        self.init_ros = false;
        true
    }
}
