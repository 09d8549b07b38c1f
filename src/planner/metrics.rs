//! Oscillation measures of a planned path (paper Fig. 12: "the motion near the obstacle
//! maintains a stable distance without oscillations").

use super::apf::Trace;

/// Band (m) of eq.-(9) distance inside which [`distance_oscillations`] looks: the region where
/// an obstacle's field acts (3 d0 for the paper's d0 = 0.01 m).
pub const OSCILLATION_BAND_M: f64 = 0.03;
/// Changes of the distance below this (m) are ignored as flat (numerical noise, sliding on the
/// d1 shell).
pub const OSCILLATION_EPSILON_M: f64 = 1e-6;

/// Oscillation of the distance to obstacle `j`: the number of sign changes of the distance's
/// step-to-step derivative Δd while the distance is inside `band_m`.
///
/// Passing an obstacle smoothly (approach, closest point, leave) gives at most 1; every
/// bounce in and out of the repulsive region adds 2.
pub fn distance_oscillations(trace: &Trace, j: usize, band_m: f64) -> usize {
    let mut changes = 0;
    let mut last_sign = 0i8;
    let mut prev: Option<f64> = None;
    for d in trace.distance_series(j) {
        if let Some(p) = prev {
            if d < band_m || p < band_m {
                let delta = d - p;
                let sign = if delta > OSCILLATION_EPSILON_M {
                    1
                } else if delta < -OSCILLATION_EPSILON_M {
                    -1
                } else {
                    0
                };
                if sign != 0 {
                    if last_sign != 0 && sign != last_sign {
                        changes += 1;
                    }
                    last_sign = sign;
                }
            } else {
                last_sign = 0;
            }
        }
        prev = Some(d);
    }
    changes
}

/// Sum of [`distance_oscillations`] over all obstacles minus one allowed minimum per obstacle
/// (never negative): 0 for a path that passes each obstacle smoothly.
pub fn excess_oscillations(trace: &Trace, band_m: f64) -> usize {
    (0..trace.n_obstacles)
        .map(|j| distance_oscillations(trace, j, band_m).saturating_sub(1))
        .sum()
}

/// Number of direction reversals: consecutive steps more than 90° apart (zig-zag).
pub fn direction_reversals(trace: &Trace) -> usize {
    let p = &trace.positions_m;
    p.windows(3)
        .filter(|w| (w[1] - w[0]).dot(&(w[2] - w[1])) < 0.0)
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace_with(distances: &[f64]) -> Trace {
        Trace { n_obstacles: 1, distances_m: distances.to_vec(), ..Trace::default() }
    }

    #[test]
    fn smooth_pass_has_one_change_and_bounces_add_two() {
        let smooth = trace_with(&[0.05, 0.02, 0.01, 0.008, 0.009, 0.02, 0.05]);
        assert_eq!(distance_oscillations(&smooth, 0, 0.03), 1);
        let bouncing = trace_with(&[0.05, 0.02, 0.005, 0.02, 0.006, 0.025, 0.007, 0.05]);
        assert_eq!(distance_oscillations(&bouncing, 0, 0.03), 5);
        assert_eq!(excess_oscillations(&bouncing, 0.03), 4);
    }

    #[test]
    fn changes_outside_the_band_do_not_count() {
        let far = trace_with(&[0.2, 0.1, 0.2, 0.1, 0.2]);
        assert_eq!(distance_oscillations(&far, 0, 0.03), 0);
    }
}
