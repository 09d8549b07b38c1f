//! Inverse kinematics: FK -> IK round trips and the paper's start and goal.

use motomini_dik::kinematics::{ik, orientation_error, tool_down_pose, Chain, IkError, IkOptions, JointVector, Pose};
use nalgebra::Vector3;
use rand::{rngs::StdRng, Rng, SeedableRng};

fn random_q(chain: &Chain, rng: &mut StdRng) -> JointVector {
    JointVector::from_fn(|i, _| {
        let l = &chain.limits()[i];
        rng.gen_range(l.lower_rad..=l.upper_rad)
    })
}

fn assert_solves(chain: &Chain, target: &Pose, q: &JointVector, options: &IkOptions) {
    assert!(chain.within_limits(q), "IK result {q:?} outside the limits");
    let pose = chain.forward(q);
    let ep = (target.translation.vector - pose.translation.vector).norm();
    let eo = orientation_error(&target.rotation, &pose.rotation).norm();
    assert!(ep <= options.position_tolerance_m, "position residual {ep} m");
    assert!(eo <= options.orientation_tolerance_rad, "orientation residual {eo} rad");
}

#[test]
fn round_trip_from_perturbed_seed() {
    let chain = Chain::motomini().unwrap();
    let options = IkOptions::default();
    let mut rng = StdRng::seed_from_u64(11);
    let mut from_seed = 0;
    let n = 500;
    for _ in 0..n {
        let q_true = random_q(&chain, &mut rng);
        let target = chain.forward(&q_true);
        let seed = q_true + JointVector::from_fn(|_, _| rng.gen_range(-0.1..0.1));
        let solution = ik(&chain, &target, &seed, &options).unwrap_or_else(|e| panic!("q_true {q_true:?}: {e}"));
        assert_solves(&chain, &target, &solution.q_rad, &options);
        assert!(
            (solution.position_error_m
                - (target.translation.vector - chain.forward(&solution.q_rad).translation.vector).norm())
            .abs()
                < 1e-12
        );
        if solution.restart == 0 {
            from_seed += 1;
        }
    }
    // A seed 0.1 rad off nearly always leads straight to a solution.
    assert!(from_seed >= n * 95 / 100, "only {from_seed}/{n} solved from the seed");
}

#[test]
fn round_trip_from_far_seed_uses_restarts() {
    let chain = Chain::motomini().unwrap();
    let options = IkOptions::default();
    let mut rng = StdRng::seed_from_u64(12);
    for _ in 0..200 {
        let q_true = random_q(&chain, &mut rng);
        let target = chain.forward(&q_true);
        let seed = random_q(&chain, &mut rng);
        let solution = ik(&chain, &target, &seed, &options).unwrap_or_else(|e| panic!("q_true {q_true:?}: {e}"));
        assert_solves(&chain, &target, &solution.q_rad, &options);
    }
}

#[test]
fn paper_start_and_goal_tool_down_are_solvable_within_limits() {
    let chain = Chain::motomini().unwrap();
    let options = IkOptions::default();
    let seed = JointVector::zeros();
    for (name, p) in [("start", Vector3::new(0.207, 0.1, 0.015)), ("goal", Vector3::new(0.096, -0.201, -0.14))] {
        let target = tool_down_pose(&p);
        let solution = ik(&chain, &target, &seed, &options).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_solves(&chain, &target, &solution.q_rad, &options);
        println!(
            "paper {name} {p:?} m tool down: q = {:?} rad ({} iterations, restart {})",
            solution.q_rad.as_slice(),
            solution.iterations,
            solution.restart
        );
    }
}

#[test]
fn unreachable_target_is_reported() {
    let chain = Chain::motomini().unwrap();
    let target = tool_down_pose(&Vector3::new(0.5, 0.0, 0.0));
    let err = ik(&chain, &target, &JointVector::zeros(), &IkOptions::default()).unwrap_err();
    assert!(matches!(err, IkError::Unreachable { .. }), "{err:?}");
    let message = err.to_string();
    assert!(message.contains("unreachable") && message.contains("reach of 0.3900 m"), "{message}");
}

#[test]
fn in_reach_but_impossible_orientation_does_not_converge() {
    // Tool pointing straight down at a point just above the base, inside the reach sphere:
    // the wrist would have to be inside the arm. Few iterations keep the test quick.
    let chain = Chain::motomini().unwrap();
    let options = IkOptions { restarts: 5, ..IkOptions::default() };
    let target = tool_down_pose(&Vector3::new(0.0, 0.0, 0.36));
    let err = ik(&chain, &target, &JointVector::zeros(), &options).unwrap_err();
    match &err {
        IkError::NotConverged { starts, position_error_m, best_q_rad, .. } => {
            assert_eq!(*starts, 6);
            assert!(*position_error_m > options.position_tolerance_m);
            assert!(chain.within_limits(&JointVector::from(*best_q_rad)));
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
    let message = err.to_string();
    assert!(message.contains("did not converge") && message.contains("best residuals"), "{message}");
}

#[test]
fn bad_options_and_inputs_are_errors() {
    let chain = Chain::motomini().unwrap();
    let target = tool_down_pose(&Vector3::new(0.2, 0.0, 0.1));
    let q0 = JointVector::zeros();
    let e = ik(&chain, &target, &q0, &IkOptions { damping: 0.0, ..IkOptions::default() }).unwrap_err();
    assert!(e.to_string().contains("`damping`"), "{e}");
    let e = ik(&chain, &target, &q0, &IkOptions { max_iterations: 0, ..IkOptions::default() }).unwrap_err();
    assert!(e.to_string().contains("`max_iterations`"), "{e}");
    let e =
        ik(&chain, &target, &q0, &IkOptions { position_tolerance_m: f64::NAN, ..IkOptions::default() }).unwrap_err();
    assert!(e.to_string().contains("`position_tolerance_m`"), "{e}");
    let e = ik(&chain, &target, &JointVector::repeat(f64::NAN), &IkOptions::default()).unwrap_err();
    assert_eq!(e, IkError::NonFinite { what: "seed" });
    let bad_target = tool_down_pose(&Vector3::new(f64::INFINITY, 0.0, 0.0));
    let e = ik(&chain, &bad_target, &q0, &IkOptions::default()).unwrap_err();
    assert_eq!(e, IkError::NonFinite { what: "target pose" });
}

#[test]
fn seed_outside_limits_is_clamped_and_result_is_inside() {
    let chain = Chain::motomini().unwrap();
    let target = tool_down_pose(&Vector3::new(0.2, 0.05, 0.05));
    let seed = JointVector::new(10.0, -10.0, 10.0, 0.0, 10.0, -10.0);
    let options = IkOptions::default();
    let solution = ik(&chain, &target, &seed, &options).unwrap();
    assert_solves(&chain, &target, &solution.q_rad, &options);
}
