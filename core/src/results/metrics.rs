//! Tracking metrics of one run, as the paper reports them (section V.C, Figs. 13-15).
//!
//! Both trajectories share one time origin: t = 0 is the start of the planned motion (the
//! reference clock), so `planned.at(t)` is where the tool should be at time t and
//! `actual.at(t)` is where it was (forward kinematics of the joint states).

use nalgebra::Vector3;

use super::series::Trajectory;

/// The paper's convergence threshold: "reaching below 0.25cm" (section V.C).
pub const CONVERGENCE_THRESHOLD_M: f64 = 0.0025;

/// |p_d(t) - p(t)| at every actual sample time t (s, m): after the plan's end the desired
/// position is the goal, so the error becomes the distance to the goal.
pub fn error_series(planned: &Trajectory, actual: &Trajectory) -> Vec<(f64, f64)> {
    actual.times_s().iter().zip(actual.positions_m()).map(|(&t, p)| (t, (planned.at(t) - p).norm())).collect()
}

/// The node's own figure (`tracking_error.position_norm_m`) recomputed from the same stamps:
/// |p_d(r(t)) - p(t)| at every actual sample time t, with r(t) the node's reference time of
/// that measurement from `clock` ((t, r) pairs, same origin as `actual`: each `tracking_error`'s
/// stamp and `reference_time_s`, sorted by t). Between two clock entries r is interpolated, outside
/// them it runs at the entries' end at slope 1; r < 0 (no clock yet: the node holds the start)
/// is 0. The pairs (t, r, e) are returned. With an empty `clock`, r(t) = t ([`error_series`]).
pub fn error_series_on_clock(planned: &Trajectory, actual: &Trajectory, clock: &[(f64, f64)]) -> Vec<(f64, f64, f64)> {
    let r_at = |t: f64| -> f64 {
        if clock.is_empty() {
            return t;
        }
        let i = clock.partition_point(|&(s, _)| s <= t);
        let r = if i == 0 {
            clock[0].1 - (clock[0].0 - t)
        } else if i == clock.len() {
            let (s, r) = clock[i - 1];
            if (t - s).abs() < 1e-9 {
                r
            } else {
                r + (t - s)
            }
        } else {
            let ((s0, r0), (s1, r1)) = (clock[i - 1], clock[i]);
            if (t - s0).abs() < 1e-9 {
                r0
            } else {
                r0 + (r1 - r0) * (t - s0) / (s1 - s0)
            }
        };
        r.max(0.0)
    };
    actual
        .times_s()
        .iter()
        .zip(actual.positions_m())
        .map(|(&t, p)| {
            let r = r_at(t);
            (t, r, (planned.at(r) - p).norm())
        })
        .collect()
}

/// Earliest time from which every later error sample is below `threshold` (the start of the
/// final run of samples under it), among samples at t >= `from_s`. None when the last sample
/// is not below it or there is no sample.
pub fn time_below_from(errors: &[(f64, f64)], threshold: f64, from_s: f64) -> Option<f64> {
    let mut since = None;
    for &(t, e) in errors.iter().filter(|(t, _)| *t >= from_s) {
        if e < threshold {
            since.get_or_insert(t);
        } else {
            since = None;
        }
    }
    since
}

/// The numbers of one tracking run.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingMetrics {
    /// Planned time from the first point to the goal (s).
    pub planned_duration_s: f64,
    /// Largest |p_d(t) - p(t)| while the plan moves, t in [0, planned_duration] (m).
    pub max_error_in_motion_m: f64,
    /// Time of that largest error (s).
    pub max_error_time_s: f64,
    /// Distance from the goal at the last sample (m).
    pub final_error_m: f64,
    /// Time from which the tracking error stays below the threshold to the end (s); 0 when it
    /// never exceeded it; None when it never settled below it.
    pub convergence_time_s: Option<f64>,
    /// Execution time: from which time the tool stays within the threshold of the goal (s);
    /// None when it never got there.
    pub arrival_time_s: Option<f64>,
    /// The threshold used for both (m).
    pub threshold_m: f64,
    /// Largest orientation error |e_o| (rad) while the plan moves, as the trajectory node
    /// reported it (`tracking_error.orientation_norm_rad`); None when not recorded
    /// ([`TrackingMetrics::with_orientation_errors`]).
    pub max_orientation_error_in_motion_rad: Option<f64>,
}

impl TrackingMetrics {
    /// Computes the metrics with the paper's 0.25 cm threshold.
    pub fn compute(planned: &Trajectory, actual: &Trajectory) -> Self {
        Self::compute_with(planned, actual, CONVERGENCE_THRESHOLD_M)
    }

    /// Computes the metrics with a threshold of `threshold_m` metres.
    pub fn compute_with(planned: &Trajectory, actual: &Trajectory, threshold_m: f64) -> Self {
        let t_start = planned.start_s();
        let t_end = planned.end_s();
        let errors = error_series(planned, actual);
        let (mut max_e, mut max_t) = (0.0, t_start);
        for &(t, e) in errors.iter().filter(|(t, _)| *t >= t_start && *t <= t_end) {
            if e > max_e {
                (max_e, max_t) = (e, t);
            }
        }
        let goal = planned.last();
        let to_goal: Vec<(f64, f64)> =
            actual.times_s().iter().zip(actual.positions_m()).map(|(&t, p)| (t, (goal - p).norm())).collect();
        Self {
            planned_duration_s: t_end - t_start,
            max_error_in_motion_m: max_e,
            max_error_time_s: max_t,
            final_error_m: (goal - actual.last()).norm(),
            convergence_time_s: time_below_from(&errors, threshold_m, t_start).map(|t| t - t_start),
            arrival_time_s: time_below_from(&to_goal, threshold_m, t_start).map(|t| t - t_start),
            threshold_m,
            max_orientation_error_in_motion_rad: None,
        }
    }

    /// [`TrackingMetrics::compute_with`] with the error on the node's reference clock
    /// ([`error_series_on_clock`]): the largest error while the plan moves is taken over the
    /// samples the node measured (a `clock` entry at their stamp; a loaded node skips joint
    /// states it had no cycle for) whose reference time r is in the plan: the node's own figure
    /// from the same stamps.
    pub fn compute_on_clock(planned: &Trajectory, actual: &Trajectory, clock: &[(f64, f64)], threshold_m: f64) -> Self {
        let mut m = Self::compute_with(planned, actual, threshold_m);
        if clock.is_empty() {
            return m;
        }
        let (t_start, t_end) = (planned.start_s(), planned.end_s());
        let (mut max_e, mut max_t) = (0.0, t_start);
        // The samples the node measured (a clock entry at their stamp): the same stamps.
        let measured = |t: f64| {
            let i = clock.partition_point(|&(s, _)| s < t - 1e-6);
            clock.get(i).is_some_and(|&(s, _)| (s - t).abs() <= 1e-6)
        };
        for (t, r, e) in error_series_on_clock(planned, actual, clock) {
            if r >= t_start && r <= t_end && e > max_e && measured(t) {
                (max_e, max_t) = (e, t);
            }
        }
        m.max_error_in_motion_m = max_e;
        m.max_error_time_s = max_t;
        m
    }

    /// With the largest of the orientation errors `errors` (t s, rad; same time origin) while
    /// the plan moves, t in [start, end] of `planned`; None when none falls there.
    pub fn with_orientation_errors(mut self, planned: &Trajectory, errors: &[(f64, f64)]) -> Self {
        self.max_orientation_error_in_motion_rad = max_in(errors, planned.start_s(), planned.end_s());
        self
    }
}

/// The largest value of `series` (t, value) with t in [from_s, to_s]; None when there is none.
pub fn max_in(series: &[(f64, f64)], from_s: f64, to_s: f64) -> Option<f64> {
    series.iter().filter(|(t, v)| *t >= from_s && *t <= to_s && v.is_finite()).map(|(_, v)| *v).reduce(f64::max)
}

/// Per-axis planned minus actual position at every actual sample (for the x/y/z figures).
pub fn error_components(planned: &Trajectory, actual: &Trajectory) -> Vec<(f64, Vector3<f64>)> {
    actual.times_s().iter().zip(actual.positions_m()).map(|(&t, p)| (t, planned.at(t) - p)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Straight line along x at 0.02 m/s for 10 s, sampled at 40 Hz.
    fn plan() -> Trajectory {
        let t: Vec<f64> = (0..=400).map(|k| k as f64 * 0.025).collect();
        let p = t.iter().map(|&t| Vector3::new(0.02 * t, 0.0, 0.0)).collect();
        Trajectory::new(t, p).unwrap()
    }

    /// The plan followed `delay_s` late, until `end_s`.
    fn late(plan: &Trajectory, delay_s: f64, end_s: f64) -> Trajectory {
        let t: Vec<f64> = (0..).map(|k| k as f64 * 0.02).take_while(|&t| t <= end_s).collect();
        let p = t.iter().map(|&t| plan.at(t - delay_s)).collect();
        Trajectory::new(t, p).unwrap()
    }

    #[test]
    fn a_late_copy_has_speed_times_delay_of_error_and_arrives_that_late() {
        let plan = plan();
        let actual = late(&plan, 0.5, 14.0);
        let m = TrackingMetrics::compute(&plan, &actual);
        assert!((m.planned_duration_s - 10.0).abs() < 1e-12);
        // 0.02 m/s x 0.5 s = 1 cm behind while moving.
        assert!((m.max_error_in_motion_m - 0.01).abs() < 1e-9, "{m:?}");
        assert!(m.final_error_m < 1e-12);
        // Within 2.5 mm of the goal from 10.5 - 0.125 = 10.375 s on (sampled every 20 ms).
        let arrival = m.arrival_time_s.unwrap();
        assert!((arrival - 10.375).abs() <= 0.02 + 1e-9, "{arrival}");
        // The error is above 2.5 mm from t = 0.125 s to the same point, below afterwards.
        assert!((m.convergence_time_s.unwrap() - arrival).abs() < 1e-9);
    }

    #[test]
    fn perfect_tracking_converged_from_the_start() {
        let plan = plan();
        let actual = late(&plan, 0.0, 12.0);
        let m = TrackingMetrics::compute(&plan, &actual);
        assert!(m.max_error_in_motion_m < 1e-12);
        assert_eq!(m.convergence_time_s, Some(0.0));
        // 2.5 mm before the goal: 9.875 s.
        assert!((m.arrival_time_s.unwrap() - 9.88).abs() < 1e-9);
    }

    #[test]
    fn a_run_that_stops_short_never_converges() {
        let plan = plan();
        let actual = late(&plan, 3.0, 11.0); // ends 2 s before the late copy reaches the goal
        let m = TrackingMetrics::compute(&plan, &actual);
        assert_eq!(m.arrival_time_s, None);
        assert_eq!(m.convergence_time_s, None);
        assert!((m.final_error_m - 0.04).abs() < 1e-9);
        assert!((m.max_error_in_motion_m - 0.06).abs() < 1e-9);
    }

    #[test]
    fn the_orientation_error_maximum_is_taken_while_the_plan_moves() {
        let plan = plan();
        let m = TrackingMetrics::compute(&plan, &late(&plan, 0.0, 12.0));
        assert_eq!(m.max_orientation_error_in_motion_rad, None);
        let errors = [(-1.0, 0.5), (0.0, 0.001), (5.0, 0.004), (10.0, 0.002), (11.0, 0.3)];
        let m = m.with_orientation_errors(&plan, &errors);
        assert_eq!(m.max_orientation_error_in_motion_rad, Some(0.004));
        assert_eq!(max_in(&errors, 20.0, 30.0), None);
    }

    #[test]
    fn time_below_takes_the_final_run_only() {
        let e = [(0.0, 1.0), (1.0, 0.1), (2.0, 1.0), (3.0, 0.1), (4.0, 0.05)];
        assert_eq!(time_below_from(&e, 0.5, 0.0), Some(3.0));
        assert_eq!(time_below_from(&e[..3], 0.5, 0.0), None);
        assert_eq!(time_below_from(&e, 0.5, 3.5), Some(4.0));
        assert_eq!(time_below_from(&[], 0.5, 0.0), None);
    }
}
