//! Joint limits on the commanded step: velocity and position, by scaling the whole joint
//! velocity vector (its direction, hence the task-space direction, is kept).
//!
//! For a step of `Δt` from the commanded position q with joint velocity `q_dot`:
//! - velocity: `s_v = min_i (f v_max,i / |q_dot_i|)` with `f` = `velocity_fraction` (<= 1) of the
//!   URDF limit;
//! - position: a joint moving towards a limit may move at most at
//!   `min(sqrt(2 a d_i), d_i / Δt)` where `d_i` is the distance to the limit less `margin_rad`
//!   and `a` = `brake_accel_rad_s2`: it brakes before the limit at deceleration `a` and never
//!   steps past `limit - margin`; a joint already inside the margin may not move further out;
//! - the applied scale is `s = min(1, s_v, s_p)` and `q_next = q + s q_dot Δt`.
//!
//! So `|s q_dot_i| <= f v_max,i` and `lower_i <= q_next_i <= upper_i` for every q inside the
//! limits (proved by the property test in `tests/dik_limits.rs`).

use crate::kinematics::{Chain, JointVector, DOF};

/// Default fraction of the URDF velocity limits the loop commands (`~velocity_limit_fraction`).
pub const DEFAULT_VELOCITY_FRACTION: f64 = 0.9;
/// Default distance kept from every joint's position limit (rad, `~joint_limit_margin_rad`).
pub const DEFAULT_JOINT_LIMIT_MARGIN_RAD: f64 = 0.01;
/// Default braking deceleration before a position limit (rad/s², `~brake_accel_rad_s2`).
pub const DEFAULT_BRAKE_ACCEL_RAD_S2: f64 = 10.0;

/// Which limit set the scale.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActiveLimit {
    None,
    /// A joint velocity limit (joint index).
    Velocity(usize),
    /// A joint braking before / held at its position limit (joint index).
    Position(usize),
}

/// Joint limits as the loop applies them.
#[derive(Clone, Debug, PartialEq)]
pub struct JointLimiter {
    lower_rad: JointVector,
    upper_rad: JointVector,
    velocity_rad_s: JointVector,
    margin_rad: f64,
    brake_accel_rad_s2: f64,
}

/// A joint limiter setting [`JointLimiter::new`] refuses; the message starts with the setting's name.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum LimiterError {
    #[error("velocity_fraction {velocity_fraction} must be in (0, 1]")]
    VelocityFraction { velocity_fraction: f64 },
    #[error("brake_accel_rad_s2 {brake_accel_rad_s2} must be finite and > 0")]
    BrakeAccel { brake_accel_rad_s2: f64 },
    /// The margin (rad) is negative, or not below half of `joint`'s range (chain index).
    #[error("joint_limit_margin_rad {margin_rad} must be >= 0 and below half of joint {joint}'s range")]
    Margin { margin_rad: f64, joint: usize },
}

/// Result of limiting one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limited {
    /// The scaled joint velocity `s q_dot` (rad/s).
    pub qdot_rad_s: JointVector,
    /// The scale s in [0, 1].
    pub scale: f64,
    pub active: ActiveLimit,
}

impl JointLimiter {
    /// With the trajectory node's defaults ([`DEFAULT_VELOCITY_FRACTION`],
    /// [`DEFAULT_JOINT_LIMIT_MARGIN_RAD`], [`DEFAULT_BRAKE_ACCEL_RAD_S2`]).
    pub fn with_defaults(chain: &Chain) -> Result<JointLimiter, LimiterError> {
        JointLimiter::new(chain, DEFAULT_VELOCITY_FRACTION, DEFAULT_JOINT_LIMIT_MARGIN_RAD, DEFAULT_BRAKE_ACCEL_RAD_S2)
    }

    /// From the chain's URDF limits. `velocity_fraction` in (0, 1], `margin_rad` >= 0 and smaller
    /// than half of every joint's range, `brake_accel_rad_s2` > 0.
    pub fn new(
        chain: &Chain,
        velocity_fraction: f64,
        margin_rad: f64,
        brake_accel_rad_s2: f64,
    ) -> Result<JointLimiter, LimiterError> {
        if !(velocity_fraction > 0.0 && velocity_fraction <= 1.0) {
            return Err(LimiterError::VelocityFraction { velocity_fraction });
        }
        if !(brake_accel_rad_s2.is_finite() && brake_accel_rad_s2 > 0.0) {
            return Err(LimiterError::BrakeAccel { brake_accel_rad_s2 });
        }
        let l = chain.limits();
        for (joint, j) in l.iter().enumerate() {
            if !(margin_rad >= 0.0 && 2.0 * margin_rad < j.upper_rad - j.lower_rad) {
                return Err(LimiterError::Margin { margin_rad, joint });
            }
        }
        Ok(JointLimiter {
            lower_rad: JointVector::from_fn(|i, _| l[i].lower_rad),
            upper_rad: JointVector::from_fn(|i, _| l[i].upper_rad),
            velocity_rad_s: JointVector::from_fn(|i, _| l[i].velocity_rad_s * velocity_fraction),
            margin_rad,
            brake_accel_rad_s2,
        })
    }

    /// Velocity limits in use (rad/s): the URDF's times the fraction.
    pub fn velocity_limits_rad_s(&self) -> &JointVector {
        &self.velocity_rad_s
    }

    /// Lowest and highest joint positions the loop may command (rad): the URDF limits less
    /// the margin (the joints brake to a stop there).
    pub fn usable_range_rad(&self) -> (JointVector, JointVector) {
        (self.lower_rad.add_scalar(self.margin_rad), self.upper_rad.add_scalar(-self.margin_rad))
    }

    /// The margin kept inside the URDF position limits (rad).
    pub fn margin_rad(&self) -> f64 {
        self.margin_rad
    }

    /// Scales `qdot` for a step of `dt_s` from `q` (see the module doc). No allocation.
    pub fn limit(&self, q_rad: &JointVector, qdot_rad_s: &JointVector, dt_s: f64) -> Limited {
        let mut scale = 1.0;
        let mut active = ActiveLimit::None;
        if !qdot_rad_s.iter().all(|v| v.is_finite()) {
            return Limited { qdot_rad_s: JointVector::zeros(), scale: 0.0, active: ActiveLimit::None };
        }
        for i in 0..DOF {
            let v = qdot_rad_s[i];
            if v == 0.0 {
                continue;
            }
            let s_v = self.velocity_rad_s[i] / v.abs();
            if s_v < scale {
                scale = s_v;
                active = ActiveLimit::Velocity(i);
            }
            let room = if v > 0.0 {
                self.upper_rad[i] - self.margin_rad - q_rad[i]
            } else {
                q_rad[i] - (self.lower_rad[i] + self.margin_rad)
            };
            let allowed =
                if room <= 0.0 { 0.0 } else { (2.0 * self.brake_accel_rad_s2 * room).sqrt().min(room / dt_s) };
            let s_p = allowed / v.abs();
            if s_p < scale {
                scale = s_p;
                active = ActiveLimit::Position(i);
            }
        }
        Limited { qdot_rad_s: qdot_rad_s * scale, scale, active }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limiter() -> (Chain, JointLimiter) {
        let chain = Chain::motomini().unwrap();
        let l = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap();
        (chain, l)
    }

    #[test]
    fn velocity_is_scaled_as_a_whole_vector() {
        let (chain, l) = limiter();
        let vmax = chain.velocity_limits_rad_s();
        let qdot = JointVector::new(2.0 * vmax[0], 0.5 * vmax[1], 0.0, -1.0, 0.0, 0.0);
        let out = l.limit(&JointVector::zeros(), &qdot, 0.025);
        assert_eq!(out.active, ActiveLimit::Velocity(0));
        assert!((out.qdot_rad_s[0] - 0.9 * vmax[0]).abs() < 1e-12);
        assert!((out.scale - 0.45).abs() < 1e-12);
        // Direction kept.
        assert!((out.qdot_rad_s.normalize() - qdot.normalize()).norm() < 1e-12);
    }

    #[test]
    fn brakes_before_a_position_limit_and_never_crosses_it() {
        let (chain, l) = limiter();
        let upper = chain.limits()[2].upper_rad;
        let mut q = JointVector::new(0.0, 0.0, upper - 0.3, 0.0, 1.0, 0.0);
        let qdot = JointVector::new(0.0, 0.0, 3.0, 0.0, 0.0, 0.5);
        let mut last_speed = f64::INFINITY;
        for k in 0..200 {
            let out = l.limit(&q, &qdot, 0.025);
            q += out.qdot_rad_s * 0.025;
            assert!(q[2] <= upper - 0.01 + 1e-12, "step {k}: q {}", q[2]);
            if q[2] > upper - 0.2 {
                assert_eq!(out.active, ActiveLimit::Position(2));
                assert!(out.qdot_rad_s[2] <= last_speed + 1e-12, "braking is monotone");
                last_speed = out.qdot_rad_s[2];
            }
        }
        assert!(q[2] > upper - 0.011, "reaches the margin");
        // Held at the limit: no motion towards it, but motion away is free.
        let held = l.limit(&q, &qdot, 0.025);
        assert!(held.scale < 1e-3);
        let away = l.limit(&q, &(-qdot), 0.025);
        assert_eq!(away.scale, 1.0);
    }

    #[test]
    fn bad_parameters_are_refused() {
        let chain = Chain::motomini().unwrap();
        assert_eq!(
            JointLimiter::new(&chain, 1.5, 0.01, 10.0).unwrap_err(),
            LimiterError::VelocityFraction { velocity_fraction: 1.5 }
        );
        assert_eq!(
            JointLimiter::new(&chain, 0.9, -0.1, 10.0).unwrap_err(),
            LimiterError::Margin { margin_rad: -0.1, joint: 0 }
        );
        assert_eq!(
            JointLimiter::new(&chain, 0.9, 0.01, 0.0).unwrap_err(),
            LimiterError::BrakeAccel { brake_accel_rad_s2: 0.0 }
        );
        // A margin as large as half of the smallest range names that joint.
        let l = chain.limits();
        let (narrowest, range) = (0..DOF)
            .map(|i| (i, l[i].upper_rad - l[i].lower_rad))
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
        let e = JointLimiter::new(&chain, 0.9, range / 2.0, 10.0).unwrap_err();
        assert!(matches!(e, LimiterError::Margin { joint, .. } if joint == narrowest), "{e:?}");
        assert!(e.to_string().ends_with(&format!("below half of joint {narrowest}'s range")), "{e}");
    }
}
