//! The INIT_ROS job and OT#889 (`IO_FEEDBACK_WAITING_MP_INCMOVE`, address 11120), as MotoROS
//! 1.9.12 reads them:
//! - INIT_ROS (`Inform/.../single_arm/INIT_ROS.JBI`): `DOUT OT#(890) OFF`, `DOUT OT#(889) OFF`,
//!   `TIMER T=0.05`, `DOUT OT#(889) ON`, `WAIT OT#(890)=ON`, `DOUT OT#(890) OFF`, `END`. It never
//!   turns OT#889 off at its end: after STOP_TRAJ_MODE (OT#890, MotionServer.c ~1083), an E-stop
//!   or an alarm, OT#889 stays on. Only power-up clears it (Controller.c ~111).
//! - `bRobotJobReady` follows OT#889's edges, not its level (Controller.c
//!   `Ros_Controller_StatusUpdate`, ~756-766): TRUE on a rising edge, FALSE on a falling edge,
//!   which also empties the queues (`Ros_MotionServer_ClearQ_All`). Motion-ready needs it with
//!   "operating" (`Ros_Controller_IsMotionReady` ~526-533); the subcode is 5008 while no job
//!   runs, 5009 while OT#889 is off (`Ros_Controller_GetNotReadySubcode` ~605-615).
//! - START_TRAJ_MODE polls motion-ready right after `mpStartJob` (MotionServer.c ~1034-1051). On a
//!   re-enable `bRobotJobReady` is still TRUE from the last run, so the first poll that sees
//!   "operating" answers SUCCESS before the job's first instructions pulse OT#889: the falling
//!   edge then empties the queue and motion is not ready (5009, CHECK_MOTION_READY FALSE) for
//!   the job's 50 ms timer. The first enable after power-up waits for the rising edge instead.
//!
//! The pulse's start after the job's ([`FirmwareConfig::init_ros_pulse_delay_s`]) is the
//! emulator's (the job's first two instructions); its 50 ms is the job's ([`INIT_ROS_TIMER_S`]).

use super::Firmware;

/// How long INIT_ROS holds OT#889 off (s): its `TIMER T=0.05` (INIT_ROS.JBI).
pub const INIT_ROS_TIMER_S: f64 = 0.05;
/// From INIT_ROS' start to its `DOUT OT#(889) OFF` in `motoros_sim` (s,
/// `--init-ros-pulse-delay-s`): the job's first two instructions, a few interpreter cycles.
pub const CONTROLLER_INIT_ROS_PULSE_DELAY_S: f64 = 0.02;

/// INIT_ROS' OT#889 pulse under way: the falling edge (None once passed) and the rising edge (s).
#[derive(Clone, Copy, Debug)]
pub(super) struct Pulse {
    pub(super) off_at_s: Option<f64>,
    pub(super) on_at_s: f64,
}

impl Firmware {
    /// OT#889 (11120): INIT_ROS is at (or has passed) its WAIT.
    pub fn ot889(&self) -> bool {
        self.ot889
    }

    /// `bRobotJobReady`: set by OT#889's rising edge, cleared by its falling edge.
    pub fn job_ready(&self) -> bool {
        self.job_ready
    }

    /// OT#889 written: an edge sets or clears `bRobotJobReady`; a falling edge empties the queue.
    pub(super) fn set_ot889(&mut self, on: bool) {
        if on == self.ot889 {
            return;
        }
        self.ot889 = on;
        self.job_ready = on;
        if !on {
            self.clear_queue();
        }
    }

    /// `mpStartJob(INIT_ROS)` succeeded (MotionServer.c ~1034): "operating" on; the job pulses
    /// OT#889 after [`FirmwareConfig::init_ros_pulse_delay_s`], or (None) OT#889 is on at once.
    pub(super) fn start_init_ros_job(&mut self) {
        self.init_ros = true;
        match self.config.init_ros_pulse_delay_s {
            None => self.set_ot889(true),
            Some(d) => {
                self.pulse = Some(Pulse { off_at_s: Some(self.t_s + d), on_at_s: self.t_s + d + INIT_ROS_TIMER_S })
            }
        }
    }

    /// INIT_ROS ends or halts: "operating" off, OT#889 left as it is. `to_end`: it runs on to
    /// its END (STOP_TRAJ_MODE's OT#890), so a pulse under way ends with OT#889 on.
    pub(super) fn end_init_ros_job(&mut self, to_end: bool) {
        self.init_ros = false;
        if let (true, Some(_)) = (to_end, self.pulse.take()) {
            self.set_ot889(true);
        }
    }

    /// The time of INIT_ROS' next OT#889 edge (s), if one is due.
    pub(super) fn next_pulse_edge_s(&self) -> Option<f64> {
        self.pulse.map(|p| p.off_at_s.unwrap_or(p.on_at_s))
    }

    /// The pulse's edges due by now.
    pub(super) fn fire_pulse_edges(&mut self) {
        let Some(mut p) = self.pulse else { return };
        if p.off_at_s.is_some_and(|t| t <= self.t_s) {
            p.off_at_s = None;
            self.pulse = Some(p);
            self.set_ot889(false);
        }
        if p.off_at_s.is_none() && p.on_at_s <= self.t_s {
            self.pulse = None;
            self.set_ot889(true);
        }
    }
}
