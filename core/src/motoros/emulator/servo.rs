//! The axes after MotoROS: what happens to each increment once `mpExRcsIncrementMove` has taken
//! it. The controller's command-to-motion dead time (a delay line of whole interpolation
//! periods), then a first-order servo lag, bounded by the joint speed limits and a braking
//! (acceleration) limit, then the joint position limits.
//!
//! Nothing here can be cancelled: STOP_MOTION, a closed connection or a halt only stop the
//! increments entering it (MotoROS empties its own queue, `Ros_MotionServer_StopMotion`; what the
//! controller already took plays out), so the axes come to rest at the last increment fed.
//! No allocation per tick: the delay line's storage is allocated once.

use std::collections::VecDeque;

use crate::kinematics::{JointLimit, JointVector, DOF};

/// The servo chain's parameters (s, rad/s²); see [`super::plant::PlantConfig`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoParams {
    pub period_s: f64,
    pub dead_time_s: f64,
    pub time_constant_s: f64,
    pub brake_accel_rad_s2: f64,
}

/// Dead time, lag and braking after the interpolator.
#[derive(Clone, Debug)]
pub struct Servo {
    params: ServoParams,
    limits: [JointLimit; DOF],
    /// Increments fed and not yet acted on: the last `delay_ticks` commands, oldest first.
    delay: VecDeque<JointVector>,
    delay_ticks: usize,
    /// The last command fed, and for how many ticks it has not changed (saturating).
    last_input: JointVector,
    unchanged_ticks: usize,
    q: JointVector,
    qd: JointVector,
    qdd: JointVector,
}

impl Servo {
    /// Axes at rest at `q0` (rad); the dead time is rounded to whole periods.
    pub fn new(params: ServoParams, limits: [JointLimit; DOF], q0: JointVector) -> Servo {
        let delay_ticks = Servo::ticks_of(&params);
        let mut delay = VecDeque::with_capacity(delay_ticks + 1);
        delay.extend(std::iter::repeat(q0).take(delay_ticks));
        Servo {
            params,
            limits,
            delay,
            delay_ticks,
            last_input: q0,
            unchanged_ticks: delay_ticks,
            q: q0,
            qd: JointVector::zeros(),
            qdd: JointVector::zeros(),
        }
    }

    /// The dead time in whole interpolation periods (nearest).
    pub fn ticks_of(params: &ServoParams) -> usize {
        // Validated finite and bounded (PlantConfig::validate): at most a few thousand.
        (params.dead_time_s / params.period_s).round().max(0.0) as usize
    }

    pub fn q(&self) -> JointVector {
        self.q
    }
    pub fn qd(&self) -> JointVector {
        self.qd
    }
    pub fn qdd(&self) -> JointVector {
        self.qdd
    }

    /// True while an increment fed within the dead time has not yet reached the axes (the axes
    /// still have motion to make even if they stand still now).
    pub fn delaying(&self) -> bool {
        self.unchanged_ticks < self.delay_ticks
    }

    /// One interpolation period: `cmd` (rad) enters the delay line, the command leaving it is
    /// followed through the lag, the speed and braking limits, and the position limits.
    pub fn tick(&mut self, cmd: JointVector) {
        let target = if self.delay_ticks == 0 {
            cmd
        } else {
            self.delay.push_back(cmd);
            self.delay.pop_front().unwrap_or(cmd)
        };
        if cmd == self.last_input {
            self.unchanged_ticks = self.unchanged_ticks.saturating_add(1);
        } else {
            self.last_input = cmd;
            self.unchanged_ticks = 0;
        }
        let dt = self.params.period_s;
        let tau = self.params.time_constant_s;
        let alpha = if tau > 0.0 { 1.0 - (-dt / tau).exp() } else { 1.0 };
        let dv_max = self.params.brake_accel_rad_s2 * dt;
        let mut q = self.q;
        for j in 0..DOF {
            let l = &self.limits[j];
            let wanted = (target[j] - self.q[j]) * alpha / dt;
            let v = wanted.clamp(self.qd[j] - dv_max, self.qd[j] + dv_max).clamp(-l.velocity_rad_s, l.velocity_rad_s);
            q[j] = (self.q[j] + v * dt).clamp(l.lower_rad, l.upper_rad);
        }
        let qd = (q - self.q) / dt;
        self.qdd = (qd - self.qd) / dt;
        self.qd = qd;
        self.q = q;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Chain;

    fn servo(dead_time_s: f64, time_constant_s: f64, brake_accel_rad_s2: f64) -> Servo {
        let params = ServoParams { period_s: 0.004, dead_time_s, time_constant_s, brake_accel_rad_s2 };
        Servo::new(params, Chain::motomini().unwrap().limits().clone(), JointVector::zeros())
    }

    #[test]
    fn the_dead_time_delays_every_increment_by_whole_periods() {
        let mut s = servo(0.1, 0.0, 1e9);
        assert_eq!(Servo::ticks_of(&s.params), 25);
        for k in 1..=60 {
            s.tick(JointVector::repeat(1e-3 * f64::from(k)));
            let expected = if k > 25 { 1e-3 * f64::from(k - 25) } else { 0.0 };
            assert!((s.q()[0] - expected).abs() < 1e-12, "tick {k}: {}", s.q()[0]);
        }
        assert!(s.delaying());
        for _ in 0..25 {
            s.tick(JointVector::repeat(0.06));
        }
        assert!(!s.delaying());
        assert!((s.q()[0] - 0.06).abs() < 1e-12);
    }

    #[test]
    fn braking_bounds_the_deceleration_and_the_axes_settle_on_the_last_command() {
        // 0.5 rad/s on joint 1, then the command stops dead: the first-order lag alone would
        // decelerate at v / tau = 25 rad/s²; braking allows 10.
        let a = 10.0;
        let mut s = servo(0.0, 0.02, a);
        let mut c = JointVector::zeros();
        for _ in 0..100 {
            c[0] += 0.5 * 0.004;
            s.tick(c);
        }
        assert!((s.qd()[0] - 0.5).abs() < 0.01);
        let mut max_decel: f64 = 0.0;
        for _ in 0..200 {
            s.tick(c);
            max_decel = max_decel.max(-s.qdd()[0]);
        }
        assert!(max_decel <= a + 1e-9 && max_decel > 0.9 * a, "deceleration {max_decel}");
        assert!((s.q()[0] - c[0]).abs() < 1e-9, "at rest on the last command: {} vs {}", s.q()[0], c[0]);
    }
}
