//! The tracking loop of Smooth Trajectory Generation, without ROS: one call per control period.
//!
//! Phases: `Approach` (the reference clock waits while the arm closes on the reference's
//! position at the paused time, at most `max_correction` fast), `Track` (the clock runs),
//! `Hold` (the reference ended: hold the goal until the arm settles within the goal tolerance
//! for `settle_s`), `Done`.
//!
//! Every [`Tracker::step`]:
//! 1. delay d in use: the online estimate (`auto`), 0 (`off`) or a fixed value;
//! 2. predicted state `q_pred` (Smith predictor, see [`super::latency`]);
//! 3. reference on the command timeline, `τ = t_prev_cmd - origin` (`origin`: wall time at
//!    which the first tracking command, aimed at reference time 0, was sent): `p_d(τ), v_d(τ)`
//!    and, when the reference has an orientation track (the data file's rpy columns,
//!    [`crate::reference`]), `R_d(τ), ω_d(τ)`; without one, the held orientation `R_d` and
//!    `ω_d = 0`. The arm executes a command d later, so a measurement
//!    stamped t belongs to reference time `t - origin - d`: the commands run d ahead of the arm
//!    (the lookahead), and the reference clock, as the arm lives it, starts when the arm starts.
//!    A change of the estimate d relabels the measurements; it never makes the commands jump.
//!    Before the first estimate, the first measurement that shows the arm moving gives the
//!    delay: its stamp less the time at which the commands had moved as far;
//! 4. task error `e = [p_d - p(q_pred); e_o(R_d, R(q_pred))]` (eq. 22), task velocity
//!    `f [v_d; ω_d] + K e` (eq. 23 with the feed-forward twist), `[v_d; ω_d]` the reference's
//!    motion over the step from τ to τ + Δt (`(p_d(τ + Δt) - p_d(τ)) / Δt`, see
//!    `feedforward_twist`), so that eq. 21 moves the command as the reference moves;
//! 5. σ_min of `J(q_pred)`, damping from the singularity rule, `q_dot = J* v` (eq. 19, 23);
//!    halt if σ < halt and the step lowers σ;
//! 6. joint limits on the commanded velocity and position, and the acceleration limit from the
//!    last command's velocity ([`crate::arm::limits`], `JointLimiter::limit_smooth`); `q_cmd += q_dot Δt` (eq. 21).
//!
//! The commanded position is integrated on itself (eq. 21 on `q_cmd`), and the feedback enters
//! only through `e` on the predicted state: a plant offset is integrated away, and a wrong
//! delay estimate gives a bounded transient rather than a drift.

use nalgebra::{Matrix3, Vector3, Vector6};
use thiserror::Error;

use super::latency::{DelayEstimator, EstimatorConfig, EstimatorConfigError};
use super::proximity::ProximityScale;
use super::task::{dls_refined, task_error, task_velocity, Gains, GainsError};
use crate::arm::limits::{ActiveLimit, JointLimiter};
use crate::arm::singularity::{smallest_singular_value, SingularityRule, SingularityRuleError};
use crate::dik::guard::{Contact, Guard, GuardStep};
use crate::dik::modes::status::StatusCode;
use crate::kinematics::{Chain, DlsError, Jacobian, JointVector, DOF};
use crate::reference::{rotation_vector_of, Desired, Reference};

/// A joint moved this far (rad) from where it was when the reference clock started: the arm has
/// started to move (far above encoder noise, ~1e-5 rad; reached a few ms after motion onset).
pub const ONSET_RAD: f64 = 1e-3;

mod avoid;
mod config;
mod cycle;
mod phases;

pub use config::{Avoidance, LatencyMode, LatencyModeError, TrackerConfig, TrackerConfigError};
pub use cycle::{CollisionHold, Cycle, Measured, Phase, TrackerError, TrackerFault};

/// The loop's state.
pub struct Tracker {
    chain: Chain,
    reference: Reference,
    /// R_d held when the reference has no orientation track.
    rotation_desired: Matrix3<f64>,
    limiter: JointLimiter,
    config: TrackerConfig,
    estimator: DelayEstimator,
    q_cmd: JointVector,
    /// The joint velocity of the last command, `(q_cmd - previous q_cmd) / Δt` (rad/s): where
    /// the acceleration limit starts from (zero at a stream's start).
    qdot_cmd: JointVector,
    last_cmd_s: f64,
    measurement: Option<(f64, JointVector)>,
    phase: Phase,
    /// Wall time of reference time 0 on the command timeline.
    origin_s: Option<f64>,
    paused_reference_s: f64,
    settled_since_s: Option<f64>,
    approach_since_s: f64,
    deviating_cycles: usize,
    /// Command-to-motion delay from the first measurement after the clock started that shows
    /// the arm moving (s): its stamp less the time at which the commands had moved as far.
    onset_delay_s: Option<f64>,
    /// Joint positions and wall time when the clock started.
    q_at_origin: JointVector,
    clock_started_s: f64,
    cycles: usize,
    /// The whole-arm clearance guard every command passes, and its verdict on the last one.
    guard: Option<Guard>,
    guard_step: Option<GuardStep>,
    /// When the guard started holding the arm.
    halted_since_s: Option<f64>,
    /// Damp mode's dampers (with a guard), and what they did in the last cycle.
    dampers: Option<crate::dik::law::damper::Dampers>,
    avoiding: Option<avoid::Avoiding>,
    /// Scale mode's law (with a guard), and the scale it gave the last command (1: none).
    proximity: Option<ProximityScale>,
    proximity_scale: f64,
}

impl Tracker {
    /// `rotation_desired`: the orientation R_d (base frame) held over the path when `reference`
    /// has no orientation track; with one, the track's R_d(t) is used and this is not.
    pub fn new(
        chain: Chain,
        reference: Reference,
        rotation_desired: Matrix3<f64>,
        limiter: JointLimiter,
        config: TrackerConfig,
    ) -> Result<Tracker, TrackerError> {
        config.validate()?;
        let estimator = DelayEstimator::new(config.estimator);
        Ok(Tracker {
            chain,
            reference,
            rotation_desired,
            limiter,
            config,
            estimator,
            q_cmd: JointVector::zeros(),
            qdot_cmd: JointVector::zeros(),
            last_cmd_s: 0.0,
            measurement: None,
            phase: Phase::Idle,
            origin_s: None,
            paused_reference_s: 0.0,
            settled_since_s: None,
            approach_since_s: 0.0,
            deviating_cycles: 0,
            onset_delay_s: None,
            q_at_origin: JointVector::zeros(),
            clock_started_s: 0.0,
            cycles: 0,
            guard: None,
            guard_step: None,
            halted_since_s: None,
            dampers: None,
            avoiding: None,
            proximity: None,
            proximity_scale: 1.0,
        })
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Wall time at which the reference clock read 0, if it started.
    /// (As the arm lives it: the command timeline's origin plus the delay in use.)
    pub fn clock_start_s(&self) -> Option<f64> {
        self.origin_s.map(|o| o + self.latency_s())
    }

    /// Reference time of the latest command on the command timeline (s; 0 before the clock
    /// starts).
    fn command_time_s(&self) -> f64 {
        self.origin_s.map(|o| self.last_cmd_s - o).unwrap_or(0.0)
    }

    /// The longest delay the mode allows (s): the estimator's range, or the fixed delay.
    fn longest_delay_s(&self) -> f64 {
        match self.config.latency {
            LatencyMode::Fixed(d) => d.max(self.config.estimator.max_delay_s),
            _ => self.config.estimator.max_delay_s,
        }
    }

    /// The online estimate (s), whatever the mode.
    pub fn latency_estimate_s(&self) -> Option<f64> {
        self.estimator.estimate_s()
    }

    /// Delay in use (s).
    pub fn latency_s(&self) -> f64 {
        match self.config.latency {
            // Before the first estimate: while the arm has not responded yet, the delay is at
            // least the time since the first tracking command; once it has moved, the delay of
            // the first measurement that shows motion (its stamp less the time at which the
            // commands had moved as far: the stamp less the first command's time would label
            // that measurement reference time 0, although the arm is already up to a sample
            // period of motion, ~1.3 mm on the paper path, past the start).
            LatencyMode::Auto { prior_s } => {
                self.estimator.estimate_s().unwrap_or_else(|| match (self.origin_s, self.onset_delay_s) {
                    (Some(_), Some(onset_delay)) => onset_delay,
                    (Some(origin), None) => prior_s.max(self.last_cmd_s - origin),
                    (None, _) => prior_s,
                })
            }
            LatencyMode::Off => 0.0,
            LatencyMode::Fixed(d) => d,
        }
    }

    /// Feeds a joint measurement (stamp on the same clock as `step`'s `now_s`).
    pub fn on_measurement(&mut self, stamp_s: f64, q_rad: &JointVector) {
        self.measurement = Some((stamp_s, *q_rad));
        self.estimator.record_measurement(stamp_s, q_rad);
    }

    /// Opens a stream at the measured position: returns the start point (to send with zero
    /// velocity). After a stop, the run resumes: approach, then the clock continues.
    pub fn begin(&mut self, now_s: f64) -> Result<JointVector, TrackerError> {
        let (_, q) = self.measurement.ok_or(TrackerError::NoMeasurement)?;
        self.begin_at(now_s, &q)
    }

    /// Like [`Tracker::begin`] from a given start position `q` (rad): the node passes the mean
    /// of the last joint states at rest, so measurement noise does not put the start point off
    /// the arm's true position (MotoROS wants it within 30 encoder pulses).
    pub fn begin_at(&mut self, now_s: f64, q: &JointVector) -> Result<JointVector, TrackerError> {
        let q = *q;
        self.measurement.ok_or(TrackerError::NoMeasurement)?;
        if !self.chain.within_limits(&q) {
            return Err(TrackerFault::OutsideLimits { q_rad: q.into() }.into());
        }
        self.q_cmd = q;
        self.qdot_cmd = JointVector::zeros();
        self.last_cmd_s = now_s;
        self.estimator.reset_histories();
        self.estimator.record_command(now_s, &q);
        self.settled_since_s = None;
        self.approach_since_s = now_s;
        self.deviating_cycles = 0;
        if self.phase != Phase::Done {
            self.phase = Phase::Approach;
        }
        self.origin_s = None;
        Ok(q)
    }

    /// The stream was stopped (by the node): remember where the reference clock was.
    /// Every later command passes `guard` (the online whole-arm clearance guard,
    /// [`crate::dik::guard`]): a step it slows is sent slowed and the reference clock slowed by the
    /// same factor (the path is kept, its timing stretched, as MoveIt Servo scales the
    /// velocity); a step it halts is not sent (the last command is repeated) and the clock
    /// waits. Held longer than `collision_halt_timeout_s`: [`TrackerError::Collision`].
    /// In damp mode ([`Avoidance::Damp`]) the dampers keep the guard's margin plus
    /// [`crate::dik::law::damper::DEFAULT_STOP_ABOVE_MARGIN_M`]; an influence distance not
    /// beyond that is refused ([`TrackerConfigError::Avoidance`]).
    pub fn set_guard(&mut self, guard: Guard) -> Result<(), TrackerConfigError> {
        self.dampers = avoid::dampers_for(&self.config.avoidance, &guard)?;
        self.proximity = avoid::proximity_for(&self.config.avoidance)?;
        self.guard = Some(guard);
        Ok(())
    }

    /// The guard, e.g. to replace its live spheres.
    pub fn guard_mut(&mut self) -> Option<&mut Guard> {
        self.guard.as_mut()
    }

    /// The guard's verdict on the last command (None without a guard or before a step).
    pub fn guard_step(&self) -> Option<&GuardStep> {
        self.guard_step.as_ref()
    }

    pub fn pause(&mut self, now_s: f64) {
        if let Some(start) = self.clock_start_s() {
            // Where the arm is on the reference (its queued commands are dropped by the stop).
            self.paused_reference_s = (now_s - start).clamp(0.0, self.reference.duration_s());
        }
        self.origin_s = None;
        if self.phase != Phase::Done {
            self.phase = Phase::Idle;
        }
    }

    /// What the reference asks for at reference time `t_s` (with the held R_d when it has no
    /// orientation track): `(p_d, v_d, R_d, ω_d)`.
    fn desired_at(&self, t_s: f64) -> (Desired, Matrix3<f64>) {
        let d = self.reference.sample_at(t_s);
        let r_d = d.rotation_or(&self.rotation_desired);
        (d, r_d)
    }

    /// The feed-forward twist `[v_d; ω_d]` of eq. 23 for the step from reference time `tau_s`
    /// (`now`: the reference there) to `tau_s + dt_s`, the time the new command stands for: the
    /// reference's own motion over the step, `v_d = (p_d(τ + Δt) - p_d(τ)) / Δt` and
    /// `ω_d = log(R_d(τ + Δt) R_d(τ)^T) / Δt`. Eq. 21's step `q_cmd += q_dot Δt` then moves the
    /// command exactly as the reference moves (to first order in J), also over a step that
    /// straddles a change of the one-sided segment velocity (a data-file point, the goal): the
    /// reference's velocity at τ alone would carry the command past the goal by up to
    /// `|v_i| Δt` (1.1 mm at 44 mm/s, the paper path's last segment) when τ falls a little
    /// before its last sample, as the loop's period jitter makes it do. Inside a segment both
    /// are the segment's v_i (ω_i). No allocation.
    fn feedforward_twist(&self, tau_s: f64, dt_s: f64, now: &Desired) -> Vector6<f64> {
        if !(dt_s > 0.0) {
            let (v, w) = (now.velocity_m_s, now.angular_velocity_rad_s());
            return Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
        }
        let next = self.reference.sample_at(tau_s + dt_s);
        let v = (next.position_m - now.position_m) / dt_s;
        let w = match (&now.orientation, &next.orientation) {
            (Some(a), Some(b)) => rotation_vector_of(&(b.rotation * a.rotation.inverse())) / dt_s,
            _ => Vector3::zeros(),
        };
        Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    }

    /// The actual arm against the reference, from the latest measurement: position and
    /// orientation error against `p_d(t)`, `R_d(t)` at the measurement's reference time.
    pub fn measured(&self) -> Option<Measured> {
        let (stamp_s, q) = self.measurement?;
        let pose = self.chain.forward(&q);
        let reference_time_s = self.clock_start_s().map(|s| stamp_s - s);
        let (desired, r_d) = self.desired_at(reference_time_s.unwrap_or(self.paused_reference_s));
        let error = task_error(&desired.position_m, &r_d, &pose);
        Some(Measured {
            stamp_s,
            reference_time_s,
            desired_position_m: desired.position_m,
            desired_rotation: r_d,
            actual_position_m: pose.translation.vector,
            error,
            goal_distance_m: (self.reference.goal_m() - pose.translation.vector).norm(),
        })
    }

    /// One control period: `now_s` the wall time, `dt_s` the time between this point and the
    /// previous one (the stream's `time_from_start` step). Call after [`Tracker::begin`].
    pub fn step(&mut self, now_s: f64, dt_s: f64) -> Result<Cycle, TrackerError> {
        let (t_meas, q_meas) = self.measurement.ok_or(TrackerError::NoMeasurement)?;
        let (d, q_pred) = self.predict(t_meas, &q_meas);
        self.watchdog(t_meas, &q_meas)?;
        self.place_obstacles(now_s, dt_s, d, t_meas, &q_meas)?;
        let (tau, desired, r_d, v_desired) = self.reference_on_command_timeline(dt_s);
        let (pose, jacobian) = self.chain.forward_and_jacobian(&q_pred);
        // Eq. 22 against R_d(τ); the feed-forward twist of eq. 23 over this step.
        let error = task_error(&desired.position_m, &r_d, &pose);
        let twist = task_velocity(&self.config.gains, &v_desired, &error, self.config.max_correction);
        let mut command = self.command(&q_pred, &jacobian, &twist, dt_s)?;
        self.guard_command(&mut command, now_s, dt_s)?;
        self.qdot_cmd = (command.q_next - self.q_cmd) / dt_s;
        self.q_cmd = command.q_next;
        self.last_cmd_s = now_s;
        self.estimator.record_command(now_s, &self.q_cmd);
        self.advance_phase(now_s, t_meas, &q_meas, &error)?;
        if command.status == StatusCode::NoWarning {
            command.status = match self.phase {
                Phase::Approach => StatusCode::ApproachingStart,
                Phase::Hold => StatusCode::HoldingGoal,
                Phase::Done => StatusCode::Done,
                _ => StatusCode::NoWarning,
            };
        }
        Ok(Cycle {
            q_rad: self.q_cmd,
            qdot_rad_s: command.qdot,
            status: command.status,
            limiting_joint: command.limiting_joint,
            velocity_scale: command.velocity_scale,
            min_singular_value: command.sigma,
            damping: command.damping,
            latency_s: d,
            reference_time_s: tau,
            clearance_m: command.clearance_m,
        })
    }

    /// Counts the cycle, updates the delay estimate every `estimate_every` cycles and predicts
    /// the arm's joints now: `(delay in use, prediction)`. Auto mode before the arm has
    /// responded: the delay is unknown, so the measurement cannot be matched to a command; the
    /// arm started at rest on the first command, and the best prediction is the command itself.
    fn predict(&mut self, t_meas: f64, q_meas: &JointVector) -> (f64, JointVector) {
        self.cycles += 1;
        if self.cycles % self.config.estimate_every == 0 {
            self.estimator.update();
        }
        let d = self.latency_s();
        let q_pred = if matches!(self.config.latency, LatencyMode::Auto { .. }) && self.estimator.estimate_s().is_none()
        {
            self.q_cmd
        } else {
            self.estimator.predict(&self.q_cmd, t_meas, q_meas, d)
        };
        (d, q_pred)
    }

    /// Watchdog: the arm against what it was commanded one estimated delay ago; before the
    /// first estimate, an arm that has not moved at all while the commands of the largest
    /// delay considered already had. Either for `deviation_cycles` cycles in a row: fault.
    fn watchdog(&mut self, t_meas: f64, q_meas: &JointVector) -> Result<(), TrackerError> {
        let deviation = match self.estimator.estimate_s() {
            Some(d_est) => self.estimator.commands().at(t_meas - d_est).map(|c| (q_meas - c).amax()).unwrap_or(0.0),
            None => match (
                self.estimator.commands().get(0),
                self.estimator.commands().at(t_meas - self.config.estimator.max_delay_s),
            ) {
                ((_, q_start), Some(c_old)) if (q_meas - q_start).amax() < self.config.estimator.min_motion_rad => {
                    (c_old - q_start).amax()
                }
                _ => 0.0,
            },
        };
        if deviation > self.config.max_deviation_rad {
            self.deviating_cycles += 1;
            if self.deviating_cycles >= self.config.deviation_cycles {
                return Err(TrackerFault::NotFollowing {
                    deviation_rad: deviation,
                    cycles: self.deviating_cycles,
                    limit_rad: self.config.max_deviation_rad,
                }
                .into());
            }
        } else {
            self.deviating_cycles = 0;
        }
        Ok(())
    }

    /// The reference on the command timeline: `(τ, p_d, R_d, feed-forward twist)` at the time
    /// of the last command; at rest at the paused reference time while the clock waits.
    fn reference_on_command_timeline(&self, dt_s: f64) -> (f64, Desired, Matrix3<f64>, Vector6<f64>) {
        match (self.phase, self.origin_s) {
            (Phase::Track | Phase::Hold, Some(origin)) => {
                let tau = self.last_cmd_s - origin;
                let (d, r_d) = self.desired_at(tau);
                let v = self.feedforward_twist(tau, dt_s, &d);
                (tau, d, r_d, v)
            }
            _ => {
                let (d, r_d) = self.desired_at(self.paused_reference_s);
                (self.paused_reference_s, d.at_rest(), r_d, Vector6::zeros())
            }
        }
    }

    /// The command of the law: the damped joint velocity for `twist` at the predicted joints
    /// (damping and halt by the singularity rule), then the joint limiter's scaling.
    fn command(
        &mut self,
        q_pred: &JointVector,
        jacobian: &Jacobian,
        twist: &Vector6<f64>,
        dt_s: f64,
    ) -> Result<Command, TrackerError> {
        let sigma = smallest_singular_value(jacobian);
        let damping = self.config.singularity.damping(sigma, self.config.gains.damping);
        let refinement = self.config.dls_refinement;
        let mut qdot = dls_refined(jacobian, damping, twist, refinement).map_err(TrackerFault::Dls)?;
        let mut status = StatusCode::NoWarning;
        // Damp mode first: the singularity rule judges the velocity that is sent.
        if let Some((q, code)) = self.avoid(jacobian, damping, &qdot, dt_s) {
            qdot = q;
            status = code;
        }
        if let Some(code) = self.scale_near_obstacles(&mut qdot) {
            status = code;
        }
        if sigma < self.config.singularity.warn {
            if status == StatusCode::NoWarning {
                status = StatusCode::DecelerateForApproachingSingularity;
            }
            if sigma < self.config.singularity.halt {
                let sigma_next = smallest_singular_value(&self.chain.jacobian(&(q_pred + qdot * dt_s)));
                if sigma_next < sigma {
                    qdot = JointVector::zeros();
                    status = StatusCode::HaltForSingularity;
                    self.avoiding = None;
                }
            }
        }
        let limited = self.limiter.limit_smooth(&self.q_cmd, &self.qdot_cmd, &qdot, dt_s);
        let mut limiting_joint = None;
        match limited.active {
            ActiveLimit::Position(i) if limited.scale < 1.0 => {
                status = StatusCode::JointBound;
                limiting_joint = Some(i);
            }
            ActiveLimit::Velocity(i) if limited.scale < 1.0 => {
                if status != StatusCode::HaltForSingularity {
                    status = StatusCode::VelocityLimit;
                }
                limiting_joint = Some(i);
            }
            _ => {}
        }
        Ok(Command {
            q_next: self.q_cmd + limited.qdot_rad_s * dt_s,
            qdot: limited.qdot_rad_s,
            status,
            limiting_joint,
            velocity_scale: limited.scale,
            clearance_m: f64::NAN,
            sigma,
            damping,
        })
    }

    /// The guard's obstacles for this cycle, when there is a guard: the measured arm `q_meas`
    /// (at `t_meas`) against them where they were then, a link within the margin ending the run
    /// ([`TrackerError::Contact`]); then the live ones placed at the bound of where they can be
    /// while this command is carried out: from `now_s` for the delay in use `delay_s`, the period
    /// and the servo's settling ([`GuardConfig::servo_settle_s`](crate::dik::guard::GuardConfig::servo_settle_s)).
    fn place_obstacles(
        &mut self,
        now_s: f64,
        dt_s: f64,
        delay_s: f64,
        t_meas: f64,
        q_meas: &JointVector,
    ) -> Result<(), TrackerError> {
        let Some(guard) = &mut self.guard else {
            return Ok(());
        };
        if let Some(contact) = guard.contact(q_meas, t_meas) {
            return Err(TrackerError::Contact(Box::new(contact)));
        }
        let window_s = guard.config().command_window_s(delay_s, dt_s);
        guard.place_live_over(now_s, now_s + window_s);
        Ok(())
    }

    /// The whole-arm guard's verdict on the command, when there is a guard: its scale, status
    /// and clearance, the reference clock slowed to the guard's pace, and the collision hold's
    /// timeout.
    fn guard_command(&mut self, command: &mut Command, now_s: f64, dt_s: f64) -> Result<(), TrackerError> {
        let Some(guard) = &self.guard else {
            return Ok(());
        };
        let limited_qdot = command.qdot;
        let g = guard.check(&self.q_cmd, &command.q_next, dt_s);
        if let Some(code) = g.status_code() {
            command.status = code;
            command.limiting_joint = None;
        }
        command.clearance_m = g.clearance_m;
        command.velocity_scale *= g.scale;
        command.q_next = g.q_cmd;
        command.qdot = limited_qdot * g.scale;
        // The reference clock runs at the guard's pace: the path waits for the arm.
        if let (Phase::Track | Phase::Hold, Some(origin)) = (self.phase, self.origin_s) {
            // While the dampers steer the arm off the path, the path waits for it.
            // Scale mode: at the pace of the proximity scaling and the guard's together.
            let wait = if self.avoiding.is_some() { 1.0 } else { 1.0 - g.scale * self.proximity_scale };
            self.origin_s = Some(origin + wait * dt_s);
        }
        if g.action.is_halt() {
            command.qdot = JointVector::zeros();
            let since = *self.halted_since_s.get_or_insert(now_s);
            if now_s - since > self.config.collision_halt_timeout_s {
                return Err(CollisionHold {
                    held_s: now_s - since,
                    timeout_s: self.config.collision_halt_timeout_s,
                    step: Box::new(g),
                }
                .into());
            }
        } else {
            self.halted_since_s = None;
        }
        self.guard_step = Some(g);
        Ok(())
    }
}

/// One cycle's command on its way through the singularity rule, the limiter and the guard.
struct Command {
    q_next: JointVector,
    qdot: JointVector,
    status: StatusCode,
    limiting_joint: Option<usize>,
    velocity_scale: f64,
    /// The guard's clearance (NaN without a guard).
    clearance_m: f64,
    /// The Jacobian's smallest singular value and the damping used.
    sigma: f64,
    damping: f64,
}
