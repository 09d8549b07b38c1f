//! Online estimate of the command-to-motion delay, and the state prediction that compensates it.
//!
//! The node keeps the joint positions it commanded (keyed by the time it sent them) and the
//! measured ones (keyed by the joint_states stamp). If the arm executes the commands d seconds
//! late, `q_meas(t) ≈ q_cmd(t - d)`. Every `update` takes the measurements of the last
//! `window_s` and picks the delay d in `[0, max_delay_s]` (grid `step_s`, refined by a parabola
//! through the best three) that minimises `Σ |q_meas(t_j) - q_cmd(t_j - d)|^2`. It only updates
//! while the commands moved enough in the window (`min_motion_rad`, otherwise the cost is flat)
//! and smooths the result (`smoothing` in (0, 1], 1 = no smoothing).
//!
//! Compensation (used by `tracker`): a Smith predictor. The arm position when the next command
//! starts to act is predicted as `q_pred = q_cmd,last + (q_meas(t) - q_cmd(t - d))`: the latest
//! command plus the plant's present deviation from what it was commanded d ago. The control law
//! runs on `q_pred` against the reference taken d ahead, so the arm meets the planned timing.
//!
//! Fixed-size ring buffers; nothing allocates after construction.

use crate::kinematics::JointVector;

/// Capacity of each history (samples): 10 s at 40 Hz.
pub const HISTORY_LEN: usize = 400;

/// Time-stamped joint positions in a ring buffer, oldest first.
#[derive(Clone, Debug)]
pub struct History {
    time_s: [f64; HISTORY_LEN],
    q_rad: [JointVector; HISTORY_LEN],
    head: usize,
    len: usize,
}

impl Default for History {
    fn default() -> Self {
        History { time_s: [0.0; HISTORY_LEN], q_rad: [JointVector::zeros(); HISTORY_LEN], head: 0, len: 0 }
    }
}

impl History {
    /// Appends a sample; a sample not after the newest one replaces it (time must increase).
    pub fn push(&mut self, time_s: f64, q_rad: JointVector) {
        if self.len > 0 {
            let newest = self.index(self.len - 1);
            if time_s <= self.time_s[newest] {
                self.time_s[newest] = time_s;
                self.q_rad[newest] = q_rad;
                return;
            }
        }
        let slot = (self.head + self.len) % HISTORY_LEN;
        self.time_s[slot] = time_s;
        self.q_rad[slot] = q_rad;
        if self.len < HISTORY_LEN {
            self.len += 1;
        } else {
            self.head = (self.head + 1) % HISTORY_LEN;
        }
    }

    pub fn clear(&mut self) {
        self.len = 0;
        self.head = 0;
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn index(&self, i: usize) -> usize {
        (self.head + i) % HISTORY_LEN
    }

    /// The i-th sample, oldest first.
    pub fn get(&self, i: usize) -> (f64, JointVector) {
        let k = self.index(i);
        (self.time_s[k], self.q_rad[k])
    }

    /// Newest sample.
    pub fn latest(&self) -> Option<(f64, JointVector)> {
        (self.len > 0).then(|| self.get(self.len - 1))
    }

    /// Index of the last sample at or before `time_s` (0 if none is).
    pub fn index_at_or_before(&self, time_s: f64) -> usize {
        if self.len == 0 || time_s <= self.get(0).0 {
            return 0;
        }
        let (mut lo, mut hi) = (0usize, self.len - 1);
        if self.get(hi).0 <= time_s {
            return hi;
        }
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if self.get(mid).0 <= time_s {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// Like [`History::at`] for increasing times: `cursor` (from [`History::index_at_or_before`])
    /// only moves forward, so a sweep over sorted times is linear.
    pub fn at_from(&self, cursor: &mut usize, time_s: f64) -> Option<JointVector> {
        if self.len == 0 {
            return None;
        }
        while *cursor + 1 < self.len && self.get(*cursor + 1).0 <= time_s {
            *cursor += 1;
        }
        let (ta, qa) = self.get(*cursor);
        if time_s <= ta || *cursor + 1 >= self.len {
            return Some(qa);
        }
        let (tb, qb) = self.get(*cursor + 1);
        Some(qa + (qb - qa) * ((time_s - ta) / (tb - ta)))
    }

    /// Position at `time_s`, linear between samples, clamped to the oldest / newest.
    pub fn at(&self, time_s: f64) -> Option<JointVector> {
        let mut cursor = self.index_at_or_before(time_s);
        self.at_from(&mut cursor, time_s)
    }

    /// The time at which the samples from `since_s` on, joined linearly, pass closest to `q_rad`
    /// (the projection of `q_rad` on the nearest segment, interpolated in time), or None with
    /// fewer than two samples from there on or no segment of non-zero length. The tracker
    /// times the arm's first motion with it: a measurement that shows the arm moved as far as
    /// the commands had at time t belongs to the command of time t. O(samples), no allocation.
    pub fn time_nearest(&self, since_s: f64, q_rad: &JointVector) -> Option<f64> {
        let mut best: Option<(f64, f64)> = None;
        for i in self.index_at_or_before(since_s)..self.len.saturating_sub(1) {
            let ((ta, qa), (tb, qb)) = (self.get(i), self.get(i + 1));
            let u = qb - qa;
            let uu = u.norm_squared();
            if uu == 0.0 {
                continue;
            }
            let lambda = ((q_rad - qa).dot(&u) / uu).clamp(0.0, 1.0);
            let distance = (q_rad - (qa + u * lambda)).norm();
            if best.map_or(true, |(d, _)| distance < d) {
                best = Some((distance, ta + (tb - ta) * lambda));
            }
        }
        best.map(|(_, t)| t)
    }
}

/// Number of first informative windows whose estimate replaces the previous one unsmoothed.
pub const FAST_UPDATES: usize = 5;

/// Settings of the delay estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorConfig {
    /// Largest delay considered (s).
    pub max_delay_s: f64,
    /// Grid step of the search (s).
    pub step_s: f64,
    /// Measurements used (s back from the newest).
    pub window_s: f64,
    /// Commands must have moved at least this much (rad, largest joint range in the window).
    pub min_motion_rad: f64,
    /// Weight of a new estimate in the smoothed one (0, 1].
    pub smoothing: f64,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        EstimatorConfig { max_delay_s: 0.6, step_s: 0.005, window_s: 2.0, min_motion_rad: 0.02, smoothing: 0.3 }
    }
}

/// Latency estimator settings [`EstimatorConfig::validate`] refuses (all of them, as given).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("bad latency estimator settings {settings:?}")]
pub struct EstimatorConfigError {
    pub settings: EstimatorConfig,
}

impl EstimatorConfig {
    /// Checks `max_delay_s`, `step_s`, `window_s`, `smoothing` > 0 (`smoothing` <= 1),
    /// `min_motion_rad` >= 0 and at most 1000 delay candidates.
    pub fn validate(&self) -> Result<(), EstimatorConfigError> {
        let ok = self.max_delay_s > 0.0
            && self.step_s > 0.0
            && self.max_delay_s / self.step_s <= 1000.0
            && self.window_s > 0.0
            && self.min_motion_rad >= 0.0
            && self.smoothing > 0.0
            && self.smoothing <= 1.0;
        if ok {
            Ok(())
        } else {
            Err(EstimatorConfigError { settings: *self })
        }
    }
}

/// The online delay estimator.
#[derive(Clone, Debug)]
pub struct DelayEstimator {
    pub config: EstimatorConfig,
    commands: History,
    measurements: History,
    estimate_s: Option<f64>,
    updates: usize,
}

impl DelayEstimator {
    pub fn new(config: EstimatorConfig) -> DelayEstimator {
        DelayEstimator {
            config,
            commands: History::default(),
            measurements: History::default(),
            estimate_s: None,
            updates: 0,
        }
    }

    /// Forgets all samples (a new stream); keeps the last estimate.
    pub fn reset_histories(&mut self) {
        self.commands.clear();
        self.measurements.clear();
    }

    pub fn record_command(&mut self, sent_s: f64, q_rad: &JointVector) {
        self.commands.push(sent_s, *q_rad);
    }

    pub fn record_measurement(&mut self, stamp_s: f64, q_rad: &JointVector) {
        self.measurements.push(stamp_s, *q_rad);
    }

    pub fn commands(&self) -> &History {
        &self.commands
    }

    /// Smoothed estimate (s), None before the first informative window.
    pub fn estimate_s(&self) -> Option<f64> {
        self.estimate_s
    }

    /// Number of informative windows used so far.
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// Mean squared mismatch of measurements against commands delayed by `delay_s`, over the
    /// measurements in `[t_end - window, t_end]`. Before the first command of the stream the
    /// command is its start point (the arm's position when the stream began): every candidate
    /// delay is scored on the same measurements.
    fn cost(&self, delay_s: f64, t_end: f64) -> Option<f64> {
        // One sweep: measurements oldest to newest, the command cursor only moves forward.
        let first = (0..self.measurements.len())
            .rev()
            .take_while(|&i| self.measurements.get(i).0 >= t_end - self.config.window_s)
            .last()?;
        let mut cursor = self.commands.index_at_or_before(self.measurements.get(first).0 - delay_s);
        let (mut sum, mut n) = (0.0, 0usize);
        for i in first..self.measurements.len() {
            let (t, q) = self.measurements.get(i);
            let c = self.commands.at_from(&mut cursor, t - delay_s)?;
            sum += (q - c).norm_squared();
            n += 1;
        }
        (n >= 10).then(|| sum / n as f64)
    }

    /// Re-estimates from the present histories; returns the (smoothed) estimate.
    pub fn update(&mut self) -> Option<f64> {
        let (t_end, _) = self.measurements.latest()?;
        if self.commands.len() < 2 {
            return self.estimate_s;
        }
        // Excitation: how far the commands moved over the window (largest joint range).
        let mut lo = JointVector::repeat(f64::INFINITY);
        let mut hi = JointVector::repeat(f64::NEG_INFINITY);
        for i in (0..self.commands.len()).rev() {
            let (t, q) = self.commands.get(i);
            if t < t_end - self.config.window_s - self.config.max_delay_s {
                break;
            }
            lo = lo.inf(&q);
            hi = hi.sup(&q);
        }
        if (hi - lo).max() < self.config.min_motion_rad {
            return self.estimate_s;
        }
        // The arm must have moved too: before it responds, every delay longer than the time
        // since the commands started moving fits equally well.
        let mut lo = JointVector::repeat(f64::INFINITY);
        let mut hi = JointVector::repeat(f64::NEG_INFINITY);
        for i in (0..self.measurements.len()).rev() {
            let (t, q) = self.measurements.get(i);
            if t < t_end - self.config.window_s {
                break;
            }
            lo = lo.inf(&q);
            hi = hi.sup(&q);
        }
        if (hi - lo).max() < self.config.min_motion_rad {
            return self.estimate_s;
        }
        let steps = (self.config.max_delay_s / self.config.step_s).round() as usize;
        let mut best = (f64::INFINITY, 0usize);
        let mut costs = [f64::INFINITY; 1001];
        for (k, cost_slot) in costs.iter_mut().enumerate().take(steps + 1) {
            if let Some(c) = self.cost(k as f64 * self.config.step_s, t_end) {
                *cost_slot = c;
                if c < best.0 {
                    best = (c, k);
                }
            }
        }
        if !best.0.is_finite() {
            return self.estimate_s;
        }
        let k = best.1;
        let mut d = k as f64 * self.config.step_s;
        if k > 0 && k < steps && costs[k - 1].is_finite() && costs[k + 1].is_finite() {
            let (a, b, c) = (costs[k - 1], costs[k], costs[k + 1]);
            let denom = a - 2.0 * b + c;
            if denom > 0.0 {
                d += 0.5 * (a - c) / denom * self.config.step_s;
            }
        }
        self.updates += 1;
        // The first estimates are taken as they are (the prior is only a guess); later ones are
        // smoothed.
        let weight = if self.updates <= FAST_UPDATES { 1.0 } else { self.config.smoothing };
        self.estimate_s = Some(match self.estimate_s {
            None => d,
            Some(old) => old + weight * (d - old),
        });
        self.estimate_s
    }

    /// Smith-predictor state: `q_cmd_last + (q_meas - q_cmd(t_meas - delay))` (module doc).
    /// Without command history, the measurement itself.
    pub fn predict(&self, q_cmd_last: &JointVector, t_meas_s: f64, q_meas: &JointVector, delay_s: f64) -> JointVector {
        match self.commands.at(t_meas_s - delay_s) {
            Some(c) => q_cmd_last + (q_meas - c),
            None => *q_meas,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion(t: f64) -> JointVector {
        // A smooth, non-periodic joint motion (rad).
        JointVector::new(
            0.3 * (0.7 * t).sin(),
            0.2 * (1.1 * t).sin() + 0.05 * t,
            0.1 * t.cos(),
            0.0,
            0.4 * (0.5 * t).sin(),
            0.0,
        )
    }

    #[test]
    fn history_interpolates_and_wraps() {
        let mut h = History::default();
        assert!(h.at(0.0).is_none());
        for k in 0..(HISTORY_LEN + 50) {
            h.push(k as f64 * 0.1, JointVector::repeat(k as f64));
        }
        assert_eq!(h.len(), HISTORY_LEN);
        assert_eq!(h.get(0).0, 5.0);
        let q = h.at(20.25).unwrap();
        assert!((q[0] - 202.5).abs() < 1e-9);
        assert_eq!(h.at(0.0).unwrap()[0], 50.0);
        // The cursor sweep agrees with the binary search.
        let mut cursor = h.index_at_or_before(10.0);
        for k in 0..300 {
            let t = 10.0 + k as f64 * 0.037;
            assert_eq!(h.at_from(&mut cursor, t), h.at(t), "t {t}");
        }
        h.push(1000.0, JointVector::zeros());
        h.push(999.0, JointVector::repeat(1.0)); // not after: replaces the newest
        assert_eq!(h.latest().unwrap(), (999.0, JointVector::repeat(1.0)));
    }

    #[test]
    fn time_nearest_interpolates_along_the_samples_from_a_time_on() {
        let mut h = History::default();
        assert_eq!(h.time_nearest(0.0, &JointVector::zeros()), None);
        // At rest until 1.0 s, then 0.1 rad/s on joint 0 (a sample every 25 ms).
        for k in 0..80 {
            let t = k as f64 * 0.025;
            h.push(t, JointVector::repeat(0.0) + JointVector::x() * (0.1 * (t - 1.0)).max(0.0));
        }
        let q = JointVector::x() * 0.00123; // commanded at 1.0123 s
        assert!((h.time_nearest(1.0, &q).unwrap() - 1.0123).abs() < 1e-9);
        // Off the path (another joint), the nearest point's time.
        let off = q + JointVector::y() * 1e-3;
        assert!((h.time_nearest(1.0, &off).unwrap() - 1.0123).abs() < 1e-9);
        // Before the motion: the rest segments have no length, the first moving one's start.
        assert!((h.time_nearest(0.5, &JointVector::zeros()).unwrap() - 1.0).abs() < 1e-9);
    }

    /// Synthetic delayed data: commands at 40 Hz, measurements at 40 Hz on another clock phase,
    /// delayed by d and noisy. The estimate lands within 5 ms of d for several delays.
    #[test]
    fn estimates_a_synthetic_delay() {
        for &d in &[0.05, 0.15, 0.2, 0.25, 0.4] {
            let mut est = DelayEstimator::new(EstimatorConfig { smoothing: 1.0, ..Default::default() });
            let mut noise = 0.0f64;
            for k in 0..200 {
                let t = k as f64 * 0.025;
                est.record_command(t, &motion(t));
                let tm = t + 0.011; // measurement clock phase
                noise = (noise * 7919.0 + 0.31).fract();
                let q_meas = motion(tm - d) + JointVector::repeat((noise - 0.5) * 2e-4);
                if tm - d >= 0.0 {
                    est.record_measurement(tm, &q_meas);
                } else {
                    est.record_measurement(tm, &motion(0.0));
                }
                if k % 5 == 4 {
                    est.update();
                }
            }
            let e = est.estimate_s().expect("an estimate");
            assert!((e - d).abs() < 0.005, "delay {d}: estimate {e}");
        }
    }

    #[test]
    fn no_estimate_without_motion() {
        let mut est = DelayEstimator::new(EstimatorConfig::default());
        for k in 0..100 {
            let t = k as f64 * 0.025;
            est.record_command(t, &JointVector::repeat(0.1));
            est.record_measurement(t, &JointVector::repeat(0.1));
            est.update();
        }
        assert_eq!(est.estimate_s(), None);
    }

    #[test]
    fn prediction_adds_the_plant_deviation() {
        let mut est = DelayEstimator::new(EstimatorConfig::default());
        for k in 0..20 {
            let t = k as f64 * 0.025;
            est.record_command(t, &JointVector::repeat(t));
        }
        // Measured at t = 0.475 what was commanded at 0.275, minus a 0.01 rad lag.
        let q_meas = JointVector::repeat(0.275 - 0.01);
        let p = est.predict(&JointVector::repeat(0.475), 0.475, &q_meas, 0.2);
        assert!((p - JointVector::repeat(0.465)).norm() < 1e-9);
    }
}
