//! Tracking delay measured as the paper does (section V.C): "latency is measured by comparing
//! timestamps at corresponding positions during constant velocity phases".
//!
//! Method, for every planned sample k at time τ_k inside a constant-velocity phase:
//! the corresponding position is the planned p_d(τ_k); the arm is there when its progress
//! along the planned direction of motion û_k = v_k / |v_k| reaches it, that is when
//! g(t) = (p(t) - p_d(τ_k)) · û_k crosses zero upwards (linear interpolation between actual
//! samples). Among such crossings within [τ_k - max_lead, τ_k + max_delay] and closer than
//! `max_offset_m` to p_d(τ_k), the closest one in space is taken. The delay of sample k is
//! t - τ_k; the result is its mean, minimum and maximum over all matched samples.
//!
//! A constant-velocity phase: |v_k| >= `min_speed` and every planned velocity within
//! ±`half_window_s` of τ_k differs from v_k by at most `relative_tolerance` |v_k|.
//! Measuring across the planned direction makes the result immune to a constant lateral
//! offset, and using only constant-velocity phases keeps corners, where a delayed tool cuts
//! inside, out of the number.

use nalgebra::Vector3;

use super::series::Trajectory;

/// Parameters of [`tracking_delay`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DelayOptions {
    /// Smallest planned speed of a constant-velocity phase (m/s).
    pub min_speed_m_s: f64,
    /// Largest |v_j - v_k| / |v_k| inside the window.
    pub relative_tolerance: f64,
    /// Half width of the window (s).
    pub half_window_s: f64,
    /// How far ahead of the plan the arm may be (s).
    pub max_lead_s: f64,
    /// How far behind the plan the arm may be (s).
    pub max_delay_s: f64,
    /// Largest distance between the arm at the crossing and the planned point (m).
    pub max_offset_m: f64,
}

impl Default for DelayOptions {
    /// 5 mm/s, 15 %, ±0.2 s window; the arm between 1 s ahead and 3 s behind, within 3 cm.
    fn default() -> Self {
        Self {
            min_speed_m_s: 0.005,
            relative_tolerance: 0.15,
            half_window_s: 0.2,
            max_lead_s: 1.0,
            max_delay_s: 3.0,
            max_offset_m: 0.03,
        }
    }
}

/// Mean, range and count of the matched delays (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DelayStats {
    pub mean_s: f64,
    pub min_s: f64,
    pub max_s: f64,
    /// Planned samples inside constant-velocity phases that were matched.
    pub samples: usize,
    /// Planned samples inside constant-velocity phases (matched or not).
    pub candidates: usize,
}

/// Indices of the planned samples inside constant-velocity phases.
pub fn constant_velocity_samples(planned: &Trajectory, opts: &DelayOptions) -> Vec<usize> {
    let t = planned.times_s();
    let n = planned.len();
    let v: Vec<Vector3<f64>> = (0..n).map(|i| planned.velocity(i)).collect();
    (0..n.saturating_sub(1))
        .filter(|&k| {
            let speed = v[k].norm();
            if speed < opts.min_speed_m_s {
                return false;
            }
            // The window must lie inside the moving part of the plan.
            if t[k] - opts.half_window_s < t[0] || t[k] + opts.half_window_s > t[n - 1] {
                return false;
            }
            (0..n - 1)
                .filter(|&j| (t[j] - t[k]).abs() <= opts.half_window_s)
                .all(|j| (v[j] - v[k]).norm() <= opts.relative_tolerance * speed)
        })
        .collect()
}

/// The delay of the actual trajectory behind the planned one (see the module doc), None when
/// no planned sample in a constant-velocity phase could be matched.
pub fn tracking_delay(planned: &Trajectory, actual: &Trajectory, opts: &DelayOptions) -> Option<DelayStats> {
    let candidates = constant_velocity_samples(planned, opts);
    let at = actual.times_s();
    let ap = actual.positions_m();
    let mut delays = Vec::with_capacity(candidates.len());
    for &k in &candidates {
        let tau = planned.times_s()[k];
        let target = planned.positions_m()[k];
        let dir = planned.velocity(k).normalize();
        let lo = at.partition_point(|&t| t < tau - opts.max_lead_s);
        let hi = at.partition_point(|&t| t <= tau + opts.max_delay_s);
        let mut best: Option<(f64, f64)> = None; // (distance, time)
        for i in lo.max(1)..hi {
            let g0 = (ap[i - 1] - target).dot(&dir);
            let g1 = (ap[i] - target).dot(&dir);
            if !(g0 < 0.0 && g1 >= 0.0) {
                continue;
            }
            let a = -g0 / (g1 - g0);
            let t_cross = at[i - 1] + a * (at[i] - at[i - 1]);
            let p_cross = ap[i - 1] + (ap[i] - ap[i - 1]) * a;
            let dist = (p_cross - target).norm();
            if dist <= opts.max_offset_m && best.map_or(true, |(d, _)| dist < d) {
                best = Some((dist, t_cross));
            }
        }
        if let Some((_, t)) = best {
            delays.push(t - tau);
        }
    }
    if delays.is_empty() {
        return None;
    }
    let mean_s = delays.iter().sum::<f64>() / delays.len() as f64;
    Some(DelayStats {
        mean_s,
        min_s: delays.iter().copied().fold(f64::INFINITY, f64::min),
        max_s: delays.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        samples: delays.len(),
        candidates: candidates.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An L-shaped plan at 40 Hz: 0.03 m/s along x for 5 s, a 1 s blend turning to y, then
    /// 0.02 m/s along y until 11 s (Euler-integrated, so sample velocities are exact).
    fn plan() -> Trajectory {
        let dt = 0.025;
        let v = |t: f64| {
            let s = ((t - 5.0) / 1.0).clamp(0.0, 1.0);
            Vector3::new(0.03, 0.0, 0.0) * (1.0 - s) + Vector3::new(0.0, 0.02, 0.0) * s
        };
        let mut t = vec![0.0];
        let mut p = vec![Vector3::new(0.0, 0.0, 0.1)];
        for k in 0..440 {
            let tk = k as f64 * dt;
            p.push(p[k] + v(tk) * dt);
            t.push(tk + dt);
        }
        Trajectory::new(t, p).unwrap()
    }

    /// `plan` delayed by `delay_s` and offset, sampled every 20 ms from 3 ms on (a clock that
    /// matches no planned sample).
    fn copy(plan: &Trajectory, delay_s: f64, offset: Vector3<f64>) -> Trajectory {
        let t: Vec<f64> = (0..700).map(|k| 0.003 + k as f64 * 0.02).collect();
        let p = t.iter().map(|&t| plan.at(t - delay_s) + offset).collect();
        Trajectory::new(t, p).unwrap()
    }

    #[test]
    fn a_delayed_copy_gives_that_delay() {
        let plan = plan();
        for delay in [0.0, 0.1, 0.25, 0.49, 1.2] {
            let s = tracking_delay(&plan, &copy(&plan, delay, Vector3::zeros()), &DelayOptions::default()).unwrap();
            assert!((s.mean_s - delay).abs() < 1e-6, "delay {delay}: {s:?}");
            assert!(s.max_s - s.min_s < 1e-6, "{s:?}");
            assert_eq!(s.samples, s.candidates);
            assert!(s.samples > 300, "{s:?}");
        }
    }

    #[test]
    fn a_copy_ahead_gives_a_negative_delay() {
        let plan = plan();
        let s = tracking_delay(&plan, &copy(&plan, -0.3, Vector3::zeros()), &DelayOptions::default()).unwrap();
        assert!((s.mean_s + 0.3).abs() < 1e-6, "{s:?}");
    }

    #[test]
    fn a_lateral_offset_does_not_change_the_delay() {
        let plan = plan();
        let off = Vector3::new(0.0, 0.0, 0.01); // 1 cm above, across both legs
        let s = tracking_delay(&plan, &copy(&plan, 0.4, off), &DelayOptions::default()).unwrap();
        assert!((s.mean_s - 0.4).abs() < 1e-6, "{s:?}");
    }

    #[test]
    fn the_turn_is_not_a_constant_velocity_phase() {
        let plan = plan();
        let ks = constant_velocity_samples(&plan, &DelayOptions::default());
        let ts: Vec<f64> = ks.iter().map(|&k| plan.times_s()[k]).collect();
        assert!(ts.iter().all(|&t| !(5.2..5.8).contains(&t)), "{ts:?}");
        assert!(ts.iter().any(|&t| t < 4.5) && ts.iter().any(|&t| t > 6.0));
        // The last sample of the plan (speed zero) is never one.
        assert!(!ks.contains(&(plan.len() - 1)));
    }

    #[test]
    fn a_delay_beyond_the_window_or_an_arm_that_never_moves_is_unmatched() {
        let plan = plan();
        let opts = DelayOptions { max_delay_s: 0.5, ..DelayOptions::default() };
        assert_eq!(tracking_delay(&plan, &copy(&plan, 20.0, Vector3::zeros()), &opts), None);
        let still = Trajectory::new(vec![0.0, 20.0], vec![Vector3::zeros(); 2]).unwrap();
        assert_eq!(tracking_delay(&plan, &still, &DelayOptions::default()), None);
    }
}

#[cfg(test)]
mod paper_path_tests {
    use super::*;
    use crate::datafile;

    /// The committed modified-APF path of the paper scene, as the plan.
    fn paper_plan() -> Trajectory {
        let pts = datafile::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_path_modified.txt")).unwrap();
        Trajectory::from_path_points(&pts).unwrap().resampled(0.025)
    }

    #[test]
    fn the_paper_path_has_constant_velocity_phases() {
        let plan = paper_plan();
        let ks = constant_velocity_samples(&plan, &DelayOptions::default());
        // At least a quarter of the motion qualifies, so the mean is over many samples.
        assert!(ks.len() * 4 > plan.len(), "{} of {}", ks.len(), plan.len());
    }

    #[test]
    fn a_lagging_arm_on_the_paper_path_gives_its_delay() {
        // Dead time 0.2 s then a first-order lag of 0.05 s: the position lag on a constant
        // velocity is 0.2 + 0.05 = 0.25 s.
        let plan = paper_plan();
        let dt = 0.004;
        let (mut t, mut p) = (vec![], vec![]);
        let mut x = plan.at(0.0);
        let mut k = 0;
        while (k as f64) * dt < plan.end_s() + 2.0 {
            let tk = k as f64 * dt;
            x += (plan.at(tk - 0.2) - x) * (dt / 0.05);
            t.push(tk);
            p.push(x);
            k += 1;
        }
        let actual = Trajectory::new(t, p).unwrap();
        let s = tracking_delay(&plan, &actual, &DelayOptions::default()).unwrap();
        assert!((s.mean_s - 0.25).abs() < 0.02, "{s:?}");
        assert!(s.samples * 10 >= s.candidates * 9, "{s:?}");
    }
}
