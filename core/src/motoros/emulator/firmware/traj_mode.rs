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

/// A START_TRAJ_MODE in progress (§3.1 steps 6-9: servo on, INIT_ROS started, motion-ready
/// awaited), each phase at its time (s; None once passed).
#[derive(Clone, Copy, Debug)]
pub(super) struct Starting {
    /// The servos come on (`mpSetServoPower`, MotionServer.c ~984; its wait ~989).
    pub(super) servo_at_s: Option<f64>,
    /// INIT_ROS starts (`mpStartJob` ~1034); None also when the job is missing.
    pub(super) job_at_s: Option<f64>,
    /// The reply (the motion-ready poll ~1042 succeeds, or gives up).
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

impl Starting {
    /// The next phase's time (s).
    pub(super) fn next_phase_s(&self) -> f64 {
        self.servo_at_s.or(self.job_at_s).unwrap_or(self.ready_at_s).min(self.ready_at_s)
    }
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

    /// START_TRAJ_MODE, the steps of §3.1 (MotionServer.c `Ros_MotionServer_StartTrajMode`,
    /// ~893-1058). Some(time) when the reply is due later, None when it is due now
    /// ([`Firmware::start_traj_mode_result`]). Of the source's four 5 s waits (alarm reset ~951,
    /// energy saving off ~2133 inside `Ros_MotionServer_DisableEcoMode`, servo on ~989,
    /// motion-ready ~1042) the emulator times two ([`Firmware::start_phases`]): the alarm reset
    /// is instant, and energy saving leaves motion-ready true (step 2 answers first).
    fn start_traj_mode(&mut self, request: &MotionCtrl) -> Option<f64> {
        // A refused increment's flag is reset first (`bMpIncMoveError = FALSE`), so a
        // controller whose INIT_ROS still waits answers SUCCESS at once.
        self.inc_move_error = None;
        // 1-2: already in the proper mode: SUCCESS at once (~915).
        if self.motion_ready() {
            return None;
        }
        // 3: INIT_ROS is the only job here, so "operating but not ready" cannot happen (~920).
        // 4: conditions that need the operator: NOT_READY at once (~924-927).
        if self.estop || self.hold || !self.remote {
            return None;
        }
        // 5: cancel the error, reset the alarm (~931-965).
        self.error = false;
        self.alarm = None;
        // 6: in TEACH neither the servos nor the job start from remote: NOT_READY 5004.
        if !self.play {
            return None;
        }
        // 7: empty the queue and latch the commanded position (~1019-1027).
        self.clear_queue();
        let (servo_at_s, job_at_s, ready_at_s) = self.start_phases();
        if ready_at_s <= self.t_s {
            self.start_servos();
            if job_at_s.is_some() {
                self.start_init_ros_job();
            }
            return None;
        }
        self.starting = Some(Starting {
            servo_at_s,
            job_at_s,
            ready_at_s,
            connection: self.connection_id,
            reply: StartReply::TrajMode(*request),
            comm_type: CommType::ServiceRequest as i32,
            job_stopped: false,
            reply_wanted: true,
        });
        self.fire_start_phases();
        Some(ready_at_s)
    }

    /// START_TRAJ_MODE's phase times (s): (servo on, INIT_ROS start, reply). The servos
    /// take the first half of [`FirmwareConfig::start_traj_mode_s`](super::FirmwareConfig::start_traj_mode_s)
    /// when off (5006 meanwhile), INIT_ROS starts at its end (5008 before). A missing job
    /// answers right after the servo on (`mpStartJob` fails, ~1035-1039: `goto updateStatus`).
    /// Else the reply comes when motion-ready: at the job's start when `bRobotJobReady` is still
    /// set from an earlier run (the pulse follows the reply), else after OT#889's rising edge.
    fn start_phases(&self) -> (Option<f64>, Option<f64>, f64) {
        let t0 = self.t_s;
        let d = self.config.start_traj_mode_s;
        let servo_at_s = if self.servo_on { t0 } else { t0 + d / 2.0 };
        if !self.init_ros_job {
            return (Some(servo_at_s), None, servo_at_s);
        }
        let job_at_s = t0 + d;
        let ready_at_s = match self.config.init_ros_pulse_delay_s {
            Some(delay) if !self.job_ready => job_at_s + delay + super::INIT_ROS_TIMER_S,
            _ => job_at_s,
        };
        (Some(servo_at_s), Some(job_at_s), ready_at_s)
    }

    /// The phases of the START_TRAJ_MODE under way that are due: the servos on, INIT_ROS
    /// started (unless something stopped the job meanwhile).
    pub(super) fn fire_start_phases(&mut self) {
        let Some(mut s) = self.starting else { return };
        if s.servo_at_s.is_some_and(|t| t <= self.t_s) {
            s.servo_at_s = None;
            if !self.start_servos() {
                s.job_stopped = true;
            }
        }
        if s.servo_at_s.is_none() && s.job_at_s.is_some_and(|t| t <= self.t_s) {
            s.job_at_s = None;
            if !s.job_stopped {
                self.starting = Some(s);
                self.start_init_ros_job();
                return;
            }
        }
        self.starting = Some(s);
    }

    /// START_TRAJ_MODE's reply: SUCCESS when motion-ready, else NOT_READY and the subcode.
    fn start_traj_mode_result(&self) -> (ResultCode, i32) {
        match self.not_ready_subcode() {
            None => (ResultCode::SUCCESS, 0),
            Some(sub) => (ResultCode::NOT_READY, sub),
        }
    }

    /// The end of a deferred START_TRAJ_MODE, when due: its reply as the controller then is,
    /// kept for [`Firmware::motion_deferred`].
    pub(super) fn finish_start_traj_mode_if_due(&mut self) {
        let Some(s) = self.starting.filter(|s| s.ready_at_s <= self.t_s) else { return };
        self.starting = None;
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
        self.end_init_ros_job(true);
        true
    }
}
