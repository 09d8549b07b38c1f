//! Joint limits on the commanded step: velocity and position, by scaling the whole joint
//! velocity vector (its direction, hence the task-space direction, is kept).
//!
//! For a step of `Δt` from the commanded position q with joint velocity `q_dot`:
//! - velocity: `s_v = min_i (f v_max,i / |q_dot_i|)` with `f` = `velocity_fraction` (<= 1) of the
//!   URDF limit;
//! - position: a joint moving towards a limit may move at most at [`braking_speed_rad_s`]`(d_i)`,
//!   `d_i` the distance to the limit less `margin_rad`: the highest speed from which steps of
//!   `Δt`, each slower by `b_i Δt`, stop within `d_i` (about `sqrt(2 b_i d_i)`, never above
//!   `d_i / Δt`), `b_i = min(brake_accel_rad_s2, a_max,i)`; a joint already inside the margin may
//!   not move further out;
//! - the applied scale is `s = min(1, s_v, s_p)` and `q_next = q + s q_dot Δt`.
//!
//! So `|s q_dot_i| <= f v_max,i` and `lower_i <= q_next_i <= upper_i` for every q inside the
//! limits (proved by the property test in `tests/dik_limits.rs`).
//!
//! [`JointLimiter::limit_smooth`] adds the acceleration limit `a_max,i` (`~max_accel_rad_s2`): from
//! the previous command's velocity `p`, each joint's velocity changes by at most `a_max,i Δt` per
//! step. It takes the largest scale of `q_dot` inside every joint's box
//! `[p_i - a_max,i Δt, p_i + a_max,i Δt]` ∩ velocity limit ∩ braking speed (direction kept), or,
//! when no scale fits (a reversal), each joint's velocity clamped into its box. The box is never
//! empty: braking at `b_i <= a_max,i` from a speed within the braking curve leaves the next
//! step's braking speed at least `|p_i| - b_i Δt` (the curve is the discrete one the steps
//! follow), so the acceleration limit never keeps a joint from braking before its position
//! limit (property test in `tests/dik_limits.rs`).

use crate::kinematics::{Chain, JointVector, DOF};

/// Default fraction of the URDF velocity limits the loop commands (`~velocity_limit_fraction`).
pub const DEFAULT_VELOCITY_FRACTION: f64 = 0.9;
/// Default distance kept from every joint's position limit (rad, `~joint_limit_margin_rad`).
pub const DEFAULT_JOINT_LIMIT_MARGIN_RAD: f64 = 0.01;
/// Default braking deceleration before a position limit (rad/s², `~brake_accel_rad_s2`).
pub const DEFAULT_BRAKE_ACCEL_RAD_S2: f64 = 10.0;
/// Default joint acceleration limit of every command (rad/s², `~max_accel_rad_s2`): an
/// assumption, the URDF's `<limit>` has none, nor does the MotoMINI's data sheet. The emulator's
/// axis braking limit (`motoros::emulator::plant::DEFAULT_BRAKE_ACCEL_RAD_S2`) is as high, so
/// what the loop commands is never limited there; the paper path's corners need about this
/// much to be tracked within 1 mm (at 10 rad/s² the approach test of `tests/dik_ahead.rs` is
/// 1.04 mm off). Braking before a position limit keeps its own, lower deceleration.
pub const DEFAULT_MAX_ACCEL_RAD_S2: f64 = 20.0;

/// Which limit set the scale.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActiveLimit {
    None,
    /// A joint velocity limit (joint index).
    Velocity(usize),
    /// A joint braking before / held at its position limit (joint index).
    Position(usize),
    /// A joint's acceleration limit (joint index).
    Acceleration(usize),
}

/// Joint limits as the loop applies them.
#[derive(Clone, Debug, PartialEq)]
pub struct JointLimiter {
    lower_rad: JointVector,
    upper_rad: JointVector,
    velocity_rad_s: JointVector,
    margin_rad: f64,
    brake_accel_rad_s2: f64,
    /// Acceleration limit of each joint (rad/s²).
    accel_rad_s2: JointVector,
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
    /// An acceleration limit (rad/s²) is not finite and > 0 (chain index).
    #[error("max_accel_rad_s2 {max_accel_rad_s2} of joint {joint} must be finite and > 0")]
    MaxAccel { max_accel_rad_s2: f64, joint: usize },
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
            accel_rad_s2: JointVector::from_element(DEFAULT_MAX_ACCEL_RAD_S2),
        })
    }

    /// The same limiter with the acceleration limits `accel_rad_s2` (rad/s², chain order; each
    /// finite and > 0) instead of [`DEFAULT_MAX_ACCEL_RAD_S2`].
    pub fn with_max_accel(mut self, accel_rad_s2: &JointVector) -> Result<JointLimiter, LimiterError> {
        for (joint, a) in accel_rad_s2.iter().enumerate() {
            if !(a.is_finite() && *a > 0.0) {
                return Err(LimiterError::MaxAccel { max_accel_rad_s2: *a, joint });
            }
        }
        self.accel_rad_s2 = *accel_rad_s2;
        Ok(self)
    }

    /// Acceleration limits in use (rad/s², chain order).
    pub fn accel_limits_rad_s2(&self) -> &JointVector {
        &self.accel_rad_s2
    }

    /// Joint `i`'s braking deceleration before a position limit (rad/s²): `brake_accel_rad_s2`,
    /// or its acceleration limit if lower (a joint cannot brake harder than it may accelerate).
    fn brake_rad_s2(&self, i: usize) -> f64 {
        self.brake_accel_rad_s2.min(self.accel_rad_s2[i])
    }

    /// The fastest joint `i` may move in the direction of `sign` (±1) from `q_rad` for a step of
    /// `dt_s` and still brake before its position limit less the margin (rad/s, >= 0).
    fn braking_bound_rad_s(&self, i: usize, q_rad: f64, sign: f64, dt_s: f64) -> f64 {
        let room = if sign > 0.0 {
            self.upper_rad[i] - self.margin_rad - q_rad
        } else {
            q_rad - (self.lower_rad[i] + self.margin_rad)
        };
        braking_speed_rad_s(room, self.brake_rad_s2(i), dt_s)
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
            let allowed = self.braking_bound_rad_s(i, q_rad[i], v.signum(), dt_s);
            let s_p = allowed / v.abs();
            if s_p < scale {
                scale = s_p;
                active = ActiveLimit::Position(i);
            }
        }
        Limited { qdot_rad_s: qdot_rad_s * scale, scale, active }
    }

    /// [`JointLimiter::limit`] and the acceleration limit from the previous command's velocity
    /// `prev_qdot_rad_s` (see the module doc). `scale` is the applied scale of `qdot`, or, when
    /// the joints are clamped one by one, the ratio of the norms. No allocation.
    pub fn limit_smooth(
        &self,
        q_rad: &JointVector,
        prev_qdot_rad_s: &JointVector,
        qdot_rad_s: &JointVector,
        dt_s: f64,
    ) -> Limited {
        let plain = self.limit(q_rad, qdot_rad_s, dt_s);
        // A non-finite request is a request to stop (as in `limit`).
        let wanted = if qdot_rad_s.iter().all(|v| v.is_finite()) { *qdot_rad_s } else { JointVector::zeros() };
        let (mut s_lo, mut s_hi, mut active) = (0.0_f64, plain.scale, plain.active);
        let mut lo = JointVector::zeros();
        let mut hi = JointVector::zeros();
        for i in 0..DOF {
            // A non-finite previous velocity (none is ever commanded) counts as rest.
            let p = if prev_qdot_rad_s[i].is_finite() { prev_qdot_rad_s[i] } else { 0.0 };
            let h = self.accel_rad_s2[i] * dt_s;
            let up = self.velocity_rad_s[i].min(self.braking_bound_rad_s(i, q_rad[i], 1.0, dt_s));
            let down = self.velocity_rad_s[i].min(self.braking_bound_rad_s(i, q_rad[i], -1.0, dt_s));
            // Never empty (module doc); the max/min keep it so against rounding.
            hi[i] = (p + h).min(up).max(-down);
            lo[i] = (p - h).max(-down).min(hi[i]);
            let v = wanted[i];
            if v == 0.0 {
                if lo[i] > 0.0 || hi[i] < 0.0 {
                    s_lo = f64::INFINITY;
                }
                continue;
            }
            let (a, b) = if v > 0.0 { (lo[i] / v, hi[i] / v) } else { (hi[i] / v, lo[i] / v) };
            s_lo = s_lo.max(a);
            if b < s_hi {
                s_hi = b;
                active = ActiveLimit::Acceleration(i);
            }
        }
        if s_lo <= s_hi {
            let scale = s_hi.max(0.0);
            return Limited { qdot_rad_s: wanted * scale, scale, active };
        }
        // No common scale: each joint as close to the velocity the limits allow as its box lets it.
        let mut qdot = plain.qdot_rad_s;
        let mut worst = (0.0, None);
        for i in 0..DOF {
            let c = qdot[i].clamp(lo[i], hi[i]);
            if (c - qdot[i]).abs() > worst.0 {
                worst = ((c - qdot[i]).abs(), Some(i));
            }
            qdot[i] = c;
        }
        let n = wanted.norm();
        let scale = if n > 0.0 { (qdot.norm() / n).min(1.0) } else { 0.0 };
        Limited { qdot_rad_s: qdot, scale, active: worst.1.map_or(plain.active, ActiveLimit::Acceleration) }
    }
}

/// The highest speed (rad/s) from which steps of `dt_s`, each slower than the last by
/// `decel_rad_s2 dt_s` until at rest, travel at most `room_rad` (0 for no room): with
/// `h = decel dt` and `n` the steps after the first, `room = dt ((n+1) v - h n(n+1)/2)` for
/// `v` in `(n h, (n+1) h]`. Inverted in closed form; about `sqrt(2 decel room) - h/2`, at most
/// `room / dt`. A speed on this curve, one step later and `h` slower, is on it again, so braking
/// at `decel` from any speed below it stops within `room`.
pub fn braking_speed_rad_s(room_rad: f64, decel_rad_s2: f64, dt_s: f64) -> f64 {
    if !(room_rad > 0.0) {
        return 0.0;
    }
    let h = decel_rad_s2 * dt_s;
    if !(h > 0.0 && h.is_finite()) {
        // No step length: the continuous curve.
        return (2.0 * decel_rad_s2 * room_rad).sqrt();
    }
    // Smallest n with room / (dt h) <= (n+1)(n+2)/2.
    let x = room_rad / (dt_s * h);
    let mut n = (((1.0 + 8.0 * x).sqrt() - 3.0) / 2.0).ceil().max(0.0);
    while n > 0.0 && x <= n * (n + 1.0) / 2.0 {
        n -= 1.0;
    }
    while x > (n + 1.0) * (n + 2.0) / 2.0 {
        n += 1.0;
    }
    (room_rad / dt_s + h * n * (n + 1.0) / 2.0) / (n + 1.0)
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
    fn a_reference_velocity_step_is_followed_within_the_acceleration_limit() {
        let (_, l) = limiter();
        let l = l.with_max_accel(&JointVector::from_element(5.0)).unwrap();
        let dt = 0.004;
        let step = JointVector::new(0.3, -0.2, 0.1, 0.0, 0.05, 0.0);
        let (mut q, mut qdot) = (JointVector::zeros(), JointVector::zeros());
        // 0.3 rad/s at 5 rad/s² takes 0.06 s, 15 steps of 4 ms.
        for k in 0..20 {
            let out = l.limit_smooth(&q, &qdot, &step, dt);
            assert!((out.qdot_rad_s - qdot).amax() <= 5.0 * dt + 1e-12, "step {k}");
            assert!((out.qdot_rad_s.normalize() - step.normalize()).norm() < 1e-9, "step {k}: direction kept");
            if k < 14 {
                assert_eq!(out.active, ActiveLimit::Acceleration(0), "step {k}");
                assert!((out.qdot_rad_s[0] - 0.02 * (k + 1) as f64).abs() < 1e-9, "step {k}");
            } else {
                assert_eq!(out.qdot_rad_s, step, "step {k}: reached, then followed exactly");
                assert_eq!(out.active, ActiveLimit::None);
            }
            q += out.qdot_rad_s * dt;
            qdot = out.qdot_rad_s;
        }
        // The step back to rest: the same rate down, no overshoot past zero.
        for _ in 0..15 {
            let out = l.limit_smooth(&q, &qdot, &JointVector::zeros(), dt);
            assert!((out.qdot_rad_s - qdot).amax() <= 5.0 * dt + 1e-12);
            assert!(out.qdot_rad_s[0] >= 0.0 && out.qdot_rad_s[1] <= 0.0, "no reversal");
            qdot = out.qdot_rad_s;
        }
        assert_eq!(qdot, JointVector::zeros());
        // Without the previous velocity (plain `limit`) the step goes straight through.
        assert_eq!(l.limit(&q, &step, dt).qdot_rad_s, step);
    }

    #[test]
    fn a_reversal_is_clamped_joint_by_joint() {
        let (_, l) = limiter();
        let l = l.with_max_accel(&JointVector::from_element(10.0)).unwrap();
        let prev = JointVector::new(0.5, 0.5, 0.0, 0.0, 0.0, 0.0);
        let wanted = JointVector::new(-0.5, 0.5, 0.0, 0.0, 0.0, 0.0);
        let out = l.limit_smooth(&JointVector::zeros(), &prev, &wanted, 0.01);
        assert!((out.qdot_rad_s[0] - 0.4).abs() < 1e-12, "{}", out.qdot_rad_s);
        assert!((out.qdot_rad_s[1] - 0.5).abs() < 1e-12);
        assert_eq!(out.active, ActiveLimit::Acceleration(0));
    }

    #[test]
    fn the_braking_speed_is_the_discrete_stop_within_the_room() {
        for (room, a, dt) in [(0.3, 10.0, 0.004), (1e-4, 10.0, 0.025), (0.05, 2.0, 0.1), (2.0, 40.0, 0.001)] {
            let v = braking_speed_rad_s(room, a, dt);
            // Stepping down by a dt from v covers the room exactly.
            let (mut s, mut travelled) = (v, 0.0);
            while s > 0.0 {
                travelled += s * dt;
                s -= a * dt;
            }
            assert!((travelled - room).abs() < 1e-9 * room.max(1.0), "{room} {a} {dt}: {travelled}");
            assert!(v <= room / dt + 1e-12);
            assert!(v <= (2.0 * a * room).sqrt() + 1e-12 && v > (2.0 * a * room).sqrt() - a * dt, "{v}");
        }
        assert_eq!(braking_speed_rad_s(0.0, 10.0, 0.004), 0.0);
        assert_eq!(braking_speed_rad_s(-1.0, 10.0, 0.004), 0.0);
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
        let mut a = JointVector::from_element(10.0);
        a[3] = f64::NAN;
        let e = JointLimiter::with_defaults(&chain).unwrap().with_max_accel(&a).unwrap_err();
        assert!(matches!(e, LimiterError::MaxAccel { joint: 3, .. }), "{e:?}");
        assert_eq!(e.to_string(), "max_accel_rad_s2 NaN of joint 3 must be finite and > 0");
    }
}
