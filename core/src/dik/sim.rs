//! A simple delayed plant for closed-loop tests and benches without ROS: it executes streamed
//! points like the controller's interpolator, `delay_s` late, optionally through a first-order
//! servo lag, and reports joint positions with optional deterministic noise.

use super::latency::History;
use crate::kinematics::JointVector;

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
        DelayedPlant { delay_s, servo_lag_s: 0.0, noise_rad: 0.0, points: History::default(), stream_start_s: None, q_rad: q0_rad, last_update_s: 0.0, noise_state: 0.1 }
    }

    /// A point arrives at wall time `now_s`; time_from_start 0 opens a stream.
    pub fn command(&mut self, now_s: f64, time_from_start_s: f64, q_rad: &JointVector) {
        if time_from_start_s == 0.0 || self.stream_start_s.is_none() {
            self.stream_start_s = Some(now_s - time_from_start_s);
            self.points.clear();
        }
        self.points.push(time_from_start_s, *q_rad);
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

/// The mock's arm ([`crate::motoros::Plant`]: 4 ms interpolation, cubic Hermite between the
/// streamed (position, velocity, time) points, transport latency, first-order servo lag, the
/// URDF's limits) fed as the emulated firmware feeds it ([`crate::motoros::firmware`]): every
/// streamed point after the first becomes a segment from the previous point, lasting the
/// difference of their times in whole milliseconds (MotoROS' `(int)(time * 1000)` in float32),
/// starting no earlier than its arrival plus the transport latency. What the ROS mock and the
/// TCP emulator execute, without the driver, the wire and ROS' timing; the closed-loop tests
/// use it to predict their figures.
#[derive(Clone, Debug)]
pub struct StreamedPlant {
    plant: crate::motoros::Plant,
    /// Time of the last streamed point (ms, as the firmware keeps it), None before a stream.
    last_time_ms: Option<i32>,
}

impl StreamedPlant {
    /// An arm at rest at `q0_rad` at time 0, with the mock's `config` and the chain's `limits`.
    pub fn new(config: crate::motoros::PlantConfig, limits: [crate::kinematics::JointLimit; crate::kinematics::DOF], q0_rad: JointVector) -> StreamedPlant {
        StreamedPlant { plant: crate::motoros::Plant::new(config, limits, q0_rad, 0.0), last_time_ms: None }
    }

    /// A point arrives at wall time `now_s`: `time_from_start` 0 opens a stream (the start
    /// point, no motion), any later one is a segment.
    pub fn command(&mut self, now_s: f64, time_from_start_s: f64, q_rad: &JointVector, qdot_rad_s: &JointVector) {
        self.plant.advance_to(now_s);
        let time_ms = (time_from_start_s as f32 * 1000.0f32) as i32;
        match self.last_time_ms {
            Some(last) if time_from_start_s > 0.0 => {
                if time_ms > last {
                    let earliest_s = now_s + self.plant.config().transport_latency_s;
                    self.plant.push(*q_rad, *qdot_rad_s, f64::from(time_ms - last) / 1000.0, earliest_s);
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

    /// True joint positions.
    pub fn q_rad(&self) -> JointVector {
        self.plant.q()
    }

    /// Measured joint positions (the plant's noise, if configured).
    pub fn measure(&mut self) -> JointVector {
        self.plant.measure().0
    }
}
