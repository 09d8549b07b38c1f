//! The guard's parameters and why a guard cannot be built.

use thiserror::Error;

use super::motion::{MotionLimits, DEFAULT_MAX_OBSTACLE_SPEED_M_S, DEFAULT_OBSTACLE_TIMEOUT_S};
use crate::arm::model::DEFAULT_MIN_CLEARANCE_M;
use crate::arm::scene::Scene;
use crate::arm::sphere::MAX_COORDINATE_M;

/// MoveIt Servo's proximity threshold (m): below it the approach is slowed.
pub const DEFAULT_SLOW_DISTANCE_M: f64 = 0.020;

/// Default approach time constant (s): in the slow band the clearance above the floor can at
/// most decay as `e^(-t/T)`, an approach speed of at most (c - floor) / T: 75 mm/s at 20 mm,
/// 25 mm/s at 10 mm, 5 mm/s at 6 mm (margin 5 mm).
pub const DEFAULT_APPROACH_TIME_S: f64 = 0.2;

/// Default largest live set (spheres, [`GuardConfig::max_live_spheres`], the node's
/// `~max_live_spheres`): bounds the per-cycle cost (`benches/guard.rs` times it).
pub const DEFAULT_MAX_LIVE_SPHERES: usize = 64;

/// Upper bound of [`GuardConfig::max_live_spheres`]: the per-cycle check is linear in the spheres
/// (64 live ones: about 10 µs on this machine, `benches/guard.rs`), 1024 keep it well under the cycle.
pub const MAX_LIVE_SPHERES_LIMIT: usize = 1024;

/// Default [`GuardConfig::servo_settle_s`] (s): three time constants of the MotoMINI's position
/// loop (20 ms, a loop gain of 50 1/s), where a first-order servo has covered 95 % of a step.
pub const DEFAULT_SERVO_SETTLE_S: f64 = 0.06;

/// The guard's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct GuardConfig {
    /// Clearance no link may come within (m), >= 0: the scene's `arm.min_clearance_m`. Default
    /// [`DEFAULT_MIN_CLEARANCE_M`] (5 mm).
    pub margin_m: f64,
    /// Below this clearance (m) the approach is slowed, >= `margin_m` (equal: no slowing).
    /// Default [`DEFAULT_SLOW_DISTANCE_M`] (20 mm).
    pub slow_distance_m: f64,
    /// Time constant of the approach limit (s), > 0. Default [`DEFAULT_APPROACH_TIME_S`].
    pub approach_time_s: f64,
    /// Most live spheres the guard checks, in [1, [`MAX_LIVE_SPHERES_LIMIT`]]. Default
    /// [`DEFAULT_MAX_LIVE_SPHERES`]. More on the `obstacles` topic hold the arm ([`LiveSet`]).
    pub max_live_spheres: usize,
    /// The largest believable speed of a live obstacle (m/s), > 0: a faster estimate holds the
    /// arm, and an obstacle of unknown motion grows at it ([`super::motion`]). Default
    /// [`DEFAULT_MAX_OBSTACLE_SPEED_M_S`].
    pub max_obstacle_speed_m_s: f64,
    /// How long a moving obstacle's last pose is trusted (s), > 0. Default
    /// [`DEFAULT_OBSTACLE_TIMEOUT_S`].
    pub obstacle_timeout_s: f64,
    /// How long the arm still moves after its command holds, beyond the loop's measured delay
    /// (s), >= 0: the servo's settling. The window a command is certified over against moving
    /// obstacles is the delay in use + the period + this. Default [`DEFAULT_SERVO_SETTLE_S`].
    pub servo_settle_s: f64,
}

impl Default for GuardConfig {
    fn default() -> Self {
        GuardConfig {
            margin_m: DEFAULT_MIN_CLEARANCE_M,
            slow_distance_m: DEFAULT_SLOW_DISTANCE_M,
            approach_time_s: DEFAULT_APPROACH_TIME_S,
            max_live_spheres: DEFAULT_MAX_LIVE_SPHERES,
            max_obstacle_speed_m_s: DEFAULT_MAX_OBSTACLE_SPEED_M_S,
            obstacle_timeout_s: DEFAULT_OBSTACLE_TIMEOUT_S,
            servo_settle_s: DEFAULT_SERVO_SETTLE_S,
        }
    }
}

impl GuardConfig {
    /// The defaults with the scene's margin (`arm.min_clearance_m`).
    pub fn for_scene(scene: &Scene) -> GuardConfig {
        GuardConfig { margin_m: scene.arm.min_clearance_m, ..GuardConfig::default() }
    }

    /// How long (s) a command issued now is carried out for, with the loop's delay in use
    /// `delay_s` and its period `period_s`: the window the live obstacles are placed over when the
    /// command is certified (the delay, the period and [`GuardConfig::servo_settle_s`]).
    pub fn command_window_s(&self, delay_s: f64, period_s: f64) -> f64 {
        delay_s + period_s.max(0.0) + self.servo_settle_s
    }

    /// The motion model's bounds ([`super::motion`]).
    pub fn motion_limits(&self) -> MotionLimits {
        MotionLimits { max_speed_m_s: self.max_obstacle_speed_m_s, timeout_s: self.obstacle_timeout_s }
    }

    /// Every field finite and consistent; the error names the field.
    pub fn validate(&self) -> Result<(), GuardError> {
        let err = |field: &'static str, message: String| Err(GuardError::Config { field, message });
        if !(self.margin_m.is_finite() && (0.0..=MAX_COORDINATE_M).contains(&self.margin_m)) {
            return err(
                "margin_m",
                format!("{} must be a finite clearance in [0, {MAX_COORDINATE_M}] m", self.margin_m),
            );
        }
        if !self.slow_distance_m.is_finite() || self.slow_distance_m > MAX_COORDINATE_M {
            return err(
                "slow_distance_m",
                format!("{} must be a finite distance <= {MAX_COORDINATE_M} m", self.slow_distance_m),
            );
        }
        if self.slow_distance_m < self.margin_m {
            return err(
                "slow_distance_m",
                format!("{} m must be >= margin_m ({} m): the approach is slowed before the margin (equal turns the slowing off)", self.slow_distance_m, self.margin_m),
            );
        }
        if !(self.approach_time_s.is_finite() && self.approach_time_s > 0.0) {
            return err("approach_time_s", format!("{} must be a finite time > 0 (s)", self.approach_time_s));
        }
        if !(self.max_obstacle_speed_m_s.is_finite() && self.max_obstacle_speed_m_s > 0.0) {
            return err(
                "max_obstacle_speed_m_s",
                format!("{} must be a finite speed > 0 (m/s)", self.max_obstacle_speed_m_s),
            );
        }
        if !(self.obstacle_timeout_s.is_finite() && self.obstacle_timeout_s > 0.0) {
            return err("obstacle_timeout_s", format!("{} must be a finite time > 0 (s)", self.obstacle_timeout_s));
        }
        if !(self.servo_settle_s.is_finite() && (0.0..=10.0).contains(&self.servo_settle_s)) {
            return err("servo_settle_s", format!("{} must be a finite time in [0, 10] s", self.servo_settle_s));
        }
        if !(1..=MAX_LIVE_SPHERES_LIMIT).contains(&self.max_live_spheres) {
            return err(
                "max_live_spheres",
                format!("{} must be in [1, {MAX_LIVE_SPHERES_LIMIT}] (spheres)", self.max_live_spheres),
            );
        }
        Ok(())
    }
}

/// Why a guard cannot be built or configured.
#[derive(Debug, Error)]
pub enum GuardError {
    #[error("guard `{field}`: {message}")]
    Config { field: &'static str, message: String },
    #[error("guard obstacles[{index}]: {message}")]
    Obstacle { index: usize, message: String },
    #[error(transparent)]
    Model(#[from] crate::arm::link_volumes::ArmModelError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_defaults_are_valid_and_errors_name_the_field() {
        GuardConfig::default().validate().unwrap();
        assert_eq!(GuardConfig::default().margin_m, DEFAULT_MIN_CLEARANCE_M);
        let e = GuardConfig { approach_time_s: 0.0, ..GuardConfig::default() }.validate().unwrap_err().to_string();
        assert!(e.starts_with("guard `approach_time_s`: 0"), "{e}");
    }
}
