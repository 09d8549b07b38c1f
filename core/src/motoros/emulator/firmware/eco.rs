//! Energy saving (the YRC1000micro's energy-saving function, `IO_ROBOTSTATUS_INECOMODE`), as
//! MotoROS 1.9.12 sees it:
//! - entered after [`FirmwareConfig::energy_saving_s`](super::FirmwareConfig::energy_saving_s)
//!   of idle servos (arm still, nothing starting) or by [`Firmware::set_energy_saving`];
//! - ROBOT_STATUS `drives_powered` 0 (Controller.c `Ros_Controller_IsServoOn`, ~504-507: servo on
//!   and not in eco mode) while `motion_possible` stays 1 (`Ros_Controller_IsMotionReady`, ~520-532,
//!   does not look at the servos), so CHECK_MOTION_READY and START_TRAJ_MODE answer SUCCESS at
//!   once (MotionServer.c `Ros_MotionServer_StartTrajMode`: already in the proper mode);
//! - a trajectory's sequence 0 (JOINT_TRAJ_PT_FULL ~1146, JOINT_TRAJ_PT_FULL_EX ~570) runs
//!   `Ros_MotionServer_EnsureEcoModeIsDisabled` (~2226-2243): STOP_TRAJ_MODE, 100 ms,
//!   START_TRAJ_MODE (servos off and on again, `Ros_MotionServer_DisableEcoMode` ~2112), 100 ms,
//!   inside the point handler: the reply comes after
//!   [`FirmwareConfig::energy_saving_wake_s`](super::FirmwareConfig::energy_saving_wake_s), the
//!   motion port reads nothing meanwhile, and motion-ready is false (5008: INIT_ROS ended,
//!   restarted 100 ms before the reply, ~2241) until it ends;
//! - START_SERVOS, STOP_SERVOS and a START_TRAJ_MODE that turns the servos on end it
//!   (`Ros_MotionServer_ServoPower` ~786, `Ros_MotionServer_StartTrajMode` ~976).
//!
//! Not modelled: an increment of a point with sequence > 0 sent in energy saving (MotoROS
//! retries `mpExRcsIncrementMove` for 5 s, ~2028-2040); a client always sends sequence 0 first.

use super::traj_mode::{StartReply, Starting};

/// The pause after the START_TRAJ_MODE of a wake-up before the point's reply (s; MotionServer.c
/// `Ros_MotionServer_EnsureEcoModeIsDisabled`, `Ros_Sleep(100)` ~2241).
const ECO_SETTLE_S: f64 = 0.1;
use super::Firmware;
use crate::motoros::wire::simple_message::{CommType, Message};

impl Firmware {
    /// Energy saving is on: `drives_powered` 0 though the servos are on.
    pub fn energy_saving(&self) -> bool {
        self.eco
    }

    /// Operator / test action: energy saving on (only with the servos on, as the controller
    /// does) or off.
    pub fn set_energy_saving(&mut self, now_s: f64, on: bool) {
        self.advance(now_s);
        self.eco = on && self.servo_on;
        self.idle_since_s = self.t_s;
    }

    /// The servos were switched (START_SERVOS, STOP_SERVOS, START_TRAJ_MODE's servo on): the
    /// energy-saving state ends.
    pub(super) fn end_energy_saving(&mut self) {
        self.eco = false;
        self.idle_since_s = self.t_s;
    }

    /// The idle timer: restarted while the arm moves, the servos are off or a start is under
    /// way; energy saving once it reaches the configured time.
    pub(super) fn update_energy_saving(&mut self) {
        let busy = !self.servo_on || self.starting.is_some() || self.eco || self.in_motion();
        if busy {
            if !self.eco {
                self.idle_since_s = self.t_s;
            }
            return;
        }
        if let Some(s) = self.config.energy_saving_s {
            if self.t_s - self.idle_since_s >= s {
                self.eco = true;
            }
        }
    }

    /// A sequence 0 reached its handling: note that it must wake the servos first.
    pub(super) fn note_first_point(&mut self) {
        self.wake_requested = self.eco;
    }

    /// After a sequence 0's reply was built: when it found energy saving on, STOP_TRAJ_MODE and
    /// START_TRAJ_MODE run before it goes out; Some(time the reply is due).
    pub(super) fn wake_before_reply(&mut self, reply: Message) -> Option<f64> {
        if !std::mem::take(&mut self.wake_requested) {
            return None;
        }
        // STOP_TRAJ_MODE (the queue is empty before a sequence 0) then START_TRAJ_MODE.
        self.clear_queue();
        self.end_init_ros_job(true);
        let ready_at_s = self.t_s + self.config.energy_saving_wake_s;
        // INIT_ROS restarts 100 ms before the reply (~2241), so its OT#889 pulse (70 ms in
        // motoros_sim) passes before the reply goes out.
        let job_at_s = (ready_at_s - ECO_SETTLE_S).max(self.t_s);
        self.starting = Some(Starting {
            servo_at_s: None,
            job_at_s: Some(job_at_s).filter(|_| self.init_ros_job),
            ready_at_s,
            connection: self.connection_id,
            reply: StartReply::Point(reply),
            comm_type: CommType::ServiceRequest as i32,
            job_stopped: false,
            reply_wanted: true,
        });
        Some(ready_at_s)
    }
}
