//! The control-cycle step (FK + Jacobian + DLS) and a converging IK call make no heap
//! allocation: a counting global allocator (per thread, so the test harness's own threads
//! do not count) sees none during them.

use motomini_dik::kinematics::dls::damped_least_squares;
use motomini_dik::kinematics::{ik, orientation_error, tool_down_pose, Chain, IkOptions, JointVector};
use nalgebra::{Vector3, Vector6};

use alloc::allocations;
use motomini_dik_test_support::alloc;

#[test]
fn step_and_ik_do_not_allocate() {
    let chain = Chain::motomini().unwrap();
    let target = tool_down_pose(&Vector3::new(0.2, 0.05, 0.05));
    let qs: Vec<JointVector> =
        (0..1000).map(|k| JointVector::from_fn(|i, _| 0.5 * ((k * (i + 1)) as f64 * 0.37).sin())).collect();
    // The counter works: a Vec allocates.
    let before = allocations();
    let probe = std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > before, "counting allocator not active");
    drop(probe);

    let before = allocations();
    let mut sum = 0.0;
    for q in &qs {
        let (pose, jacobian) = chain.forward_and_jacobian(q);
        let ep = target.translation.vector - pose.translation.vector;
        let eo = orientation_error(&target.rotation, &pose.rotation);
        let twist = Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
        let q_dot = damped_least_squares(&jacobian, 0.05, &twist).unwrap();
        sum += q_dot.sum();
    }
    let step_allocations = allocations() - before;
    std::hint::black_box(sum);
    assert_eq!(step_allocations, 0, "FK + Jacobian + DLS allocated {step_allocations} times in 1000 steps");

    let before = allocations();
    let solution = ik(&chain, &target, &JointVector::zeros(), &IkOptions::default()).unwrap();
    let ik_allocations = allocations() - before;
    assert!(solution.iterations > 1);
    assert_eq!(ik_allocations, 0, "IK allocated {ik_allocations} times in {} iterations", solution.iterations);
}
