//! Figures of one tracking run: loop compute time per cycle, period jitter, the largest
//! position error during motion and the arrival time, logged by the node at the end of a run.

use nalgebra::Vector3;

use crate::dik::law::tracker::Measured;

/// Cycles whose timing is kept (about 40 minutes at 40 Hz); the buffers are reserved once, so
/// recording a cycle never allocates.
pub const TIMING_CAPACITY: usize = 100_000;

/// Statistics of one run.
#[derive(Clone, Debug)]
pub struct RunStats {
    /// Largest position error |p_d - p| seen while the reference moves (m).
    pub max_error_during_motion_m: f64,
    /// Reference time at which the tool first came within the arrival tolerance of the goal (s).
    pub arrival_s: Option<f64>,
    compute_s: Vec<f64>,
    period_s: Vec<f64>,
}

impl Default for RunStats {
    fn default() -> Self {
        RunStats {
            max_error_during_motion_m: 0.0,
            arrival_s: None,
            compute_s: Vec::with_capacity(TIMING_CAPACITY),
            period_s: Vec::with_capacity(TIMING_CAPACITY),
        }
    }
}

/// The `q`-quantile (0..=1, nearest rank) of `values`; NaN when empty.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(|a, b| a.total_cmp(b));
    sorted[((sorted.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize]
}

impl RunStats {
    /// Records one cycle: its compute time and, from the second cycle on, the period since the
    /// previous one (s). Past [`TIMING_CAPACITY`] cycles nothing more is kept.
    pub fn push_timing(&mut self, compute_s: f64, period_s: Option<f64>) {
        if self.compute_s.len() < TIMING_CAPACITY {
            self.compute_s.push(compute_s);
            if let Some(p) = period_s {
                self.period_s.push(p);
            }
        }
    }

    /// Cycles recorded.
    pub fn cycles(&self) -> usize {
        self.compute_s.len()
    }

    /// Median and 99th percentile of the compute time per cycle (s).
    pub fn compute_median_p99_s(&self) -> (f64, f64) {
        (quantile(&self.compute_s, 0.5), quantile(&self.compute_s, 0.99))
    }

    /// Median and 99th percentile of the period jitter |period - nominal| (s).
    pub fn jitter_median_p99_s(&self, nominal_s: f64) -> (f64, f64) {
        let jitter: Vec<f64> = self.period_s.iter().map(|p| (p - nominal_s).abs()).collect();
        (quantile(&jitter, 0.5), quantile(&jitter, 0.99))
    }

    /// Accuracy of one run from a measurement (streaming and trajectory modes alike): the largest
    /// position error while the reference moves, and the arrival: the first reference time past
    /// half the path at which the tool is within `arrival_tolerance_m` of the goal.
    pub fn record_measured(&mut self, m: &Measured, goal: &Vector3<f64>, duration_s: f64, arrival_tolerance_m: f64) {
        if let Some(tau) = m.reference_time_s {
            if (0.0..=duration_s).contains(&tau) {
                self.max_error_during_motion_m = self.max_error_during_motion_m.max(m.error.fixed_rows::<3>(0).norm());
            }
            if self.arrival_s.is_none()
                && tau > 0.0
                && (goal - m.actual_position_m).norm() < arrival_tolerance_m
                && (tau > 0.5 * duration_s || duration_s == 0.0)
            {
                self.arrival_s = Some(tau);
            }
        }
    }

    /// The accuracy figures of a finished run, for the final log line.
    pub fn accuracy_summary(&self, final_error_m: f64, arrival_tolerance_m: f64, duration_s: f64) -> String {
        format!(
            "max position error during motion {:.3} mm, final error {:.4} mm, arrival (within {} mm) at {} of planned {:.3} s",
            self.max_error_during_motion_m * 1e3,
            final_error_m * 1e3,
            arrival_tolerance_m * 1e3,
            self.arrival_s.map(|a| format!("{a:.3} s ({:+.3} s)", a - duration_s)).unwrap_or_else(|| "-".into()),
            duration_s,
        )
    }

    /// One log line with the loop's own timing.
    pub fn timing_summary(&self, nominal_s: f64) -> String {
        let (compute_median, compute_p99) = self.compute_median_p99_s();
        let (jitter_median, jitter_p99) = self.jitter_median_p99_s(nominal_s);
        format!(
            "loop compute per cycle: median {:.1} us, p99 {:.1} us, max {:.1} us over {} cycles; period {:.2} ms nominal {:.2} ms, jitter |period - nominal| median {:.3} ms, p99 {:.3} ms",
            compute_median * 1e6,
            compute_p99 * 1e6,
            quantile(&self.compute_s, 1.0) * 1e6,
            self.compute_s.len(),
            quantile(&self.period_s, 0.5) * 1e3,
            nominal_s * 1e3,
            jitter_median * 1e3,
            jitter_p99 * 1e3,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_is_nearest_rank() {
        let v = [5.0, 1.0, 3.0, 2.0, 4.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 1.0), 5.0);
        assert!(quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn timing_and_jitter_figures() {
        let mut stats = RunStats::default();
        stats.push_timing(40e-6, None);
        for k in 0..99 {
            let period = if k == 50 { 0.030 } else { 0.025 };
            stats.push_timing(if k == 7 { 400e-6 } else { 40e-6 }, Some(period));
        }
        assert_eq!(stats.cycles(), 100);
        let (median, p99) = stats.compute_median_p99_s();
        assert_eq!(median, 40e-6);
        assert_eq!(p99, 40e-6); // one slow cycle in 100 is above the 99th percentile rank
        let (jitter_median, jitter_p99) = stats.jitter_median_p99_s(0.025);
        assert!(jitter_median.abs() < 1e-12);
        assert!(jitter_p99.abs() < 1e-12);
        let line = stats.timing_summary(0.025);
        assert!(line.contains("median 40.0 us") && line.contains("max 400.0 us over 100 cycles"), "{line}");
    }

    #[test]
    fn recording_stops_at_capacity() {
        let mut stats = RunStats::default();
        for _ in 0..(TIMING_CAPACITY + 5) {
            stats.push_timing(1e-6, Some(0.025));
        }
        assert_eq!(stats.cycles(), TIMING_CAPACITY);
    }
}
