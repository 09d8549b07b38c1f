//! # MotoROS 1.9.12 on a YRC1000micro (one control group, or the arm and an external axis), controller side, sans-IO
//!
//! What the controller does with each simple_message it receives on the motion port (50240) and
//! the I/O port (50242), and what it pushes on the state port (50241), over the simulated arm
//! ([`Plant`]). Rules and numbers are those of the fact sheet
//! `/work/shared/motoros-simple-message.md` (cited as "§n"). No sockets, no threads, no clock:
//! every call takes the time `now_s` (s, non-decreasing; an earlier or non-finite time counts as
//! the last one) and first advances the plant to it. Every wire input is untrusted: no input
//! panics.
//!
//! ## Model
//! - Controller status (§3.4, §5): servo power, E-stop, HOLD, REMOTE, PLAY, alarm (with its
//!   code), error, and the INIT_ROS job. `init_ros` true means INIT_ROS runs ("operating");
//!   motion-ready also needs `bRobotJobReady`, which OT#889's edges set and clear ([`init_ros`]:
//!   INIT_ROS pulses OT#889 and leaves it on). Whatever stops a job on a Yaskawa
//!   controller (E-stop, alarm, error, HOLD, servo off, leaving PLAY) also ends INIT_ROS here, so
//!   `START_TRAJ_MODE` is needed again. Leaving REMOTE ends it too (an inference: motion-ready
//!   needs REMOTE, and the queues are emptied, §4.6).
//! - The 200-entry queue (§4.3, §4.4, `Q_SIZE`) is the plant's queued motion, counted in entries
//!   as MotoROS cuts each segment ([`crate::motoros::emulator::increments`]: the partial entry at a
//!   segment's end included, so 7 entries a 25 ms point and 0.714 s of such points in a full
//!   queue; [`Plant::queued_entries`]). An accepted point k > 0 becomes a plant segment at once
//!   (from point k-1, lasting t_k - t_(k-1)), picked up on the first tick at or after its arrival
//!   (`Ros_MotionServer_AddToIncQueueProcess` polls once a period) and stays "pending" (the next
//!   point gets BUSY) until it is picked up and the queue with it holds at most `Q_SIZE`
//!   entries, i.e. until MotoROS would have put the point's last entry into the queue
//!   (`Ros_MotionServer_AddPulseIncPointToQ` blocks while the queue is full).
//! - `STOP_MOTION`, alarms etc. empty the queue at once ([`Plant::stop`]): MotoROS makes no ramp
//!   (§4.6). The increments already handed to `mpExRcsIncrementMove` play out: the controller's
//!   dead time (`transport_latency_s`), the servo lag and the braking limit sit after the queue
//!   (`super::servo`), and nothing cancels them; the axes come to rest at the held command.
//! - The motion connection (§1.1, `Ros_MotionServer_StartNewConnection` /
//!   `Ros_MotionServer_StopConnection` in MotionServer.c): increments are fed to the arm only
//!   while a motion connection exists (the IncMove and AddToIncQueue tasks live with it). Closing
//!   it deletes those tasks and sets `hasDataToProcess = FALSE`: the rest of a pending point that
//!   was not yet decomposed is lost, but the increment queue (at most 200 entries) is kept, and so are trajectory mode, INIT_ROS and `motion_possible` (no `ClearQ` call). The arm
//!   holds ([`Plant::set_feeding`]). The next connection plays what is left in the queue, unless
//!   STOP_MOTION, START_TRAJ_MODE or a stop condition of §4.6 empties it first. MotoROS holds its
//!   one motion slot 50 ms after a close (MotionServer.c ~415, [`MOTION_SLOT_HOLD_S`]): a
//!   connection offered meanwhile while the queue holds data is closed at once (~103-110,
//!   [`Firmware::motion_connection_offered`]). The tasks are deleted only at the end of that
//!   hold (StopConnection): until then they feed the arm (12-13 entries) and decompose a
//!   pending point ([`Firmware::rest_q`] counts it).
//! - START_TRAJ_MODE ([`traj_mode`]): the servo on in the first half of
//!   [`FirmwareConfig::start_traj_mode_s`] (5006), INIT_ROS started at its end (5008 before),
//!   then OT#889's pulse (5009) or, on a re-enable, SUCCESS at once and the pulse after it
//!   ([`init_ros`]); [`MotionOutcome::Deferred`] until the reply, which
//!   [`Firmware::motion_deferred`] gives. With the INIT_ROS job missing
//!   ([`Firmware::set_init_ros_job`]) it answers NOT_READY 5008 right after the servo on.
//! - Energy saving ([`eco`]): `drives_powered` 0 with `motion_possible` 1; the first point of a
//!   trajectory wakes the servos and its reply is deferred by
//!   [`FirmwareConfig::energy_saving_wake_s`].
//! - Fault injection beyond MotoROS (for a client's tests): hostile replies ([`ReplyMode`]) and
//!   raw ROBOT_STATUS fields on the wire ([`Firmware::set_wire_status`]).
//!
//! | module | one idea |
//! |---|---|
//! | [`config`] | the firmware's parameters, MotoROS' numbers, the fault-injection modes, their errors |
//! | [`status`] | controller status: motion-ready, the NOT_READY subcodes, ROBOT_STATUS, the state port |
//! | [`groups`] | control groups: the arm and its external axes, the state cycle's per-group feedback and JOINT_FEEDBACK_EX |
//! | [`faults`] | fault injection and operator actions (E-stop, alarm, HOLD, REMOTE, PLAY, servo power, ...) |
//! | [`motion`] | the motion port: frame sizes and dispatch, replies, the motion connection |
//! | [`traj_mode`] | MOTOMAN_MOTION_CTRL: servos, alarms, START_TRAJ_MODE (its phases) and STOP_TRAJ_MODE |
//! | [`init_ros`] | the INIT_ROS job, OT#889's pulse and `bRobotJobReady` |
//! | [`points`] | trajectory points: the per-point checks, BUSY, decomposition into the plant's queue |
//! | [`eco`] | energy saving: entered on command or after an idle spell, the slow sequence 0 |
//! | [`io`] | the I/O port: bits, groups and M registers, by the YRC1000micro's rules ([`io_rules`](crate::motoros::wire::io_rules)) |
//! | [`wire`] | byte-level helpers: lenient decoding, raw fields, joint vectors to and from the wire |

// A `Message` holds any body inline, JOINT_FEEDBACK_EX's 532 bytes included (no allocation per
// message): the outcomes that carry one are that large by design.
#![allow(clippy::large_enum_variant)]

use std::collections::HashMap;

use crate::kinematics::JointVector;
use crate::motoros::wire::simple_message::Message;

use super::plant::{IncrementRejection, Plant};

mod config;
mod eco;
mod faults;
mod groups;
mod init_ros;
mod io;
mod motion;
mod points;
mod status;
mod traj_mode;
mod wire;

pub use config::{
    firmware_start_tolerance_rad, FirmwareConfig, FirmwareConfigError, FirmwareError, ReplyMode, StartTrajModeError,
    StatusField, ASSUMED_MOTOR_MAX_SPEED_RAD_S, ASSUMED_PULSES_PER_MOTOR_REV, CONTROLLER_ENERGY_SAVING_WAKE_S,
    CONTROLLER_START_TRAJ_MODE_S, FIRMWARE_START_TOLERANCE_PULSES, MAX_CONTROL_GROUPS, MAX_START_TRAJ_MODE_S,
    QUEUE_INCREMENTS,
};
pub use faults::FeedbackOffsetError;
pub use groups::StateCycle;
pub use init_ros::{CONTROLLER_INIT_ROS_PULSE_DELAY_S, INIT_ROS_TIMER_S};
pub use io::{io_error_reply, io_message_len};
pub use motion::{motion_message_len, MotionOutcome, MOTION_SLOT_HOLD_S, RECV_BUFFER_LEN};

use init_ros::Pulse;
use points::MotionPoint;
use traj_mode::Starting;

/// The queue's emptyings so far ([`Firmware::last_stop`]): how many, and the last one's joint
/// positions when it came and where it brings the arm to rest (rad), so that a test bounds the
/// travel after a stop by the motion the model had committed, not by a guess.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopRecord {
    pub count: u64,
    pub at_q: JointVector,
    pub rest_q: JointVector,
}

/// The simulated YRC1000micro + MotoROS 1.9.12, one control group.
#[derive(Clone, Debug)]
pub struct Firmware {
    /// Added to the published feedback positions (rad): an encoder that disagrees with the
    /// commanded position, the way a PC-side start point goes wrong (3011, §3.5). Zero
    /// unless a test or an operator sets it ([`Firmware::set_feedback_offset`]).
    feedback_offset_rad: JointVector,
    config: FirmwareConfig,
    plant: Plant,
    t_s: f64,
    servo_on: bool,
    estop: bool,
    hold: bool,
    remote: bool,
    play: bool,
    /// Active alarm and its code (§5 error_code).
    alarm: Option<i32>,
    /// Active error (input 50014; §3.4 5002).
    error: bool,
    /// INIT_ROS runs ("operating", 50070).
    init_ros: bool,
    /// OT#889 (11120), which INIT_ROS pulses and leaves on ([`init_ros`]).
    ot889: bool,
    /// `bRobotJobReady`: OT#889's last edge was a rising one ([`init_ros`]).
    job_ready: bool,
    /// INIT_ROS' OT#889 pulse under way.
    pulse: Option<Pulse>,
    /// The last point interpolation reached (`jointMotionData`); None before any sequence 0.
    last_point: Option<MotionPoint>,
    /// A point is being decomposed into the queue (`hasDataToProcess`): the next gets BUSY.
    pending: bool,
    /// The motion connection's reply buffer: what an unknown command gets again (§3.1).
    last_reply: Option<Message>,
    stale_until_s: f64,
    /// Values written on the I/O port (address -> value; M registers at 1000000 + n).
    io: HashMap<u32, u32>,
    /// The controller's I/O calls fail (fault injection): 1004 / 1005 ([`Firmware::set_io_api_error`]).
    io_api_error: bool,
    /// The tool selected per control group (MOTOMAN_SELECT_TOOL, `ctrlGroup->tool`), 0 at start.
    tools: Vec<i32>,
    /// A motion connection exists: the increment tasks run and feed the arm (§1.1).
    motion_connected: bool,
    /// Until this time (s) the motion slot stays taken after a connection ended
    /// ([`motion::MOTION_SLOT_HOLD_S`]).
    slot_held_until_s: f64,
    /// When the ended connection's `Ros_MotionServer_StopConnection` runs (s): until then its
    /// increment tasks still feed the arm and decompose a pending point ([`motion::MOTION_SLOT_HOLD_S`]).
    stop_connection_at_s: Option<f64>,
    /// Counts motion connections; the current one's number (0: none yet).
    connection_id: u64,
    /// The INIT_ROS job exists on the controller (START_TRAJ_MODE can start it).
    init_ros_job: bool,
    starting: Option<Starting>,
    /// A deferred command's outcome, done and not yet collected ([`Firmware::motion_deferred`]).
    deferred: Option<MotionOutcome>,
    reply_mode: ReplyMode,
    /// Raw ROBOT_STATUS values sent instead of the real ones, per [`StatusField::ALL`] slot.
    wire_status: [Option<i32>; 7],
    stops: StopRecord,
    /// `bMpIncMoveError`: an increment was refused (why); NOT_READY 5012 until START_TRAJ_MODE.
    inc_move_error: Option<IncrementRejection>,
    /// Energy saving is on (`IO_ROBOTSTATUS_INECOMODE`): the servos' power is cut though the
    /// servo-on status stays (Controller.c `Ros_Controller_IsServoOn`, ~504-507).
    eco: bool,
    /// Since when the arm has been idle (s), for [`FirmwareConfig::energy_saving_s`].
    idle_since_s: f64,
    /// A sequence 0 found energy saving on: its reply waits for the wake-up.
    wake_requested: bool,
}

impl Firmware {
    /// A controller at power-up: servos OFF, REMOTE and PLAY on, no alarm, INIT_ROS not started,
    /// the arm at rest at `q0` (rad, finite, within the limits) at time `t0_s`.
    pub fn new(config: FirmwareConfig, q0: JointVector, t0_s: f64) -> Result<Firmware, FirmwareError> {
        config.validate()?;
        if !t0_s.is_finite() {
            return Err(FirmwareError::StartTime { t0_s });
        }
        for (joint, (q, l)) in q0.iter().zip(&config.limits).enumerate() {
            if !(q.is_finite() && l.contains(*q)) {
                return Err(FirmwareError::StartPosition {
                    joint,
                    q_rad: *q,
                    lower_rad: l.lower_rad,
                    upper_rad: l.upper_rad,
                });
            }
        }
        let plant = Plant::new(config.plant.clone(), config.limits.clone(), q0, t0_s);
        let tools = vec![0; config.control_groups];
        Ok(Firmware {
            config,
            feedback_offset_rad: JointVector::zeros(),
            plant,
            t_s: t0_s,
            servo_on: false,
            estop: false,
            hold: false,
            remote: true,
            play: true,
            alarm: None,
            error: false,
            init_ros: false,
            ot889: false,
            job_ready: false,
            pulse: None,
            last_point: None,
            pending: false,
            last_reply: None,
            stale_until_s: f64::NEG_INFINITY,
            io: HashMap::new(),
            io_api_error: false,
            tools,
            motion_connected: false,
            slot_held_until_s: f64::NEG_INFINITY,
            stop_connection_at_s: None,
            connection_id: 0,
            init_ros_job: true,
            starting: None,
            deferred: None,
            reply_mode: ReplyMode::Normal,
            wire_status: [None; 7],
            stops: StopRecord { count: 0, at_q: q0, rest_q: q0 },
            inc_move_error: None,
            eco: false,
            idle_since_s: t0_s,
            wake_requested: false,
        })
        .map(|mut fw| {
            // No motion connection yet: no increment task.
            fw.plant.set_feeding(false);
            fw
        })
    }

    pub fn config(&self) -> &FirmwareConfig {
        &self.config
    }
    /// The simulated arm (noise-free truth), for tests and diagnostics.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }
    /// How often the queue was emptied (STOP_MOTION, a stop condition), where the arm was at the
    /// last time and where that stop brings it to rest: the motion committed when it came.
    pub fn last_stop(&self) -> &StopRecord {
        &self.stops
    }
    /// Why the controller refused an increment, while that blocks motion (NOT_READY 5012,
    /// `bMpIncMoveError`, until the next START_TRAJ_MODE).
    pub fn inc_move_error(&self) -> Option<IncrementRejection> {
        self.inc_move_error
    }
    /// The tool MOTOMAN_SELECT_TOOL selected for control group `group` (0 until one is); None
    /// for a group the controller does not have.
    pub fn selected_tool(&self, group: usize) -> Option<i32> {
        self.tools.get(group).copied()
    }
    /// Firmware time (s): the latest `now_s` seen.
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    // ----------------------------------------------------------------------------------------
    // time

    fn advance(&mut self, now_s: f64) {
        let target = if now_s.is_finite() && now_s > self.t_s { now_s } else { self.t_s };
        // START_TRAJ_MODE's phases, INIT_ROS' OT#889 edges and the end of an ended motion
        // connection's slot hold (its tasks fed the arm until then) at their own times, then go on.
        while let Some(at) = self.next_event_s().filter(|at| *at <= target) {
            self.step_to(at);
            self.fire_start_phases();
            self.fire_pulse_edges();
            self.finish_start_traj_mode_if_due();
            if self.stop_connection_at_s.is_some_and(|at| at <= self.t_s) {
                self.stop_connection();
            }
        }
        self.step_to(target);
        self.update_energy_saving();
    }

    /// The plant and the queue at `t_s` (never backwards).
    fn step_to(&mut self, t_s: f64) {
        self.t_s = self.t_s.max(t_s);
        self.plant.advance_to(self.t_s);
        self.collect_rejection();
        self.update_pending();
    }

    /// The next START_TRAJ_MODE phase, OT#889 edge or StopConnection (s).
    fn next_event_s(&self) -> Option<f64> {
        let start = self.starting.map(|s| s.next_phase_s());
        [start, self.next_pulse_edge_s(), self.stop_connection_at_s].into_iter().flatten().reduce(f64::min)
    }

    /// Where the axes come to rest if no further point is given (rad): [`Plant::rest_q`], after
    /// the increments an ended connection's tasks still feed until its StopConnection
    /// ([`motion::MOTION_SLOT_HOLD_S`]).
    pub fn rest_q(&self) -> JointVector {
        match self.stop_connection_at_s {
            Some(at) => {
                let mut plant = self.plant.clone();
                plant.advance_to(at);
                plant.rest_q()
            }
            None => self.plant.rest_q(),
        }
    }

    /// An increment the controller refused (MotionServer.c `Ros_MotionServer_IncMoveLoopStart`:
    /// `bMpIncMoveError = TRUE`, then `Ros_MotionServer_StopMotion`): the queue is emptied and
    /// motion is not ready (5012) until START_TRAJ_MODE.
    fn collect_rejection(&mut self) {
        if let Some(why) = self.plant.take_rejection() {
            self.inc_move_error = Some(why);
            self.clear_queue();
        }
    }

    /// The pending point is done once it has been picked up and its last entry is in the queue,
    /// i.e. the queue and the point's rest hold no more than `Q_SIZE` entries (§4.4;
    /// `Ros_MotionServer_AddPulseIncPointToQ` blocks while the queue is full, MotionServer.c
    /// ~1513-1530).
    fn update_pending(&mut self) {
        if self.pending && self.plant.all_picked_up() && self.plant.queued_entries() <= self.config.queue_increments {
            self.pending = false;
        }
    }

    /// Empties the queue and drops the pending point (§4.6 step 3); the command holds. Counted,
    /// with where the arm was and where it comes to rest ([`Firmware::last_stop`]).
    fn clear_queue(&mut self) {
        let at_q = self.plant.q();
        self.plant.stop();
        self.pending = false;
        self.stops.count += 1;
        self.stops.at_q = at_q;
        self.stops.rest_q = self.plant.rest_q();
    }

    /// A status change that stops the job: queue emptied (§4.6), INIT_ROS ends (also one
    /// being started).
    fn stop_job(&mut self) {
        self.clear_queue();
        self.end_init_ros_job(false);
        if let Some(s) = &mut self.starting {
            s.job_stopped = true;
        }
    }
}

#[cfg(test)]
#[path = "firmware_tests.rs"]
mod tests;
