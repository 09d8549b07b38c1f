//! The simulated arm behind the firmware: a buffer of motion segments (MotoROS' increment
//! queue), the interpolator that turns them into one commanded position per interpolation period
//! (cubic Hermite from position, velocity and time; `Ros_MotionServer_IncMoveLoopStart` hands each
//! increment to `mpExRcsIncrementMove` on the next tick), then the controller's axes
//! ([`Servo`]: the command-to-motion dead time, a first-order servo lag, the joint speed and
//! braking limits, the position limits), and optional measurement noise.
//!
//! Time is simulated: [`Plant::advance_to`] steps the interpolator in fixed periods up to the
//! time the caller passes; nothing reads a wall clock.

use std::collections::VecDeque;

use crate::kinematics::{JointLimit, JointVector, DOF};

use super::hermite::hermite;
use super::increments::SegmentIncrements;
use super::noise::GaussianNoise;
use super::servo::{Servo, ServoParams};

/// A joint moving faster than this (rad/s) counts as in motion.
pub const MOTION_THRESHOLD_RAD_S: f64 = 1e-4;
/// A joint farther than this from its commanded position (rad) is still settling: in motion.
/// Well below the 30-pulse streaming start tolerance (>= 1.26e-5 rad), so a node that waits
/// for in_motion to clear and then starts at the published position never gets 3011.
pub const IN_POSITION_TOLERANCE_RAD: f64 = 1e-6;

/// An increment the controller refuses (`mpExRcsIncrementMove` returns an error): the
/// firmware then sets `bMpIncMoveError` and stops (MotionServer.c
/// `Ros_MotionServer_IncMoveLoopStart`). Joints are numbered from 1, in chain order.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum IncrementRejection {
    #[error("joint {}: increment to {q_rad} rad, past its limits [{lower_rad}, {upper_rad}] rad", .joint + 1)]
    PastLimit { joint: usize, q_rad: f64, lower_rad: f64, upper_rad: f64 },
    #[error("joint {}: increment of {step_rad} rad in one period, above its maximum {max_step_rad} rad", .joint + 1)]
    Step { joint: usize, step_rad: f64, max_step_rad: f64 },
    #[error("increment refused on request (control port reject-increment)")]
    Injected,
}

/// The emulator's (`motoros_sim`) dead time after the queue (s): with the 0.02 s servo lag,
/// 0.15 s from an increment to motion, the low end of what users measure on Yaskawa controllers
/// (motoman issues #219, #252).
pub const CONTROLLER_DEAD_TIME_S: f64 = 0.13;

/// The axes' braking (and acceleration) limit by default (rad/s²): an assumption, the URDF
/// carries none; twice the trajectory node's own braking deceleration (10 rad/s²), so that a
/// command the node plans is never limited here, while a command stopping dead is.
pub const DEFAULT_BRAKE_ACCEL_RAD_S2: f64 = 20.0;

/// The plant's parameters (defaults and their reasons in [`PlantConfig::default`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PlantConfig {
    /// Interpolation period of the firmware (s).
    pub interpolation_period_s: f64,
    /// Dead time from an increment leaving the queue to the axes acting on it (s), rounded to
    /// whole interpolation periods; after the queue, so nothing cancels it.
    pub transport_latency_s: f64,
    /// Time constant of the first-order servo lag between commanded and actual position (s); 0: none.
    pub servo_time_constant_s: f64,
    /// Largest change of a joint's speed the axes make (rad/s²), braking included.
    pub brake_accel_rad_s2: f64,
    /// Standard deviation of the noise added to measured positions (rad); 0: none.
    pub position_noise_rad: f64,
    /// Standard deviation of the noise added to measured velocities (rad/s); 0: none.
    pub velocity_noise_rad_s: f64,
    /// Seed of the noise generator (same seed, same noise).
    pub noise_seed: u64,
}

impl Default for PlantConfig {
    /// - `interpolation_period_s` 0.004: the YRC1000micro's interpolation clock (4 ms).
    /// - `transport_latency_s` 0.18: real controllers show ~150-250 ms from a streamed command to
    ///   motion (motoman issues #219, #252); 0.18 s plus the servo lag's 0.02 s gives 0.20 s, the
    ///   middle of that range (the mock's; `motoros_sim` defaults to
    ///   [`CONTROLLER_DEAD_TIME_S`], 0.15 s in total).
    /// - `servo_time_constant_s` 0.02: a position loop gain of 50 1/s, typical of small Yaskawa
    ///   Sigma servo axes; it rounds velocity steps at segment joints as the real axes do.
    /// - `brake_accel_rad_s2` [`DEFAULT_BRAKE_ACCEL_RAD_S2`]: the URDF gives no accelerations.
    /// - noise 0: the real encoders resolve ~1e-5 rad, far below anything a test checks; turn it
    ///   on to test a node's robustness.
    fn default() -> PlantConfig {
        PlantConfig {
            interpolation_period_s: 0.004,
            transport_latency_s: 0.18,
            servo_time_constant_s: 0.02,
            brake_accel_rad_s2: DEFAULT_BRAKE_ACCEL_RAD_S2,
            position_noise_rad: 0.0,
            velocity_noise_rad_s: 0.0,
            noise_seed: 1,
        }
    }
}

/// A [`PlantConfig`] field outside its range (see [`PlantConfig::validate`]).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("{field} = {value} is out of range")]
pub struct PlantConfigError {
    pub field: &'static str,
    pub value: f64,
}

impl PlantConfig {
    /// Checks every field; Err names the field.
    pub fn validate(&self) -> Result<(), PlantConfigError> {
        let checks = [
            (
                "interpolation_period_s",
                self.interpolation_period_s,
                self.interpolation_period_s > 0.0 && self.interpolation_period_s <= 0.1,
            ),
            (
                "transport_latency_s",
                self.transport_latency_s,
                self.transport_latency_s >= 0.0 && self.transport_latency_s <= 10.0,
            ),
            (
                "servo_time_constant_s",
                self.servo_time_constant_s,
                self.servo_time_constant_s >= 0.0 && self.servo_time_constant_s <= 1.0,
            ),
            (
                "brake_accel_rad_s2",
                self.brake_accel_rad_s2,
                self.brake_accel_rad_s2 > 0.0 && self.brake_accel_rad_s2 <= 1e6,
            ),
            (
                "position_noise_rad",
                self.position_noise_rad,
                self.position_noise_rad >= 0.0 && self.position_noise_rad <= 0.1,
            ),
            (
                "velocity_noise_rad_s",
                self.velocity_noise_rad_s,
                self.velocity_noise_rad_s >= 0.0 && self.velocity_noise_rad_s <= 1.0,
            ),
        ];
        for (name, value, ok) in checks {
            if !ok || !value.is_finite() {
                return Err(PlantConfigError { field: name, value });
            }
        }
        Ok(())
    }
}

#[derive(Clone, Debug)]
struct Segment {
    q0: JointVector,
    qd0: JointVector,
    q1: JointVector,
    qd1: JointVector,
    duration_s: f64,
    /// The segment may not start before this time (its point's arrival).
    earliest_start_s: f64,
    /// Its entries in MotoROS' increment queue.
    inc: SegmentIncrements,
}

#[derive(Clone, Debug)]
struct Active {
    segment: Segment,
    start_s: f64,
}

/// The simulated arm.
#[derive(Clone, Debug)]
pub struct Plant {
    config: PlantConfig,
    limits: [JointLimit; DOF],
    t_s: f64,
    cmd_q: JointVector,
    cmd_qd: JointVector,
    servo: Servo,
    queue: VecDeque<Segment>,
    active: Option<Active>,
    tail_q: JointVector,
    tail_qd: JointVector,
    free_since_s: f64,
    /// False: no increments are fed (the firmware's feeding task is gone): the interpolator
    /// holds where it is and the buffered motion waits, unchanged.
    feeding: bool,
    noise: GaussianNoise,
    /// The last increment refused and not yet collected ([`Plant::take_rejection`]).
    rejected: Option<IncrementRejection>,
    /// Refuse the next increment fed, whatever it is ([`Plant::reject_next_increment`]).
    reject_next: bool,
    /// MotoROS' `timeLeftover_ms`: where the next segment's first entry falls ([`SegmentIncrements`]).
    leftover_ms: i32,
}

impl Plant {
    /// An arm at rest at `q0` (must be within `limits`) at time `t0_s`.
    pub fn new(config: PlantConfig, limits: [JointLimit; DOF], q0: JointVector, t0_s: f64) -> Plant {
        let noise = GaussianNoise::new(config.noise_seed);
        let params = ServoParams {
            period_s: config.interpolation_period_s,
            dead_time_s: config.transport_latency_s,
            time_constant_s: config.servo_time_constant_s,
            brake_accel_rad_s2: config.brake_accel_rad_s2,
        };
        let servo = Servo::new(params, limits.clone(), q0);
        Plant {
            config,
            limits,
            t_s: t0_s,
            cmd_q: q0,
            cmd_qd: JointVector::zeros(),
            servo,
            queue: VecDeque::new(),
            active: None,
            tail_q: q0,
            tail_qd: JointVector::zeros(),
            free_since_s: t0_s,
            feeding: true,
            noise,
            rejected: None,
            reject_next: false,
            leftover_ms: 0,
        }
    }

    /// The interpolation period in whole ms, as MotoROS keeps it (`interpolPeriod`).
    fn period_ms(&self) -> i32 {
        (self.config.interpolation_period_s * 1000.0).round().max(1.0) as i32
    }

    /// A trajectory's sequence 0: its first segment's entries start one period after it
    /// (`timeLeftover_ms = 0`, MotionServer.c ~1210).
    pub fn start_trajectory(&mut self) {
        self.leftover_ms = 0;
    }

    /// Entries of MotoROS' queue not yet played ([`SegmentIncrements`]), including segments not
    /// picked up yet.
    pub fn queued_entries(&self) -> usize {
        self.entries_where(|_| true)
    }

    /// [`Plant::queued_entries`] of the segments already picked up (`earliest_start_s` reached):
    /// what the queue holds (CHECK_QUEUE_CNT, before the `Q_SIZE` cap).
    pub fn picked_up_entries(&self) -> usize {
        self.entries_where(|s| s.earliest_start_s <= self.t_s + 1e-9)
    }

    /// Whether every buffered segment's point has been picked up (`earliest_start_s` reached).
    pub fn all_picked_up(&self) -> bool {
        self.queue.back().map_or(true, |s| s.earliest_start_s <= self.t_s + 1e-9)
    }

    fn entries_where(&self, picked: impl Fn(&Segment) -> bool) -> usize {
        let p = self.period_ms();
        let running = self.active.as_ref().map_or(0, |a| a.segment.inc.left_after((self.t_s - a.start_s) * 1000.0, p));
        running + self.queue.iter().filter(|s| picked(s)).map(|s| s.inc.count()).sum::<usize>()
    }

    /// Seconds of buffered motion up to the `keep`-th queued entry (picked-up segments only): what
    /// [`Plant::truncate_motion`] keeps so that the queue keeps its first `keep` entries.
    pub fn entries_keep_s(&self, keep: usize) -> f64 {
        let p = self.period_ms();
        let mut left = keep;
        let mut keep_s = 0.0;
        if let Some(a) = &self.active {
            let elapsed_ms = ((self.t_s - a.start_s) * 1000.0).max(0.0);
            let n = a.segment.inc.left_after(elapsed_ms, p);
            let rest_s = (a.segment.duration_s - elapsed_ms / 1000.0).max(0.0);
            if n > left {
                let k = a.segment.inc.count() - n + left;
                return (f64::from(a.segment.inc.entry_ms(k, p)) / 1000.0 - elapsed_ms / 1000.0).max(0.0);
            }
            left -= n;
            keep_s += rest_s;
        }
        for s in self.queue.iter().take_while(|s| s.earliest_start_s <= self.t_s + 1e-9) {
            if s.inc.count() > left {
                return keep_s + if left == 0 { 0.0 } else { f64::from(s.inc.entry_ms(left, p)) / 1000.0 };
            }
            left -= s.inc.count();
            keep_s += s.duration_s;
        }
        keep_s
    }

    pub fn config(&self) -> &PlantConfig {
        &self.config
    }
    /// Simulated time of the last interpolation step (s).
    pub fn time_s(&self) -> f64 {
        self.t_s
    }
    /// Actual joint position (rad), noise-free: what the firmware itself compares against.
    pub fn q(&self) -> JointVector {
        self.servo.q()
    }
    /// Actual joint velocity (rad/s).
    pub fn qd(&self) -> JointVector {
        self.servo.qd()
    }
    /// Actual joint acceleration (rad/s²).
    pub fn qdd(&self) -> JointVector {
        self.servo.qdd()
    }
    /// The interpolator's output (rad).
    pub fn commanded_q(&self) -> JointVector {
        self.cmd_q
    }
    /// Where the axes come to rest if no further increment is fed (rad): the motion already
    /// committed past the queue, the increments in the dead time and the lag, braked. The axes
    /// settle on the last increment fed: the interpolator's output.
    pub fn rest_q(&self) -> JointVector {
        self.cmd_q
    }

    /// Measured position and velocity: actual plus the configured noise.
    pub fn measure(&mut self) -> (JointVector, JointVector) {
        let (sq, sv) = (self.config.position_noise_rad, self.config.velocity_noise_rad_s);
        let mut q = self.servo.q();
        let mut qd = self.servo.qd();
        if sq > 0.0 {
            q.iter_mut().for_each(|x| *x += self.noise.sample(sq));
        }
        if sv > 0.0 {
            qd.iter_mut().for_each(|x| *x += self.noise.sample(sv));
        }
        (q, qd)
    }

    /// Segments held by the firmware (queued plus the one running).
    pub fn buffered(&self) -> usize {
        self.queue.len() + usize::from(self.active.is_some())
    }

    /// Seconds of motion still to be interpolated (s): what is left of the running segment plus
    /// the durations of the queued ones (waiting for their `earliest_start_s` not counted).
    /// The firmware's increment queue holds this much motion (its entries:
    /// [`Plant::queued_entries`]).
    pub fn queued_motion_s(&self) -> f64 {
        let running = self.active.as_ref().map_or(0.0, |a| (a.start_s + a.segment.duration_s - self.t_s).max(0.0));
        running + self.queue.iter().map(|s| s.duration_s).sum::<f64>()
    }

    /// True while segments are queued or running.
    pub fn is_busy(&self) -> bool {
        self.buffered() > 0
    }

    /// True while busy, while an increment is still in the dead time, while any joint still
    /// moves faster than [`MOTION_THRESHOLD_RAD_S`], or while any joint is farther than
    /// [`IN_POSITION_TOLERANCE_RAD`] from its command (settling).
    pub fn in_motion(&self) -> bool {
        self.is_busy()
            || self.servo.delaying()
            || self.servo.qd().amax() > MOTION_THRESHOLD_RAD_S
            || (self.cmd_q - self.servo.q()).amax() > IN_POSITION_TOLERANCE_RAD
    }

    /// Feed increments (true, the default) or hold (false): while held, time passes but the
    /// interpolator stands still and every buffered segment keeps what is left of it; the
    /// increments already fed play out (dead time, servo lag) and the axes come to rest at the
    /// held command. Feeding again resumes the
    /// buffered motion where it stopped.
    pub fn set_feeding(&mut self, on: bool) {
        self.feeding = on;
    }

    pub fn feeding(&self) -> bool {
        self.feeding
    }

    /// Where the buffered motion ends: position (rad) and velocity (rad/s) of the last
    /// segment's end, or the held command when nothing is buffered.
    pub fn tail(&self) -> (JointVector, JointVector) {
        (self.tail_q, self.tail_qd)
    }

    /// Keeps only the first `keep_s` seconds (>= 0) of the buffered motion (as
    /// [`Plant::queued_motion_s`] counts it) and drops the rest. A segment cut in the middle
    /// ends where its cubic is at the cut, with the velocity it has there (the firmware makes
    /// no ramp: the command stops dead after it). Returns the seconds dropped.
    pub fn truncate_motion(&mut self, keep_s: f64) -> f64 {
        let mut keep = keep_s.max(0.0);
        let mut dropped = 0.0;
        let p = self.period_ms();
        // MotoROS' leftover after what is kept: 0 after a cut at an entry, the dropped first
        // segment's own leftover when it goes whole.
        let mut leftover = None;
        let leftover_before = |s: &Segment| if s.inc.first_ms < p { s.inc.first_ms } else { 0 };
        let cut = |s: &Segment, tau: f64| -> Segment {
            let (q1, qd1) = hermite(&s.q0, &s.qd0, &s.q1, &s.qd1, s.duration_s, tau);
            let inc = SegmentIncrements::of((tau * 1000.0).round() as i32, leftover_before(s), p);
            Segment { q1, qd1, duration_s: tau, inc, ..s.clone() }
        };
        if let Some(a) = &mut self.active {
            let elapsed = (self.t_s - a.start_s).max(0.0);
            let left = (a.segment.duration_s - elapsed).max(0.0);
            if left > keep {
                dropped += left - keep;
                let tau = elapsed + keep;
                a.segment = cut(&a.segment, tau);
                leftover = Some(a.segment.inc.leftover_after_ms);
                keep = 0.0;
            } else {
                keep -= left;
            }
        }
        let mut kept = VecDeque::with_capacity(self.queue.len());
        for s in self.queue.drain(..) {
            // (what float sums leave of an exact cut is nothing)
            if keep <= 1e-9 {
                leftover = leftover.or(Some(leftover_before(&s)));
                dropped += s.duration_s;
            } else if s.duration_s > keep {
                dropped += s.duration_s - keep;
                let c = cut(&s, keep);
                leftover = Some(c.inc.leftover_after_ms);
                kept.push_back(c);
                keep = 0.0;
            } else {
                keep -= s.duration_s;
                kept.push_back(s);
            }
        }
        self.queue = kept;
        if let Some(l) = leftover {
            self.leftover_ms = l;
        }
        let last = self.queue.back().or(self.active.as_ref().map(|a| &a.segment));
        match last {
            Some(s) => {
                self.tail_q = s.q1;
                self.tail_qd = s.qd1;
            }
            None => {
                self.tail_q = self.cmd_q;
                self.tail_qd = JointVector::zeros();
            }
        }
        dropped
    }

    /// Start a new motion from where the interpolator stands (after [`Plant::stop`] or at rest).
    pub fn begin_motion(&mut self) {
        self.stop();
    }

    /// Append a segment from the end of the last one to (`q1`, `qd1`) lasting `duration_s` (> 0,
    /// whole ms), cut into MotoROS' queue entries ([`SegmentIncrements`]), picked up on the first
    /// tick at or after `earliest_start_s` (its point's arrival; MotionServer.c ~1340-1362): on an
    /// empty queue its first entry is fed on the tick after, else it follows on. Nothing is
    /// clamped: an increment past a limit is refused when it is fed.
    pub fn push(&mut self, q1: JointVector, qd1: JointVector, duration_s: f64, earliest_start_s: f64) {
        let duration_ms = (duration_s * 1000.0).round().max(1.0) as i32;
        let inc = SegmentIncrements::of(duration_ms, self.leftover_ms, self.period_ms());
        self.leftover_ms = inc.leftover_after_ms;
        self.queue.push_back(Segment {
            q0: self.tail_q,
            qd0: self.tail_qd,
            q1,
            qd1,
            duration_s: duration_s.max(1e-3),
            earliest_start_s,
            inc,
        });
        self.tail_q = q1;
        self.tail_qd = qd1;
    }

    /// Stop feeding at once: drop every segment, hold the interpolator where it is. What was fed
    /// plays out (the dead time, the servo lag, braked): the axes come to rest at [`Plant::rest_q`].
    pub fn stop(&mut self) {
        self.queue.clear();
        self.active = None;
        self.cmd_qd = JointVector::zeros();
        self.tail_q = self.cmd_q;
        self.tail_qd = JointVector::zeros();
        self.free_since_s = self.t_s;
    }

    /// Step the interpolator and servos in interpolation periods up to `now_s`.
    pub fn advance_to(&mut self, now_s: f64) {
        let dt = self.config.interpolation_period_s;
        while self.t_s + dt <= now_s + 1e-9 {
            self.tick(self.t_s + dt, dt);
        }
    }

    /// Refuse the next increment fed (the control port's `reject-increment`): as
    /// `mpExRcsIncrementMove` failing for a reason of the controller's own.
    pub fn reject_next_increment(&mut self) {
        self.reject_next = true;
    }

    /// The increment refused since the last call, if any. A refusal has already stopped the
    /// plant ([`Plant::stop`]): the command holds at the last increment accepted.
    pub fn take_rejection(&mut self) -> Option<IncrementRejection> {
        self.rejected.take()
    }

    /// What the controller says to the increment from `prev` to the new command: None (taken)
    /// or why it refuses it (past a joint limit, or a step over the speed limit in one period).
    fn judge_increment(&mut self, prev: &JointVector) -> Option<IncrementRejection> {
        if self.cmd_q == *prev {
            return None;
        }
        if std::mem::take(&mut self.reject_next) {
            return Some(IncrementRejection::Injected);
        }
        let dt = self.config.interpolation_period_s;
        for (joint, l) in self.limits.iter().enumerate() {
            let q_rad = self.cmd_q[joint];
            if !l.contains(q_rad) {
                return Some(IncrementRejection::PastLimit {
                    joint,
                    q_rad,
                    lower_rad: l.lower_rad,
                    upper_rad: l.upper_rad,
                });
            }
            let step_rad = (q_rad - prev[joint]).abs();
            let max_step_rad = crate::motoros::wire::motion_rules::max_increment_rad(l.velocity_rad_s, dt);
            if step_rad > max_step_rad * (1.0 + 1e-9) {
                return Some(IncrementRejection::Step { joint, step_rad, max_step_rad });
            }
        }
        None
    }

    fn interpolate(&mut self, t: f64) {
        loop {
            if self.active.is_none() {
                match self.queue.front() {
                    Some(s) if s.earliest_start_s <= t => {
                        let segment = self.queue.pop_front().expect("front exists");
                        let start_s = if segment.earliest_start_s <= self.free_since_s + 1e-9 {
                            // Queued in time: on from where the motion before it ended.
                            self.free_since_s
                        } else {
                            // Picked up now, its first entry fed on the next tick.
                            let dt = self.config.interpolation_period_s;
                            t + dt - f64::from(segment.inc.first_ms) / 1000.0
                        };
                        self.active = Some(Active { segment, start_s });
                    }
                    _ => {
                        self.cmd_qd = JointVector::zeros();
                        return;
                    }
                }
            }
            let a = self.active.as_ref().expect("active set above");
            let tau = t - a.start_s;
            if tau <= 1e-9 {
                // Picked up on this tick (or starting on it): nothing of it fed yet.
                return;
            }
            let s = &a.segment;
            if tau >= s.duration_s {
                self.cmd_q = s.q1;
                self.cmd_qd = s.qd1;
                self.free_since_s = a.start_s + s.duration_s;
                self.active = None;
                continue;
            }
            let (q, qd) = hermite(&s.q0, &s.qd0, &s.q1, &s.qd1, s.duration_s, tau);
            self.cmd_q = q;
            self.cmd_qd = qd;
            return;
        }
    }

    fn tick(&mut self, t: f64, dt: f64) {
        if self.feeding {
            let prev = self.cmd_q;
            self.interpolate(t);
            if let Some(why) = self.judge_increment(&prev) {
                // Refused: not applied, and the firmware stops (bMpIncMoveError).
                self.cmd_q = prev;
                self.stop();
                self.rejected = Some(why);
            }
        } else {
            // No increments: every timing moves on by one period, so the motion resumes
            // where it stopped.
            if let Some(a) = &mut self.active {
                a.start_s += dt;
            }
            for s in &mut self.queue {
                s.earliest_start_s += dt;
            }
            self.free_since_s += dt;
            self.cmd_qd = JointVector::zeros();
        }
        if self.active.is_none() && self.queue.is_empty() {
            // The firmware produces no more increments: the command stands still.
            self.cmd_qd = JointVector::zeros();
        }
        self.servo.tick(self.cmd_q);
        self.t_s = t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Chain;

    fn plant(config: PlantConfig) -> Plant {
        Plant::new(config, Chain::motomini().unwrap().limits().clone(), JointVector::zeros(), 0.0)
    }

    fn no_lag() -> PlantConfig {
        PlantConfig { servo_time_constant_s: 0.0, transport_latency_s: 0.0, ..PlantConfig::default() }
    }

    #[test]
    fn defaults_validate_and_bad_values_are_named() {
        assert!(PlantConfig::default().validate().is_ok());
        let bad = PlantConfig { transport_latency_s: -0.1, ..PlantConfig::default() };
        let e = bad.validate().unwrap_err();
        assert_eq!(e.field, "transport_latency_s");
        assert!(e.to_string().starts_with("transport_latency_s = "), "{e}");
    }

    #[test]
    fn motion_starts_after_the_latency_and_reaches_the_point_on_time() {
        let mut p = plant(PlantConfig { servo_time_constant_s: 0.0, ..PlantConfig::default() });
        p.begin_motion();
        // Arrives at 0: interpolated from the first tick on, acted on 0.18 s later.
        p.push(JointVector::repeat(0.1), JointVector::zeros(), 0.5, 0.0);
        p.advance_to(0.176);
        assert_eq!(p.q(), JointVector::zeros(), "moved before the latency");
        p.advance_to(0.2);
        assert!(p.q()[0] > 0.0);
        p.advance_to(0.68);
        assert!((p.q()[0] - 0.1).abs() < 1e-9);
        p.advance_to(1.0);
        assert!(!p.in_motion());
    }

    #[test]
    fn servo_lag_is_first_order() {
        let tau = 0.02;
        // A step is no command a controller follows at its braking limit: lifted here.
        let mut p = plant(PlantConfig {
            servo_time_constant_s: tau,
            transport_latency_s: 0.0,
            brake_accel_rad_s2: 1e6,
            ..PlantConfig::default()
        });
        p.begin_motion();
        // A step of the command (segment of one period), then measure the lag.
        p.push(JointVector::repeat(0.01), JointVector::zeros(), 0.004, 0.0);
        // The command steps in the first period; after one time constant of ticks (the first
        // included) a first-order lag has covered 1 - 1/e of the step.
        p.advance_to(tau);
        let covered = p.q()[0] / 0.01;
        assert!((covered - (1.0 - (-1.0f64).exp())).abs() < 0.01, "covered {covered}");
    }

    #[test]
    fn consecutive_segments_wait_for_each_other_and_hold_when_starved() {
        let mut p = plant(no_lag());
        p.begin_motion();
        p.push(JointVector::repeat(0.1), JointVector::zeros(), 0.2, 0.0);
        p.advance_to(0.5); // done at 0.2, holds
        assert!((p.q()[2] - 0.1).abs() < 1e-12);
        assert!(!p.is_busy());
        p.push(JointVector::repeat(0.2), JointVector::zeros(), 0.2, 0.5);
        p.advance_to(0.6);
        assert!(p.q()[2] > 0.1 && p.q()[2] < 0.2);
        p.advance_to(0.72);
        assert!((p.q()[2] - 0.2).abs() < 1e-12);
    }

    #[test]
    fn an_increment_over_the_speed_limit_or_past_a_joint_limit_is_refused_never_clamped() {
        let chain = Chain::motomini().unwrap();
        // 2 rad in 0.1 s on every axis is far above every max speed: the first increment is
        // refused, the plant stops where it was.
        let mut p = plant(no_lag());
        p.push(JointVector::repeat(2.0), JointVector::zeros(), 0.1, 0.0);
        p.advance_to(0.1);
        match p.take_rejection() {
            Some(IncrementRejection::Step { step_rad, max_step_rad, .. }) => assert!(step_rad > max_step_rad),
            other => panic!("{other:?}"),
        }
        assert_eq!(p.take_rejection(), None, "collected once");
        assert!(!p.is_busy());
        // The cubic starts at rest: its first increments are small enough, then one is not.
        assert!(p.commanded_q().amax() < 0.05, "held at the last increment taken: {}", p.commanded_q());
        // Slowly past joint 2's (L) upper limit: refused at the tick that would cross it.
        let upper = chain.limits()[1].upper_rad;
        let mut p = plant(no_lag());
        p.push(JointVector::new(0.0, upper + 0.05, 0.0, 0.0, 0.0, 0.0), JointVector::zeros(), 2.0 * upper + 1.0, 0.0);
        p.advance_to(2.0 * upper + 2.0);
        match p.take_rejection() {
            Some(e @ IncrementRejection::PastLimit { joint: 1, q_rad, .. }) => {
                assert!(q_rad > upper);
                assert!(e.to_string().starts_with("joint 2: increment to "), "{e}");
            }
            other => panic!("{other:?}"),
        }
        assert!(chain.within_limits(&p.commanded_q()) && p.commanded_q()[1] > upper - 0.01);
        assert!(chain.within_limits(&p.q()));
        // On request: the next increment, whatever it is.
        let mut p = plant(no_lag());
        p.reject_next_increment();
        p.advance_to(0.1);
        assert_eq!(p.take_rejection(), None, "no increment fed, none refused");
        p.push(JointVector::repeat(0.01), JointVector::zeros(), 0.5, 0.1);
        p.advance_to(0.2);
        assert_eq!(p.take_rejection(), Some(IncrementRejection::Injected));
        assert_eq!(p.commanded_q(), JointVector::zeros());
    }

    #[test]
    fn stop_holds_the_command_and_the_axes_come_to_rest() {
        let mut p = plant(PlantConfig::default());
        p.begin_motion();
        p.push(JointVector::repeat(0.5), JointVector::zeros(), 1.0, 0.0);
        p.advance_to(0.5);
        let held = p.commanded_q();
        p.stop();
        p.advance_to(1.5);
        assert_eq!(p.commanded_q(), held);
        assert!((p.q() - held).amax() < 1e-9);
        assert!(!p.in_motion());
    }

    #[test]
    fn neither_a_stop_nor_a_hold_cancels_the_dead_time_and_the_axes_rest_where_rest_q_says() {
        for hold in [false, true] {
            let mut p = plant(PlantConfig::default());
            p.push(JointVector::repeat(0.5), JointVector::zeros(), 1.0, 0.0);
            p.advance_to(0.5);
            let (at, rest) = (p.q(), p.commanded_q());
            if hold {
                p.set_feeding(false);
            } else {
                p.stop();
            }
            assert_eq!(p.rest_q(), rest);
            assert!((rest - at).amax() > 0.05, "the dead time's motion is committed: {}", (rest - at).amax());
            p.advance_to(0.52);
            assert!(p.in_motion() && p.q()[0] > at[0], "moves on after the stop");
            p.advance_to(2.0);
            assert!((p.q() - rest).amax() < 1e-9, "rests where rest_q said");
            assert_eq!(p.commanded_q(), rest);
            // Held, the rest of the segment still waits in the queue.
            assert_eq!(p.in_motion(), hold);
        }
    }

    #[test]
    fn noise_is_added_to_measurements_only() {
        let mut p = plant(PlantConfig { position_noise_rad: 1e-3, ..PlantConfig::default() });
        let (q, _) = p.measure();
        assert!(q.amax() > 0.0);
        assert_eq!(p.q(), JointVector::zeros());
    }

    #[test]
    fn without_feeding_the_command_holds_and_the_motion_resumes_where_it_stopped() {
        let mut a = plant(no_lag());
        let mut b = plant(no_lag());
        for p in [&mut a, &mut b] {
            p.push(JointVector::repeat(0.2), JointVector::zeros(), 1.0, 0.0);
            p.advance_to(0.4);
        }
        b.set_feeding(false);
        let held = b.commanded_q();
        b.advance_to(1.4);
        assert_eq!(b.commanded_q(), held);
        assert!((b.queued_motion_s() - a.queued_motion_s()).abs() < 1e-9, "nothing consumed while held");
        b.set_feeding(true);
        // b is a, one second later.
        for k in 1..=200 {
            let dt = 0.004 * k as f64;
            a.advance_to(0.4 + dt);
            b.advance_to(1.4 + dt);
            assert!((a.commanded_q() - b.commanded_q()).amax() < 1e-12, "at +{dt} s");
        }
        assert!(!b.is_busy());
    }

    #[test]
    fn truncating_keeps_the_first_seconds_of_the_path_exactly() {
        let mut a = plant(no_lag());
        a.push(JointVector::repeat(0.1), JointVector::repeat(0.2), 0.5, 0.0);
        a.push(JointVector::repeat(0.3), JointVector::zeros(), 0.5, 0.0);
        a.advance_to(0.2);
        let mut b = a.clone();
        // 0.3 s left of the first segment, 0.2 s of the second kept.
        let dropped = b.truncate_motion(0.5);
        assert!((dropped - 0.3).abs() < 1e-12, "{dropped}");
        assert!((b.queued_motion_s() - 0.5).abs() < 1e-12);
        for k in 1..=125 {
            let t = 0.2 + 0.004 * k as f64;
            a.advance_to(t);
            b.advance_to(t);
            if t <= 0.7 + 1e-9 {
                assert!((a.commanded_q() - b.commanded_q()).amax() < 1e-9, "same path at {t}");
            }
        }
        let (tail_q, _) = b.tail();
        assert_eq!(b.commanded_q(), tail_q, "stops at the cut");
        assert!(!b.is_busy());
        assert!(b.commanded_q()[0] < 0.3 - 1e-3);
        // Keeping more than there is drops nothing; keeping 0 drops all that is left.
        let mut c = plant(no_lag());
        c.push(JointVector::repeat(0.1), JointVector::zeros(), 0.5, 0.0);
        assert_eq!(c.truncate_motion(1.0), 0.0);
        assert!((c.truncate_motion(0.0) - 0.5).abs() < 1e-12);
    }

    /// MotoROS' entries (increments.rs): a partial entry plays in one tick with the next
    /// segment's first entry when that one is queued in time (the arm keeps the segments' time),
    /// and alone when nothing follows; a segment picked up on an empty queue is fed from the tick
    /// after, its first entry at the leftover.
    #[test]
    fn partial_entries_merge_with_the_next_and_play_alone_when_starved() {
        let (a1, a2) = (JointVector::repeat(0.01), JointVector::repeat(0.02));
        let mut p = plant(no_lag());
        p.start_trajectory();
        p.push(a1, JointVector::repeat(0.4), 0.025, 0.0);
        p.push(a2, JointVector::zeros(), 0.025, 0.0);
        assert_eq!(p.queued_entries(), 14);
        p.advance_to(0.028);
        // Ticks 4..24 ms: 6 entries; the tick at 28 ms takes the partial one (25) and 28.
        assert_eq!(p.queued_entries(), 6);
        let (q, _) = hermite(&a1, &JointVector::repeat(0.4), &a2, &JointVector::zeros(), 0.025, 0.003);
        assert!((p.commanded_q() - q).amax() < 1e-12, "on at the segments' own time");
        // Starved: one segment, its partial entry alone on the tick at 28 ms.
        let mut s = plant(no_lag());
        s.start_trajectory();
        s.push(a1, JointVector::zeros(), 0.025, 0.0);
        s.advance_to(0.028);
        assert_eq!((s.queued_entries(), s.commanded_q()), (0, a1));
        // The next picked up on the tick at 32 ms, fed from 36 ms at its first entry (3 ms in).
        s.push(a2, JointVector::zeros(), 0.025, 0.029);
        s.advance_to(0.032);
        assert_eq!((s.queued_entries(), s.commanded_q()), (7, a1));
        s.advance_to(0.036);
        let (q, _) = hermite(&a1, &JointVector::zeros(), &a2, &JointVector::zeros(), 0.025, 0.003);
        assert!((s.commanded_q() - q).amax() < 1e-12);
        assert_eq!(s.queued_entries(), 6);
    }
}
