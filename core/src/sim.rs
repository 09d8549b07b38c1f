//! # Simulated arms and a simulated driver: the DIK loop closed without ROS, for tests and benches
//!
//! [`DelayedPlant`] executes streamed points like the controller's interpolator, `delay_s`
//! late, optionally through a first-order servo lag, and reports joint positions with optional
//! deterministic noise; [`StreamedPlant`] is the mock's arm with the firmware's timing (the
//! emulated controller's [`Plant`]); [`SimDriver`] puts either behind the streaming session's
//! driver interface ([`crate::dik::modes::session::StreamIo`]), with MotoROS' start rule and injectable
//! faults.
//!
//! It composes [`crate::dik`] with the emulator ([`crate::motoros::emulator`]), which is why it
//! lives beside both and in neither: `dik` does not depend on `motoros`. Not product code.

use std::fmt;

use crate::dik::guard::LiveUpdate;
use crate::dik::law::latency::History;
use crate::dik::modes::session::{LogLevel, StreamIo};
use crate::dik::modes::stream::START_VELOCITY_TOLERANCE;
use crate::dik::modes::supervisor::{refusal_stop, DriverFeedback, JointSample, StatusSample};
use crate::kinematics::{JointLimit, JointVector, DOF};
use crate::motoros::emulator::plant::{Plant, PlantConfig};
use crate::motoros::wire::simple_message::{describe_result, invalid, not_ready, ResultCode};

/// The plant.
#[derive(Clone, Debug)]
pub struct DelayedPlant {
    /// Time from a point's due time (stream start + time_from_start) to its execution (s).
    pub delay_s: f64,
    /// First-order lag of the joint servos (s), 0 for none.
    pub servo_lag_s: f64,
    /// Amplitude of the uniform measurement noise (rad).
    pub noise_rad: f64,
    points: History,
    stream_start_s: Option<f64>,
    q_rad: JointVector,
    last_update_s: f64,
    noise_state: f64,
}

impl DelayedPlant {
    pub fn new(q0_rad: JointVector, delay_s: f64) -> DelayedPlant {
        DelayedPlant {
            delay_s,
            servo_lag_s: 0.0,
            noise_rad: 0.0,
            points: History::default(),
            stream_start_s: None,
            q_rad: q0_rad,
            last_update_s: 0.0,
            noise_state: 0.1,
        }
    }

    /// A point arrives at wall time `now_s`; time_from_start 0 opens a stream.
    pub fn command(&mut self, now_s: f64, time_from_start_s: f64, q_rad: &JointVector) {
        if time_from_start_s == 0.0 || self.stream_start_s.is_none() {
            self.stream_start_s = Some(now_s - time_from_start_s);
            self.points.clear();
        }
        self.points.push(time_from_start_s, *q_rad);
    }

    /// The stream ended at `now_s` (the empty message, a refusal, an alarm): the arm stops
    /// where it is, the points not yet executed are dropped.
    pub fn stop(&mut self, now_s: f64) {
        self.advance(now_s);
        self.stream_start_s = None;
        self.points.clear();
    }

    /// Advances the plant to `now_s`.
    pub fn advance(&mut self, now_s: f64) {
        let dt = (now_s - self.last_update_s).max(0.0);
        self.last_update_s = now_s;
        let Some(start) = self.stream_start_s else { return };
        let Some(target) = self.points.at(now_s - start - self.delay_s) else { return };
        if now_s - start - self.delay_s < 0.0 {
            return;
        }
        if self.servo_lag_s > 0.0 {
            let a = 1.0 - (-dt / self.servo_lag_s).exp();
            self.q_rad += (target - self.q_rad) * a;
        } else {
            self.q_rad = target;
        }
    }

    /// True joint positions.
    pub fn q_rad(&self) -> JointVector {
        self.q_rad
    }

    /// Measured joint positions (with noise).
    // 0.3183 is the recurrence's increment, not 1/pi.
    #[allow(clippy::approx_constant)]
    pub fn measure(&mut self) -> JointVector {
        if self.noise_rad == 0.0 {
            return self.q_rad;
        }
        let mut q = self.q_rad;
        for v in q.iter_mut() {
            self.noise_state = (self.noise_state * 7919.0 + 0.3183).fract();
            *v += (self.noise_state - 0.5) * 2.0 * self.noise_rad;
        }
        q
    }
}

/// The mock's arm ([`Plant`]: 4 ms interpolation, cubic Hermite between the
/// streamed (position, velocity, time) points, transport latency, first-order servo lag, the
/// URDF's limits) fed as the emulated firmware feeds it ([`crate::motoros::emulator::firmware`]): every
/// streamed point after the first becomes a segment from the previous point, lasting the
/// difference of their times in whole milliseconds (MotoROS' `(int)(time * 1000)` in float32),
/// starting no earlier than its arrival plus the transport latency. What the ROS mock and the
/// TCP emulator execute, without the driver, the wire and ROS' timing; the closed-loop tests
/// use it to predict their figures.
#[derive(Clone, Debug)]
pub struct StreamedPlant {
    plant: Plant,
    /// Time of the last streamed point (ms, as the firmware keeps it), None before a stream.
    last_time_ms: Option<i32>,
}

impl StreamedPlant {
    /// An arm at rest at `q0_rad` at time 0, with the mock's `config` and the chain's `limits`.
    pub fn new(config: PlantConfig, limits: [JointLimit; DOF], q0_rad: JointVector) -> StreamedPlant {
        StreamedPlant {
            plant: crate::motoros::emulator::plant::Plant::new(config, limits, q0_rad, 0.0),
            last_time_ms: None,
        }
    }

    /// A point arrives at wall time `now_s`: `time_from_start` 0 opens a stream (the start
    /// point, no motion), any later one is a segment.
    pub fn command(&mut self, now_s: f64, time_from_start_s: f64, q_rad: &JointVector, qdot_rad_s: &JointVector) {
        self.plant.advance_to(now_s);
        let time_ms = (time_from_start_s as f32 * 1000.0f32) as i32;
        match self.last_time_ms {
            Some(last) if time_from_start_s > 0.0 => {
                if time_ms > last {
                    self.plant.push(*q_rad, *qdot_rad_s, f64::from(time_ms - last) / 1000.0, now_s);
                    self.last_time_ms = Some(time_ms);
                }
            }
            _ => {
                self.plant.begin_motion();
                self.last_time_ms = Some(time_ms);
            }
        }
    }

    /// Advances the plant to `now_s`.
    pub fn advance(&mut self, now_s: f64) {
        self.plant.advance_to(now_s);
    }

    /// The stream ended at `now_s`: the firmware drops its segments, the arm comes to rest
    /// through the dead time and the servo lag (neither is cancelled).
    pub fn stop(&mut self, now_s: f64) {
        self.plant.advance_to(now_s);
        self.plant.stop();
        self.last_time_ms = None;
    }

    /// True joint positions.
    pub fn q_rad(&self) -> JointVector {
        self.plant.q()
    }

    /// Measured joint positions (the plant's noise, if configured).
    pub fn measure(&mut self) -> JointVector {
        self.plant.measure().0
    }
}

/// An arm the simulated driver streams to: [`DelayedPlant`] or [`StreamedPlant`].
pub trait SimArm {
    /// A point arrives at wall time `now_s`; `time_from_start` 0 opens a stream.
    fn command(&mut self, now_s: f64, time_from_start_s: f64, q_rad: &JointVector, qdot_rad_s: &JointVector);
    /// The stream ended at `now_s`: stop.
    fn stop(&mut self, now_s: f64);
    /// Advances the arm to `now_s`.
    fn advance(&mut self, now_s: f64);
    /// True joint positions.
    fn q_rad(&self) -> JointVector;
    /// Measured joint positions.
    fn measure(&mut self) -> JointVector;
}

impl SimArm for DelayedPlant {
    fn command(&mut self, now_s: f64, time_from_start_s: f64, q_rad: &JointVector, _qdot_rad_s: &JointVector) {
        DelayedPlant::command(self, now_s, time_from_start_s, q_rad)
    }
    fn stop(&mut self, now_s: f64) {
        DelayedPlant::stop(self, now_s)
    }
    fn advance(&mut self, now_s: f64) {
        DelayedPlant::advance(self, now_s)
    }
    fn q_rad(&self) -> JointVector {
        DelayedPlant::q_rad(self)
    }
    fn measure(&mut self) -> JointVector {
        DelayedPlant::measure(self)
    }
}

impl SimArm for StreamedPlant {
    fn command(&mut self, now_s: f64, time_from_start_s: f64, q_rad: &JointVector, qdot_rad_s: &JointVector) {
        StreamedPlant::command(self, now_s, time_from_start_s, q_rad, qdot_rad_s)
    }
    fn stop(&mut self, now_s: f64) {
        StreamedPlant::stop(self, now_s)
    }
    fn advance(&mut self, now_s: f64) {
        StreamedPlant::advance(self, now_s)
    }
    fn q_rad(&self) -> JointVector {
        StreamedPlant::q_rad(self)
    }
    fn measure(&mut self) -> JointVector {
        StreamedPlant::measure(self)
    }
}

/// A stream's first point as the simulated driver received it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StreamStart {
    /// Wall time (s).
    pub time_s: f64,
    pub q_rad: JointVector,
    pub qdot_rad_s: JointVector,
    /// The arm's true position then (rad).
    pub arm_q_rad: JointVector,
    /// Accepted (the start rule, the controller ready).
    pub accepted: bool,
}

/// The text of MotoROS' 3011 refusal of a stream's first point.
pub const REFUSED_3011: &str = "MotoROS refused joint_command point 0: INVALID (3) / 3011 DATA_START_POS: Trajectory start position doesn't match current robot position";

/// The driver and controller the streaming session talks to, simulated: the points go to `arm`
/// while a stream is open and the controller is ready (no alarm, no e-stop, servos on); the
/// feedback is what the node's callbacks would fill, published by [`SimDriver::publish_state`]
/// (or [`SimDriver::tick`]) unless the state is held silent (a stale-state fault). MotoROS'
/// rules: a stream's first point must have |v| <= 1e-5 rad/s and, with
/// `start_tolerance_rad`, lie that close to the arm (else 3011: refused, the stream not
/// executed); a point while the controller is not ready is refused NOT_READY and stops the arm;
/// the empty message stops the arm at once. The session's wall clock is `now_s`.
pub struct SimDriver<A> {
    pub arm: A,
    /// What the node's callbacks would have filled.
    pub feedback: DriverFeedback,
    /// The current time (s): set by the caller before each cycle.
    pub now_s: f64,
    /// The controller's state as `robot_status` shows it (`received_s` set on publishing).
    pub status: StatusSample,
    /// Nothing is published before this time (s): stale `joint_states` and `robot_status`.
    pub silent_until_s: f64,
    /// MotoROS' start rule per joint (rad; `motoros::emulator::firmware::firmware_start_tolerance_rad`);
    /// None: only the start velocity is checked.
    pub start_tolerance_rad: Option<JointVector>,
    /// Refuse the next point with this MOTION_REPLY (result, subcode), once.
    pub refuse_next: Option<(i32, i32)>,
    /// How long (s) [`SimDriver::robot_enable`]'s START_TRAJ_MODE takes: the servos are on at
    /// once, `motion_possible` and the controller ready only at its end (0 by default).
    pub enable_delay_s: f64,
    /// The end of the START_TRAJ_MODE running (s).
    enabling_until_s: f64,
    /// The live obstacle set the next [`StreamIo::take_live`] hands over.
    pub live: Option<LiveUpdate>,
    /// Points executed (start points included).
    pub points: usize,
    /// Every stream's first point.
    pub starts: Vec<StreamStart>,
    /// Times of the empty messages (s).
    pub ends: Vec<f64>,
    /// The session's log lines (kept unless `keep_log` is false; printed with `print_log`).
    pub log: Vec<(LogLevel, String)>,
    pub keep_log: bool,
    pub print_log: bool,
    streaming: bool,
    sequence: usize,
}

impl<A: SimArm> SimDriver<A> {
    /// A healthy controller (servos on, no alarm) with `arm`; nothing published yet.
    pub fn new(arm: A) -> SimDriver<A> {
        SimDriver {
            arm,
            feedback: DriverFeedback::default(),
            now_s: 0.0,
            status: StatusSample::from_tri_states(0.0, 0, 1, 1, 0, 0, 0),
            silent_until_s: f64::NEG_INFINITY,
            start_tolerance_rad: None,
            refuse_next: None,
            enable_delay_s: 0.0,
            enabling_until_s: f64::NEG_INFINITY,
            live: None,
            points: 0,
            starts: Vec::new(),
            ends: Vec::new(),
            log: Vec::new(),
            keep_log: true,
            print_log: false,
            streaming: false,
            sequence: 0,
        }
    }

    /// True while the controller executes points (no alarm, no e-stop, servos on, no
    /// START_TRAJ_MODE running).
    pub fn ready(&self) -> bool {
        !self.status.in_error && !self.status.e_stopped && self.status.drives_powered && !self.enabling()
    }

    /// True while [`SimDriver::robot_enable`]'s START_TRAJ_MODE runs ([`SimDriver::enable_delay_s`]).
    pub fn enabling(&self) -> bool {
        self.now_s < self.enabling_until_s
    }

    /// True while a stream is open on the driver's side.
    pub fn is_streaming(&self) -> bool {
        self.streaming
    }

    /// Publishes `joint_states` (the arm's measurement, `stamp_s`) and `robot_status`, received
    /// at `received_s`, unless silent.
    pub fn publish_state(&mut self, stamp_s: f64, received_s: f64) {
        let q = self.arm.measure();
        if received_s < self.silent_until_s {
            return;
        }
        self.feedback.record_joints(JointSample { stamp_s, received_s, q });
        self.status.received_s = received_s;
        self.status.motion_possible = self.ready();
        self.feedback.record_status(self.status);
    }

    /// One period of the driver at `now_s`: the clock set, the arm advanced, the state
    /// published (stamped 3 ms before, as on another clock phase).
    pub fn tick(&mut self, now_s: f64) {
        self.now_s = now_s;
        self.arm.advance(now_s);
        self.publish_state(now_s - 0.003, now_s);
    }

    /// Stops the arm and drops the stream (the controller's side of an alarm or an e-stop).
    fn drop_stream(&mut self) {
        self.arm.stop(self.now_s);
        self.streaming = false;
    }

    /// An alarm (`in_error`, `code`): the controller stops the arm.
    pub fn inject_alarm(&mut self, code: i32) {
        self.status.in_error = true;
        self.status.error_code = code;
        self.drop_stream();
    }

    /// The e-stop pressed (servos off) or released (servos stay off until robot_enable).
    pub fn set_estop(&mut self, pressed: bool) {
        self.status.e_stopped = pressed;
        if pressed {
            self.status.drives_powered = false;
            self.drop_stream();
        }
    }

    /// Servo power off (or on).
    pub fn set_drives(&mut self, powered: bool) {
        self.status.drives_powered = powered;
        if !powered {
            self.drop_stream();
        }
    }

    /// The operator's robot_enable: clears the alarm and powers the servos (not under an
    /// e-stop); the controller is ready [`SimDriver::enable_delay_s`] later.
    pub fn robot_enable(&mut self) -> bool {
        if self.status.e_stopped {
            return false;
        }
        self.status.in_error = false;
        self.status.error_code = 0;
        self.status.drives_powered = true;
        self.enabling_until_s = self.now_s + self.enable_delay_s;
        true
    }

    /// NOT_READY's subcode for the controller's state: START_TRAJ_MODE running 5009, alarm 5001,
    /// e-stop 5003, servos off 5006.
    fn not_ready_subcode(&self) -> i32 {
        if self.enabling() && self.status.drives_powered {
            not_ready::WAITING_ROS
        } else if self.status.in_error {
            not_ready::ALARM
        } else if self.status.e_stopped {
            not_ready::ESTOP
        } else {
            not_ready::SERVO_OFF
        }
    }

    fn refuse(&mut self, result: i32, subcode: i32, text: &str) {
        self.feedback.refused = Some(refusal_stop(result, subcode, text));
        self.drop_stream();
    }
}

impl<A: SimArm> StreamIo for SimDriver<A> {
    fn send_point(&mut self, q_rad: &JointVector, qdot_rad_s: &JointVector, time_from_start_s: f64) {
        let now_s = self.now_s;
        if time_from_start_s == 0.0 {
            let arm_q_rad = self.arm.q_rad();
            let at_rest = qdot_rad_s.amax() <= START_VELOCITY_TOLERANCE;
            let at_arm = self
                .start_tolerance_rad
                .map_or(true, |tol| (0..q_rad.len()).all(|j| (q_rad[j] - arm_q_rad[j]).abs() <= tol[j]));
            let accepted = at_rest && at_arm && self.ready();
            self.starts.push(StreamStart {
                time_s: now_s,
                q_rad: *q_rad,
                qdot_rad_s: *qdot_rad_s,
                arm_q_rad,
                accepted,
            });
            self.sequence = 0;
            if !self.ready() {
                let subcode = self.not_ready_subcode();
                let text = format!(
                    "MotoROS refused joint_command point 0: {}",
                    describe_result(ResultCode::NOT_READY, subcode)
                );
                self.refuse(ResultCode::NOT_READY.0, subcode, &text);
                return;
            }
            if !accepted {
                self.refuse(ResultCode::INVALID.0, invalid::DATA_START_POS, REFUSED_3011);
                return;
            }
            self.streaming = true;
        } else if !self.streaming {
            return; // the driver dropped the stream (refused): later points go nowhere
        }
        if let Some((result, subcode)) = self.refuse_next.take() {
            let text =
                format!("MotoROS refused joint_command point {}: injected ({result}) / {subcode}", self.sequence);
            self.refuse(result, subcode, &text);
            return;
        }
        if !self.ready() {
            let subcode = self.not_ready_subcode();
            let text = format!(
                "MotoROS refused joint_command point {}: {}",
                self.sequence,
                describe_result(ResultCode::NOT_READY, subcode)
            );
            self.refuse(ResultCode::NOT_READY.0, subcode, &text);
            return;
        }
        self.arm.command(now_s, time_from_start_s, q_rad, qdot_rad_s);
        self.points += 1;
        self.sequence += 1;
    }

    fn end_stream(&mut self) {
        self.ends.push(self.now_s);
        self.drop_stream();
    }

    fn feedback<R>(&mut self, f: impl FnOnce(&mut DriverFeedback) -> R) -> R {
        f(&mut self.feedback)
    }

    fn wall_s(&mut self) -> f64 {
        self.now_s
    }

    fn take_live(&mut self) -> Option<LiveUpdate> {
        self.live.take()
    }

    fn log(&mut self, level: LogLevel, message: fmt::Arguments<'_>) {
        if self.print_log {
            println!("[{level:?}] t {:.3}: {message}", self.now_s);
        }
        if self.keep_log {
            self.log.push((level, message.to_string()));
        }
    }
}
