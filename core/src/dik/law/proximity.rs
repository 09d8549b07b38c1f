//! Proximity scaling, as MoveIt Servo slows an arm near collisions: the whole joint velocity is
//! scaled by `exp(k (d - threshold))` once the arm's distance `d` to the nearest obstacle is
//! below `threshold`, with `k = ln(1000) / threshold` so that the scale is 0.001 at `d = 0`
//! (moveit_servo `collision_check.cpp`: `velocity_scale = exp(coefficient * (distance -
//! threshold))`, `coefficient = -log(0.001) / threshold`, its `threshold_distance` check;
//! `scene_collision_proximity_threshold` is 0.05 m in its example configuration). Here `d` is the
//! whole arm's clearance above the guard's margin, which stays a hard floor the guard
//! enforces; the scaling neither steers nor knows the obstacles' motion: it is the baseline the
//! velocity dampers ([`super::damper`]) are compared with.

use thiserror::Error;

/// Default distance above the margin (m) below which the scaling acts: moveit_servo's
/// `scene_collision_proximity_threshold` of its example configuration.
pub const DEFAULT_THRESHOLD_M: f64 = 0.05;

/// The scale at the threshold's edge is 1 and at the margin `1 / SCALE_AT_MARGIN_INVERSE`.
const SCALE_AT_MARGIN_INVERSE: f64 = 1000.0;

/// A proximity threshold that is not a finite length > 0.
#[derive(Clone, Copy, Debug, PartialEq, Error)]
#[error("proximity threshold {threshold_m} m must be finite and > 0")]
pub struct ThresholdError {
    pub threshold_m: f64,
}

/// The exponential velocity scaling near obstacles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProximityScale {
    threshold_m: f64,
    /// `k` (1/m) of the law.
    coefficient_per_m: f64,
}

impl ProximityScale {
    /// Scaling below `threshold_m` (m above the margin).
    pub fn new(threshold_m: f64) -> Result<ProximityScale, ThresholdError> {
        if !(threshold_m.is_finite() && threshold_m > 0.0) {
            return Err(ThresholdError { threshold_m });
        }
        Ok(ProximityScale { threshold_m, coefficient_per_m: SCALE_AT_MARGIN_INVERSE.ln() / threshold_m })
    }

    /// The threshold (m above the margin).
    pub fn threshold_m(&self) -> f64 {
        self.threshold_m
    }

    /// The velocity scale in [0, 1] at `distance_m` above the margin: 1 at or beyond the
    /// threshold, `exp(k (d - threshold))` below it (0.001 at the margin, less inside it); 0 for
    /// a distance that is not a number (nothing known is nothing safe).
    pub fn scale(&self, distance_m: f64) -> f64 {
        if distance_m.is_nan() {
            return 0.0;
        }
        if distance_m >= self.threshold_m {
            return 1.0;
        }
        (self.coefficient_per_m * (distance_m - self.threshold_m)).exp().clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_is_one_beyond_the_threshold_a_thousandth_at_the_margin_and_falls_in_between() {
        let p = ProximityScale::new(0.02).unwrap();
        assert_eq!(p.scale(0.05), 1.0);
        assert_eq!(p.scale(0.02), 1.0);
        assert!((p.scale(0.0) - 0.001).abs() < 1e-12);
        // Half-way: sqrt(0.001).
        assert!((p.scale(0.01) - 0.001f64.sqrt()).abs() < 1e-12);
        assert_eq!(ProximityScale::new(DEFAULT_THRESHOLD_M).unwrap().scale(DEFAULT_THRESHOLD_M), 1.0);
        let mut last = 1.0;
        for i in (-10..20).rev() {
            let s = p.scale(i as f64 * 1e-3);
            assert!(s < last && s >= 0.0, "not falling at {i} mm: {s} after {last}");
            last = s;
        }
        assert_eq!(p.scale(f64::NAN), 0.0);
        assert_eq!(p.scale(f64::INFINITY), 1.0);
    }

    #[test]
    fn a_threshold_that_is_not_a_positive_length_is_refused_naming_it() {
        for bad in [0.0, -0.01, f64::NAN, f64::INFINITY] {
            let e = ProximityScale::new(bad).unwrap_err();
            assert!(e.to_string().contains("proximity threshold"), "{e}");
        }
    }
}
