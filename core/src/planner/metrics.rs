//! Oscillation measures of a planned path (paper Fig. 12: "the motion near the obstacle
//! maintains a stable distance without oscillations").

use super::apf::Trace;

/// Band (m) of eq.-(9) distance inside which [`distance_oscillations`] looks: the region where
/// an obstacle's field acts (3 d0 for the paper's d0 = 0.01 m).
pub const OSCILLATION_BAND_M: f64 = 0.03;
/// Prominence (m) a distance extremum needs to count: the distance must move this far back
/// from its last extremum (hysteresis), so sub-0.1 mm ripples of sliding along the d1 shell
/// are not counted while the traditional planner's millimetre bounces are.
pub const OSCILLATION_PROMINENCE_M: f64 = 1e-4;

/// Oscillation of the distance to obstacle `j`: the number of extrema (sign changes of the
/// distance's derivative) with a prominence of at least [`OSCILLATION_PROMINENCE_M`], counted
/// while the distance is inside `band_m`.
///
/// Passing an obstacle smoothly (approach, closest point, leave) gives at most 1; every
/// bounce in and out of the repulsive region adds 2.
pub fn distance_oscillations(trace: &Trace, j: usize, band_m: f64) -> usize {
    let mut changes = 0;
    // Direction of the current run (+1 rising, -1 falling, 0 unknown) and its extreme value.
    let mut direction = 0i8;
    let mut extreme = f64::NAN;
    for d in trace.distance_series(j) {
        if d >= band_m {
            direction = 0;
            extreme = f64::NAN;
            continue;
        }
        if extreme.is_nan() {
            extreme = d;
            continue;
        }
        match direction {
            0 => {
                if d > extreme + OSCILLATION_PROMINENCE_M {
                    direction = 1;
                    extreme = d;
                } else if d < extreme - OSCILLATION_PROMINENCE_M {
                    direction = -1;
                    extreme = d;
                }
            }
            1 => {
                if d > extreme {
                    extreme = d;
                } else if d < extreme - OSCILLATION_PROMINENCE_M {
                    changes += 1;
                    direction = -1;
                    extreme = d;
                }
            }
            _ => {
                if d < extreme {
                    extreme = d;
                } else if d > extreme + OSCILLATION_PROMINENCE_M {
                    changes += 1;
                    direction = 1;
                    extreme = d;
                }
            }
        }
    }
    changes
}

/// Sum of [`distance_oscillations`] over all obstacles minus one allowed minimum per obstacle
/// (never negative): 0 for a path that passes each obstacle smoothly.
pub fn excess_oscillations(trace: &Trace, band_m: f64) -> usize {
    (0..trace.n_obstacles).map(|j| distance_oscillations(trace, j, band_m).saturating_sub(1)).sum()
}

/// Number of direction reversals: consecutive steps more than 90° apart (zig-zag).
pub fn direction_reversals(trace: &Trace) -> usize {
    let p = &trace.positions_m;
    p.windows(3).filter(|w| (w[1] - w[0]).dot(&(w[2] - w[1])) < 0.0).count()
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
        assert_eq!(distance_oscillations(&bouncing, 0, 0.03), 4);
        assert_eq!(excess_oscillations(&bouncing, 0.03), 3);
    }

    #[test]
    fn ripples_below_the_prominence_do_not_count() {
        let ripple = trace_with(&[0.02, 0.01, 0.00502, 0.00498, 0.00503, 0.00499, 0.00501, 0.01, 0.02]);
        assert_eq!(distance_oscillations(&ripple, 0, 0.03), 1);
    }

    #[test]
    fn changes_outside_the_band_do_not_count() {
        let far = trace_with(&[0.2, 0.1, 0.2, 0.1, 0.2]);
        assert_eq!(distance_oscillations(&far, 0, 0.03), 0);
    }
}
