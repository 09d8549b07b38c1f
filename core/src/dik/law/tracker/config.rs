//! The tracker's configuration: how it takes the delay, its gains and rules, and their checks.

use super::*;

/// How the command-to-motion delay is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LatencyMode {
    /// Estimated online; `prior_s` until the first estimate.
    Auto { prior_s: f64 },
    /// No compensation: the loop runs on the measured state and the reference "now" (the paper).
    Off,
    /// A fixed delay (s).
    Fixed(f64),
}

impl LatencyMode {
    /// `auto`, `off`, or a number of seconds in [0, 1].
    pub fn parse(text: &str, prior_s: f64) -> Result<LatencyMode, LatencyModeError> {
        match text.trim() {
            "auto" => Ok(LatencyMode::Auto { prior_s }),
            "off" => Ok(LatencyMode::Off),
            other => match other.parse::<f64>() {
                Ok(v) if (0.0..=1.0).contains(&v) => Ok(LatencyMode::Fixed(v)),
                _ => Err(LatencyModeError { text: other.to_string() }),
            },
        }
    }
}

impl LatencyMode {
    /// The command-to-motion delay (s) assumed before any is measured: the prior, the fixed
    /// delay, 0 without compensation.
    pub fn assumed_s(&self) -> f64 {
        match *self {
            LatencyMode::Auto { prior_s } => prior_s,
            LatencyMode::Off => 0.0,
            LatencyMode::Fixed(d) => d,
        }
    }
}

/// A latency setting [`LatencyMode::parse`] does not know (the text as given, trimmed).
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("`{text}`: expected `auto`, `off` or a delay in seconds in [0, 1]")]
pub struct LatencyModeError {
    pub text: String,
}

/// A tracker setting [`TrackerConfig::validate`] refuses.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum TrackerConfigError {
    #[error(transparent)]
    Gains(#[from] GainsError),
    #[error(transparent)]
    Singularity(#[from] SingularityRuleError),
    #[error(transparent)]
    Estimator(#[from] EstimatorConfigError),
    /// The latency prior or fixed delay (s) is outside [0, `max_s`] (the estimator's largest
    /// delay, at least 1 s).
    #[error("latency {prior_s} s out of range [0, {max_s}] s")]
    Latency { prior_s: f64, max_s: f64 },
    /// A tolerance, cap, timeout or count is not > 0, or the settle time is not >= 0.
    #[error("tolerances, caps and timeouts must be > 0 (settle time >= 0)")]
    NotPositive,
    /// Damp mode's dampers cannot be made for the guard's margin, or scale mode's threshold is
    /// not a length (the law's words).
    #[error("avoidance: {0}")]
    Avoidance(String),
}

/// How the loop meets obstacles near the arm (`~avoidance`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Avoidance {
    /// The guard slows the approach and halts before the margin (the default).
    Halt,
    /// Velocity dampers ([`crate::dik::law::damper`]) steer the arm around obstacles within
    /// `influence_m` (m), closing on them at most as fast as `gain_m_s` (m/s) allows, the path
    /// waiting while they act; the guard is still the last word on every command.
    Damp { influence_m: f64, gain_m_s: f64 },
    /// MoveIt Servo's proximity scaling ([`crate::dik::law::proximity`]): the joint velocity
    /// scaled by `exp(k (d - threshold_m))` once the arm is closer than `threshold_m` (m) above
    /// the margin to a live obstacle, the path slowed with it; no steering. The guard is still
    /// the last word.
    Scale { threshold_m: f64 },
}

impl Avoidance {
    /// Damp mode with the dampers' defaults.
    pub fn damp() -> Avoidance {
        use crate::dik::law::damper::{DEFAULT_GAIN_M_S, DEFAULT_INFLUENCE_M};
        Avoidance::Damp { influence_m: DEFAULT_INFLUENCE_M, gain_m_s: DEFAULT_GAIN_M_S }
    }

    /// Scale mode with moveit_servo's example threshold.
    pub fn scale() -> Avoidance {
        Avoidance::Scale { threshold_m: crate::dik::law::proximity::DEFAULT_THRESHOLD_M }
    }
}

/// Everything the loop needs besides the chain and the reference.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackerConfig {
    pub gains: Gains,
    pub singularity: SingularityRule,
    /// Iterative-refinement steps of the DLS solve (see `law::dls_refined`). Default 4: near the
    /// MotoMINI's wrist singularity (B ~ π/2), where the paper path passes with σ_min
    /// 0.011-0.05, 2 steps deliver only ~60 % of the commanded speed along the weak direction
    /// (σ = 0.03, k = 0.05) and the arm fell 0.9 mm behind there on the mock's plant; 4 steps
    /// deliver ~79 % (0.43 mm), at the price of a looser bound `|q_dot| <= 5 |v| / 2k`.
    pub dls_refinement: usize,
    /// Cap on the feedback part K e: (m/s, rad/s).
    pub max_correction: (f64, f64),
    pub latency: LatencyMode,
    pub estimator: EstimatorConfig,
    /// Re-estimate the delay every this many cycles.
    pub estimate_every: usize,
    /// The reference clock starts when the arm is this close to the start (m, rad).
    pub start_tolerance: (f64, f64),
    /// Goal reached: within (m, rad) ...
    pub goal_tolerance: (f64, f64),
    /// ... for this long (s).
    pub settle_s: f64,
    /// Fault if the goal is not settled this long after the planned arrival (s).
    pub goal_timeout_s: f64,
    /// Fault if the arm is this far (rad, any joint) from what it was commanded d ago for
    /// `deviation_cycles` cycles in a row: the driver is not executing the stream.
    pub max_deviation_rad: f64,
    pub deviation_cycles: usize,
    /// With a clearance guard ([`Tracker::set_guard`]): stop (an error,
    /// [`TrackerError::Collision`]) once it has held the arm this long (s).
    pub collision_halt_timeout_s: f64,
    /// How obstacles near the arm are met (with a guard). Default [`Avoidance::Halt`].
    pub avoidance: Avoidance,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        TrackerConfig {
            gains: crate::dik::law::task::Preset::Fast.gains(),
            singularity: SingularityRule::default(),
            dls_refinement: 4,
            max_correction: (0.1, 0.5),
            latency: LatencyMode::Auto { prior_s: 0.2 },
            estimator: EstimatorConfig::default(),
            estimate_every: 4,
            start_tolerance: (0.001, 0.01),
            goal_tolerance: (0.0002, 0.002),
            settle_s: 0.5,
            goal_timeout_s: 10.0,
            max_deviation_rad: 0.05,
            deviation_cycles: 10,
            collision_halt_timeout_s: 5.0,
            avoidance: Avoidance::Halt,
        }
    }
}

impl TrackerConfig {
    /// Checks every value (what [`Tracker::new`] checks), without a reference: the node calls it
    /// at start-up, before it touches the robot.
    pub fn validate(&self) -> Result<(), TrackerConfigError> {
        self.gains.validate()?;
        self.singularity.validate()?;
        self.estimator.validate()?;
        if let LatencyMode::Auto { prior_s } | LatencyMode::Fixed(prior_s) = self.latency {
            let max_s = self.estimator.max_delay_s.max(1.0);
            if !(0.0..=max_s).contains(&prior_s) {
                return Err(TrackerConfigError::Latency { prior_s, max_s });
            }
        }
        let positive = [
            self.max_correction.0,
            self.max_correction.1,
            self.start_tolerance.0,
            self.start_tolerance.1,
            self.goal_tolerance.0,
            self.goal_tolerance.1,
            self.goal_timeout_s,
            self.collision_halt_timeout_s,
        ];
        if !positive.iter().all(|v| v.is_finite() && *v > 0.0)
            || !(self.settle_s >= 0.0 && self.settle_s.is_finite())
            || self.estimate_every == 0
            || !(self.max_deviation_rad > 0.0)
            || self.deviation_cycles == 0
            || matches!(self.avoidance, Avoidance::Damp { influence_m, gain_m_s }
                if !(influence_m.is_finite() && influence_m > 0.0 && gain_m_s.is_finite() && gain_m_s > 0.0))
        {
            return Err(TrackerConfigError::NotPositive);
        }
        if let Avoidance::Scale { threshold_m } = self.avoidance {
            ProximityScale::new(threshold_m).map_err(|e| TrackerConfigError::Avoidance(e.to_string()))?;
        }
        Ok(())
    }
}
