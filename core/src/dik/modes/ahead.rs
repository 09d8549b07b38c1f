//! Smooth Trajectory Generation computed ahead (`~mode: trajectory`): the whole joint
//! trajectory of the reference, for one `joint_path_command`, instead of one point per cycle.
//!
//! The loop is the streaming loop itself ([`Tracker`]: task error eq. 22 against `p_d(t)` and
//! `R_d(t)` (the reference's orientation track, or the held orientation), task velocity
//! `f [v_d; ω_d] + K e` (eq. 23 with the feedforward switch), DLS inverse eq. 19 with the singularity
//! rule, [`JointLimiter`] velocity fraction, acceleration limit and joint-limit braking, step
//! eq. 21), closed on an
//! ideal plant: no latency, no servo lag, no noise, the arm at every commanded point at its
//! time, i.e. the joint positions integrate the commanded velocity exactly,
//! `q_{k+1} = q_k + q_dot_k Δt` (eq. 21 on the arm as on the command). So with latency
//! compensation off the predicted state is the command, and each step is the paper's discrete
//! closed-loop DIK on the model.
//!
//! The trajectory starts at `q_start` (time 0, zero velocity), has one point every `period_s`
//! (the tracker's phases: approach to the path's start if the arm is not there, track, hold the
//! goal) and ends at the first point within the tracker's goal tolerance once the reference has
//! ended (no `settle_s`: a planned point needs no settling), with zero velocity; a trajectory
//! that gets there in no bounded number of samples is an error (the tracker's own approach and
//! goal timeouts, `goal_timeout_s`).
//!
//! Velocity of a point: the mean of the commanded velocities of the steps before and after it
//! (their central difference `(q_{k+1} - q_{k-1}) / 2Δt`). The controller interpolates between
//! points with a cubic through both points' positions and velocities (`motoros::emulator::hermite`); with
//! these velocities that cubic is the C¹ spline the points imply, within the limits since each
//! mean of two limited velocities is; two consecutive points' velocities differ by at most
//! `a_max Δt` (means of steps that do). The first and last points have zero velocity.
//!
//! One allocation for the output (reserved for the reference's length; it grows only if the
//! approach and hold are longer than a second) and those of building the tracker once
//! (chain and reference copies); none per step.

use super::status::StatusCode;
use crate::arm::feasibility::ArmSetup;
use crate::arm::singularity::smallest_singular_value;
use crate::dik::law::tracker::{LatencyMode, Phase, Tracker, TrackerConfig, TrackerError};
use crate::kinematics::{JointVector, DOF};
use crate::reference::{rotation_vector_of, Reference, ReferenceError};

/// One point of the joint trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectorySample {
    /// Time from the trajectory's start (s): k `period_s`.
    pub time_s: f64,
    /// Joint positions (rad).
    pub q_rad: JointVector,
    /// Joint velocities at the point (rad/s): see the module doc; zero at both ends.
    pub qdot_rad_s: JointVector,
    /// Status of the step that reached this point (what the streaming loop would publish).
    pub status: StatusCode,
    /// Scale the joint limits applied to that step's joint velocity (1 = none).
    pub velocity_scale: f64,
    /// Joint that set the scale, if any.
    pub limiting_joint: Option<usize>,
    /// Smallest singular value of the Jacobian, and the DLS damping, of that step.
    pub min_singular_value: f64,
    pub damping: f64,
}

/// The trajectory computed ahead.
#[derive(Clone, Debug, PartialEq)]
pub struct AheadTrajectory {
    /// Points `period_s` apart from time 0; at least two.
    pub samples: Vec<TrajectorySample>,
    /// Trajectory time at which the reference clock reads 0 (s): the approach's end (one
    /// period when the arm starts at the path's start: the first step only closes on it).
    pub reference_start_s: f64,
    /// Spacing of the points (s).
    pub period_s: f64,
}

impl AheadTrajectory {
    /// Time of the last point (s).
    pub fn duration_s(&self) -> f64 {
        self.samples.last().map(|s| s.time_s).unwrap_or(0.0)
    }

    /// Reference time of trajectory time `t_s` (s).
    pub fn reference_time_s(&self, t_s: f64) -> f64 {
        t_s - self.reference_start_s
    }

    /// The point at or before trajectory time `t_s` (the first before 0, the last after the end).
    pub fn sample_at(&self, t_s: f64) -> &TrajectorySample {
        let k = if t_s > 0.0 { (t_s / self.period_s + 1e-9).floor() as usize } else { 0 };
        &self.samples[k.min(self.samples.len() - 1)]
    }

    /// First trajectory time (s) at which a joint is `threshold_rad` away from the first point
    /// (linear between points), None if it never is: where the planned motion crosses the
    /// onset rule the node applies to the measured arm (`tracker::ONSET_RAD`).
    pub fn onset_s(&self, threshold_rad: f64) -> Option<f64> {
        let q0 = self.samples[0].q_rad;
        let k = self.samples.iter().position(|s| (s.q_rad - q0).amax() > threshold_rad)?;
        if k == 0 {
            return Some(0.0);
        }
        let (a, b) = (&self.samples[k - 1], &self.samples[k]);
        // Earliest crossing over the joints, each linear on the segment.
        let mut f_min: f64 = 1.0;
        for j in 0..DOF {
            let (da, db) = ((a.q_rad[j] - q0[j]).abs(), (b.q_rad[j] - q0[j]).abs());
            if db > threshold_rad && db > da {
                f_min = f_min.min(((threshold_rad - da) / (db - da)).clamp(0.0, 1.0));
            }
        }
        Some(a.time_s + f_min * (b.time_s - a.time_s))
    }

    /// Largest `|q_dot_i| / limit_i` over the points and joints.
    pub fn max_velocity_fraction(&self, limits_rad_s: &JointVector) -> f64 {
        self.samples
            .iter()
            .flat_map(|s| (0..DOF).map(move |j| s.qdot_rad_s[j].abs() / limits_rad_s[j]))
            .fold(0.0, f64::max)
    }
}

/// Why [`joint_trajectory`] has no trajectory.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AheadError {
    #[error("period {period_s} s must be in (0, 1]")]
    Period { period_s: f64 },
    /// The start position (rad) has a NaN or infinite joint.
    #[error("start position {q_start_rad:?} is not finite")]
    StartNotFinite { q_start_rad: [f64; DOF] },
    /// The reference with its consistent end (see `with_consistent_end`) is refused.
    #[error("reference: {0}")]
    Reference(#[source] ReferenceError),
    /// The tracker refuses the configuration or the start ([`Tracker::new`], [`Tracker::begin_at`]).
    #[error(transparent)]
    Tracker(#[from] TrackerError),
    /// The tracker's step at `time_s` (s from the start) failed.
    #[error("at {time_s:.3} s of the trajectory: {source}")]
    Step { time_s: f64, source: TrackerError },
    /// The goal was not within the goal tolerance (m, rad) after `samples` samples of `period_s`.
    #[error("the goal is not within the goal tolerance ({tolerance_m} m, {tolerance_rad} rad) after {samples} samples of {period_s} s")]
    NotSettled { tolerance_m: f64, tolerance_rad: f64, samples: usize, period_s: f64 },
}

/// The joint trajectory of `reference` from `q_start_rad`, one point every `period_s`, by the
/// streaming loop's law and limits on an ideal plant (module doc), on `arm` (its chain, its
/// limiter, and the R_d it holds when `reference` has no orientation track; with one, the
/// track's R_d(t) is followed); `config`'s latency setting is ignored (an ideal plant has none).
/// Err names what stopped it: a bad argument, the tracker's fault (start outside the joint
/// limits, start or goal not reached within `goal_timeout_s`), a failed DLS step.
pub fn joint_trajectory(
    arm: &ArmSetup,
    reference: &Reference,
    config: &TrackerConfig,
    q_start_rad: &JointVector,
    period_s: f64,
) -> Result<AheadTrajectory, AheadError> {
    let ArmSetup { chain, rotation_desired, limiter } = *arm;
    if !(period_s.is_finite() && period_s > 0.0 && period_s <= 1.0) {
        return Err(AheadError::Period { period_s });
    }
    if !q_start_rad.iter().all(|v| v.is_finite()) {
        return Err(AheadError::StartNotFinite { q_start_rad: (*q_start_rad).into() });
    }
    let reference = with_consistent_end(reference)?;
    let config = TrackerConfig { latency: LatencyMode::Off, ..config.clone() };
    let (damping0, singularity, goal_tolerance) = (config.gains.damping, config.singularity, config.goal_tolerance);
    // Bound: the tracker's approach timeout, the path, its goal timeout, and a second.
    let duration_s = reference.duration_s();
    let max_steps = ((2.0 * config.goal_timeout_s + duration_s + 1.0) / period_s).ceil() as usize;
    let mut tracker = Tracker::new(chain.clone(), reference, *rotation_desired, limiter.clone(), config)?;

    let mut samples = Vec::with_capacity(((duration_s + 1.0) / period_s).ceil() as usize + 2);
    let sigma0 = smallest_singular_value(&chain.jacobian(q_start_rad));
    tracker.on_measurement(0.0, q_start_rad);
    let q0 = tracker.begin_at(0.0, q_start_rad)?;
    samples.push(TrajectorySample {
        time_s: 0.0,
        q_rad: q0,
        qdot_rad_s: JointVector::zeros(),
        status: StatusCode::ApproachingStart,
        velocity_scale: 1.0,
        limiting_joint: None,
        min_singular_value: sigma0,
        damping: singularity.damping(sigma0, damping0),
    });
    run_to_goal(&mut tracker, period_s, max_steps, goal_tolerance, &mut samples)?;
    let reference_start_s = tracker.clock_start_s().expect("the clock started: the goal was reached");
    point_velocities(&mut samples);
    Ok(AheadTrajectory { samples, reference_start_s, period_s })
}

/// Steps `tracker` on the ideal plant (the arm at the command at its time), one sample every
/// `period_s` into `samples`, until the arm is within `goal_tolerance` (m, rad) of the goal,
/// for at most `max_steps` steps.
fn run_to_goal(
    tracker: &mut Tracker,
    period_s: f64,
    max_steps: usize,
    goal_tolerance: (f64, f64),
    samples: &mut Vec<TrajectorySample>,
) -> Result<(), AheadError> {
    for k in 1..=max_steps {
        let t = k as f64 * period_s;
        // Eq. 19, 21-23 through the limits: the command of step k, due at t.
        let cycle = tracker.step(t, period_s).map_err(|source| AheadError::Step { time_s: t, source })?;
        // The ideal plant: the arm is at the command at its time.
        tracker.on_measurement(t, &cycle.q_rad);
        samples.push(TrajectorySample {
            time_s: t,
            q_rad: cycle.q_rad,
            // The step's velocity for now; the point's velocity is set by `point_velocities`.
            qdot_rad_s: cycle.qdot_rad_s,
            status: cycle.status,
            velocity_scale: cycle.velocity_scale,
            limiting_joint: cycle.limiting_joint,
            min_singular_value: cycle.min_singular_value,
            damping: cycle.damping,
        });
        if matches!(tracker.phase(), Phase::Hold | Phase::Done) {
            let m = tracker.measured().expect("measured above");
            if m.goal_distance_m < goal_tolerance.0 && m.error.fixed_rows::<3>(3).norm() < goal_tolerance.1 {
                return Ok(());
            }
        }
    }
    Err(AheadError::NotSettled {
        tolerance_m: goal_tolerance.0,
        tolerance_rad: goal_tolerance.1,
        samples: max_steps,
        period_s,
    })
}

/// Point velocities: the mean of the steps' velocities around each point; zero at the ends.
fn point_velocities(samples: &mut [TrajectorySample]) {
    let n = samples.len();
    let mut step_before = samples[1].qdot_rad_s;
    for k in 1..n - 1 {
        let step_after = samples[k + 1].qdot_rad_s;
        samples[k].qdot_rad_s = (step_before + step_after) * 0.5;
        step_before = step_after;
    }
    samples[n - 1].qdot_rad_s = JointVector::zeros();
}

/// `reference` with the velocity of the sample before the goal set to its chord to the goal,
/// `(p_goal - p_{n-2}) / period`: the slope [`Reference::sample_at`] interpolates there; with
/// an orientation track, its angular velocity likewise, `log(R_goal R_{n-2}^T) / period`.
///
/// The path ends at T, inside the last period (`t_{n-2} < T <= t_{n-1}`), but the sample at
/// `t_{n-2}` carries the last segment's full velocity: the feedforward `v_d Δt` of that step
/// carries the arm past the goal by `v (t_{n-1} - T)` (0.57 mm on the paper path, at 44 mm/s),
/// which the hold then closes at the rate K, 0.4 s to the goal tolerance. With the chord the
/// step lands on the goal. Elsewhere the reference is used as it is. (When
/// `Reference::from_path` gives that sample this velocity itself, this changes nothing.)
fn with_consistent_end(reference: &Reference) -> Result<Reference, AheadError> {
    let mut samples = reference.samples().to_vec();
    let mut orientations = reference.orientations().to_vec();
    let n = samples.len();
    if n >= 2 {
        let chord = (samples[n - 1].position_m - samples[n - 2].position_m) / reference.period_s();
        samples[n - 2].velocity_m_s = chord;
    }
    if orientations.len() >= 2 {
        let m = orientations.len();
        let turn = orientations[m - 1].rotation * orientations[m - 2].rotation.inverse();
        orientations[m - 2].angular_velocity_rad_s = rotation_vector_of(&turn) / reference.period_s();
    }
    Reference::from_samples(reference.period_s(), reference.duration_s(), samples)
        .and_then(|r| r.with_orientations(orientations))
        .map_err(AheadError::Reference)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::limits::JointLimiter;
    use crate::datafile::PathPoint;
    use crate::dik::law::tracker::{TrackerConfigError, TrackerFault};
    use crate::kinematics::{ik, tool_down_pose, tool_down_rotation, Chain, IkOptions};
    use nalgebra::Vector3;

    fn line() -> (Chain, Reference, JointVector) {
        let chain = Chain::motomini().unwrap();
        let a = Vector3::new(0.2, 0.05, 0.05);
        let b = Vector3::new(0.2, -0.05, 0.02);
        let path = [
            PathPoint { position_m: a, rpy_rad: None, dt_s: 2.0 },
            PathPoint { position_m: b, rpy_rad: None, dt_s: 0.1 },
        ];
        let reference = Reference::from_path(&path, 0.025).unwrap();
        let q0 =
            ik(&chain, &tool_down_pose(&a), &JointVector::new(0.2, 0.3, -0.2, 0.0, -0.4, 0.2), &IkOptions::default())
                .unwrap()
                .q_rad;
        (chain, reference, q0)
    }

    #[test]
    fn a_line_from_its_start() {
        let (chain, reference, q0) = line();
        let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
        let rd = *tool_down_rotation().matrix();
        let t =
            joint_trajectory(&ArmSetup::new(&chain, &rd, &limiter), &reference, &TrackerConfig::default(), &q0, 0.025)
                .unwrap();
        assert_eq!(t.samples[0].time_s, 0.0);
        assert_eq!(t.samples[0].q_rad, q0);
        assert_eq!(t.samples[0].qdot_rad_s, JointVector::zeros());
        assert_eq!(t.samples.last().unwrap().qdot_rad_s, JointVector::zeros());
        assert!((t.reference_start_s - 0.025).abs() < 1e-12, "clock starts after one step: {}", t.reference_start_s);
        assert!((t.duration_s() - 2.0).abs() < 0.1, "duration {}", t.duration_s());
        for (k, s) in t.samples.iter().enumerate() {
            assert!((s.time_s - k as f64 * 0.025).abs() < 1e-9);
            let p = chain.forward(&s.q_rad).translation.vector;
            let pd = reference.sample_at(t.reference_time_s(s.time_s)).position_m;
            assert!((p - pd).norm() < 1e-3, "point {k}: {} mm off", (p - pd).norm() * 1e3);
        }
        let goal = (chain.forward(&t.samples.last().unwrap().q_rad).translation.vector - reference.goal_m()).norm();
        assert!(goal < TrackerConfig::default().goal_tolerance.0);
        // The onset rule crosses shortly after the clock starts.
        let onset = t.onset_s(crate::dik::law::tracker::ONSET_RAD).unwrap();
        assert!(onset > t.reference_start_s && onset < t.reference_start_s + 0.3, "onset {onset}");
        assert!(std::ptr::eq(t.sample_at(-1.0), &t.samples[0]));
        assert!(std::ptr::eq(t.sample_at(1e3), t.samples.last().unwrap()));
        assert!(std::ptr::eq(t.sample_at(0.05), &t.samples[2]));
    }

    #[test]
    fn a_path_too_fast_for_the_joints_is_slowed_to_the_velocity_limit() {
        let chain = Chain::motomini().unwrap();
        let a = Vector3::new(0.2, 0.1, 0.05);
        let b = Vector3::new(0.2, -0.1, 0.05);
        // 0.2 m in 0.2 s: 1 m/s, far above what the joints allow.
        let path = [
            PathPoint { position_m: a, rpy_rad: None, dt_s: 0.2 },
            PathPoint { position_m: b, rpy_rad: None, dt_s: 0.1 },
        ];
        let reference = Reference::from_path(&path, 0.025).unwrap();
        let q0 =
            ik(&chain, &tool_down_pose(&a), &JointVector::new(0.4, 0.3, -0.2, 0.0, -0.4, 0.4), &IkOptions::default())
                .unwrap()
                .q_rad;
        // Accelerations far above what this path needs: the velocity limit is what holds it back.
        let limiter = JointLimiter::new(&chain, 0.5, 0.01, 10.0)
            .unwrap()
            .with_max_accel(&JointVector::from_element(200.0))
            .unwrap();
        let rd = *tool_down_rotation().matrix();
        let plan = |limiter: &JointLimiter| {
            joint_trajectory(&ArmSetup::new(&chain, &rd, limiter), &reference, &TrackerConfig::default(), &q0, 0.025)
                .unwrap()
        };
        let t = plan(&limiter);
        let vmax = chain.velocity_limits_rad_s();
        let fraction = t.max_velocity_fraction(&vmax);
        assert!(fraction <= 0.5 + 1e-9 && fraction > 0.45, "velocity fraction {fraction}");
        // With an acceleration limit of 10 rad/s² the points' velocities change by at most a Δt
        // from one point to the next, and the path is slower still.
        let smooth = plan(&limiter.clone().with_max_accel(&JointVector::from_element(10.0)).unwrap());
        let worst = smooth
            .samples
            .windows(2)
            .map(|w| ((w[1].qdot_rad_s - w[0].qdot_rad_s) / (w[1].time_s - w[0].time_s)).amax())
            .fold(0.0, f64::max);
        assert!(worst <= 10.0 + 1e-9 && worst > 5.0, "implied acceleration {worst} rad/s²");
        assert!(smooth.max_velocity_fraction(&vmax) < fraction);
        assert!(t
            .samples
            .iter()
            .any(|s| s.status == StatusCode::VelocityLimit && s.velocity_scale < 1.0 && s.limiting_joint.is_some()));
        // Slower than planned, but it gets there, from rest to rest.
        assert!(t.duration_s() > reference.duration_s() + 0.2, "duration {}", t.duration_s());
        let last = t.samples.last().unwrap();
        assert_eq!(last.qdot_rad_s, JointVector::zeros());
        assert!((chain.forward(&last.q_rad).translation.vector - b).norm() < 2e-4);
    }

    #[test]
    fn bad_arguments_are_errors() {
        let (chain, reference, q0) = line();
        let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
        let rd = *tool_down_rotation().matrix();
        let cfg = TrackerConfig::default();
        let e = joint_trajectory(&ArmSetup::new(&chain, &rd, &limiter), &reference, &cfg, &q0, 0.0).unwrap_err();
        assert_eq!(e, AheadError::Period { period_s: 0.0 });
        assert_eq!(e.to_string(), "period 0 s must be in (0, 1]");
        let nan = JointVector::new(0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0);
        let e = joint_trajectory(&ArmSetup::new(&chain, &rd, &limiter), &reference, &cfg, &nan, 0.025).unwrap_err();
        assert_eq!(e.to_string(), "start position [0.0, NaN, 0.0, 0.0, 0.0, 0.0] is not finite");
        let outside = JointVector::new(10.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let e = joint_trajectory(&ArmSetup::new(&chain, &rd, &limiter), &reference, &cfg, &outside, 0.025).unwrap_err();
        assert_eq!(e, AheadError::Tracker(TrackerError::Fault(TrackerFault::OutsideLimits { q_rad: outside.into() })));
        assert!(e.to_string().starts_with("the arm is outside its joint limits"), "{e}");
        let bad = TrackerConfig { goal_timeout_s: -1.0, ..cfg };
        let e = joint_trajectory(&ArmSetup::new(&chain, &rd, &limiter), &reference, &bad, &q0, 0.025).unwrap_err();
        assert_eq!(e, AheadError::Tracker(TrackerError::Config(TrackerConfigError::NotPositive)));
    }
}
