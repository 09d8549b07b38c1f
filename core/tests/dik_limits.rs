//! Property test: random reachable targets and random start poses (at singularities and at
//! joint limits included) never make the tracking loop command a joint position outside the
//! URDF limits or a joint velocity above them. A run the watchdog stops (the arm not following)
//! ends there: no command follows a fault.
//!
//! And the acceleration limit alone (`JointLimiter::limit_smooth`): random reference velocities,
//! from random positions in the usable range, never move a joint out of that range nor change
//! its velocity by more than `a_max Δt` in a step.

use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::datafile::PathPoint;
use motomini_dik::dik::modes::stream::PointClock;
use motomini_dik::dik::{Gains, LatencyMode, Tracker, TrackerConfig, TrackerError, TrackerFault};
use motomini_dik::kinematics::{Chain, JointVector};
use motomini_dik::reference::Reference;
use motomini_dik::sim::DelayedPlant;
use proptest::prelude::*;

/// A reference joint velocity (rad/s): anywhere up to twice the fastest URDF limit, or at rest.
fn reference_velocity() -> impl Strategy<Value = JointVector> {
    let v = || prop_oneof![4 => -22.0f64..22.0, 1 => Just(0.0)];
    (v(), v(), v(), v(), v(), v()).prop_map(|(a, b, c, d, e, f)| JointVector::new(a, b, c, d, e, f))
}

/// A joint value: anywhere in the range, or exactly at a limit.
fn joint(lower: f64, upper: f64) -> impl Strategy<Value = f64> + Clone {
    prop_oneof![6 => lower..=upper, 1 => Just(lower), 1 => Just(upper)]
}

fn pose() -> impl Strategy<Value = JointVector> {
    let chain = Chain::motomini().unwrap();
    let l = chain.limits().clone();
    let any = move || {
        (
            joint(l[0].lower_rad, l[0].upper_rad),
            joint(l[1].lower_rad, l[1].upper_rad),
            joint(l[2].lower_rad, l[2].upper_rad),
            joint(l[3].lower_rad, l[3].upper_rad),
            joint(l[4].lower_rad, l[4].upper_rad),
            joint(l[5].lower_rad, l[5].upper_rad),
        )
            .prop_map(|(a, b, c, d, e, f)| JointVector::new(a, b, c, d, e, f))
    };
    let any_ = any.clone();
    prop_oneof![
        3 => any(),
        // Wrist singularity: B = pi/2 lines up R and T.
        1 => any().prop_map(|mut q| { q[4] = std::f64::consts::FRAC_PI_2; q }),
        // Elbow stretched: U at its upper limit (the URDF's 1.5707, just below pi/2).
        1 => any_().prop_map(|mut q| { q[2] = Chain::motomini().unwrap().limits()[2].upper_rad; q }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn commands_stay_inside_the_joint_limits(
        q_start in pose(),
        q_target in pose(),
        gain in 0.5f64..6.0,
        damping in 0.0f64..0.2,
        feedforward in any::<bool>(),
        delay in 0.0f64..0.3,
        compensate in any::<bool>(),
    ) {
        let chain = Chain::motomini().unwrap();
        let target = chain.forward(&q_target);
        let mid = chain.forward(&((q_start + q_target) * 0.5)).translation.vector;
        // Two-segment path through a middle point, fast: exercises feedforward and velocity limits.
        let path = [
            PathPoint { position_m: chain.forward(&q_start).translation.vector, rpy_rad: None, dt_s: 0.3 },
            PathPoint { position_m: mid, rpy_rad: None, dt_s: 0.3 },
            PathPoint { position_m: target.translation.vector, rpy_rad: None, dt_s: 0.1 },
        ];
        let reference = Reference::from_path(&path, 0.025).unwrap();
        let config = TrackerConfig {
            gains: Gains { gain, damping, feedforward },
            latency: if compensate { LatencyMode::Auto { prior_s: 0.1 } } else { LatencyMode::Off },
            // Large caps so the limiter, not the cap, is what holds the arm back.
            max_correction: (5.0, 20.0),
            start_tolerance: (1.0, 10.0),
            ..TrackerConfig::default()
        };
        let limiter = JointLimiter::new(&chain, 1.0, 0.01, 10.0).unwrap();
        let vmax = chain.velocity_limits_rad_s();
        let limits = chain.limits().clone();
        let mut tracker = Tracker::new(chain, reference, *target.rotation.matrix(), limiter, config).unwrap();
        let mut plant = DelayedPlant::new(q_start, delay);
        let mut clock = PointClock::new(0.025, 0.5).unwrap();
        tracker.on_measurement(0.0, &q_start);
        let q0 = tracker.begin(0.0).unwrap();
        plant.command(0.0, clock.start(0.0), &q0);
        for k in 1..120 {
            let t = k as f64 * 0.025;
            plant.advance(t);
            tracker.on_measurement(t, &plant.measure());
            let (tfs, dt) = clock.next(t).unwrap();
            let cycle = match tracker.step(t, dt) {
                Ok(cycle) => cycle,
                // The watchdog's stop (the delay estimate still converging while the joints
                // move fast) ends the run with no further command: a safe end, not a limit broken.
                Err(TrackerError::Fault(TrackerFault::NotFollowing { .. })) => break,
                Err(e) => return Err(TestCaseError::fail(format!("step {k}: {e}"))),
            };
            plant.command(t, tfs, &cycle.q_rad);
            for i in 0..6 {
                prop_assert!(cycle.qdot_rad_s[i].abs() <= vmax[i] * (1.0 + 1e-12),
                    "step {k} joint {i}: {} rad/s > {}", cycle.qdot_rad_s[i], vmax[i]);
                prop_assert!(cycle.q_rad[i] >= limits[i].lower_rad && cycle.q_rad[i] <= limits[i].upper_rad,
                    "step {k} joint {i}: {} outside [{}, {}]", cycle.q_rad[i], limits[i].lower_rad, limits[i].upper_rad);
                prop_assert!(cycle.q_rad[i].is_finite());
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn accelerations_are_limited_and_the_usable_range_is_kept(
        start in proptest::collection::vec(0.0f64..=1.0, 6),
        references in proptest::collection::vec((reference_velocity(), 1usize..40), 1..8),
        accel in 1.0f64..40.0,
        dt in prop_oneof![Just(0.004), Just(0.025), 0.001f64..0.1],
    ) {
        let chain = Chain::motomini().unwrap();
        let limiter = JointLimiter::new(&chain, 0.9, 0.01, 10.0).unwrap()
            .with_max_accel(&JointVector::from_element(accel)).unwrap();
        let (lo, hi) = limiter.usable_range_rad();
        let vmax = *limiter.velocity_limits_rad_s();
        let mut q = JointVector::from_fn(|i, _| lo[i] + start[i] * (hi[i] - lo[i]));
        let mut qdot = JointVector::zeros();
        for (n, (reference, steps)) in references.iter().enumerate() {
            for k in 0..*steps {
                let out = limiter.limit_smooth(&q, &qdot, reference, dt);
                for i in 0..6 {
                    let change = (out.qdot_rad_s[i] - qdot[i]).abs();
                    prop_assert!(change <= accel * dt * (1.0 + 1e-9) + 1e-12,
                        "reference {n} step {k} joint {i}: velocity change {change} > {}", accel * dt);
                    prop_assert!(out.qdot_rad_s[i].abs() <= vmax[i] * (1.0 + 1e-12));
                }
                q += out.qdot_rad_s * dt;
                qdot = out.qdot_rad_s;
                for i in 0..6 {
                    prop_assert!(q[i] >= lo[i] - 1e-9 && q[i] <= hi[i] + 1e-9,
                        "reference {n} step {k} joint {i}: {} outside [{}, {}]", q[i], lo[i], hi[i]);
                }
            }
        }
    }
}
