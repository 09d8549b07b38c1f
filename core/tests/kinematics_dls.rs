//! Damped least squares (paper eq. 19) at and near a singularity of the MotoMINI: arm
//! stretched (joint_3_u at pi/2: upper arm and forearm in line) and wrist aligned
//! (joint_5_b at pi/2: joint_6_t's axis on joint_4_r's).

use motomini_dik::kinematics::dls::{damped_least_squares, DlsError};
use motomini_dik::kinematics::{Chain, Jacobian, JointVector};
use nalgebra::{Matrix6, Vector6};
use rand::{rngs::StdRng, Rng, SeedableRng};
use std::f64::consts::FRAC_PI_2;

/// Undamped pseudo-inverse solve `J^+ v` through the SVD (no truncation of small sigmas).
fn pseudo_inverse_solve(j: &Jacobian, v: &Vector6<f64>) -> Vector6<f64> {
    let svd = j.svd(true, true);
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let s_inv = Matrix6::from_diagonal(&svd.singular_values.map(|s| 1.0 / s));
    vt.transpose() * s_inv * u.transpose() * v
}

fn sigma_min(j: &Jacobian) -> f64 {
    j.singular_values().min()
}

/// A random twist with |v| = 0.1 (m/s and rad/s mixed, as the DIK law feeds it).
fn random_twist(rng: &mut StdRng) -> Vector6<f64> {
    Vector6::from_fn(|_, _| rng.gen_range(-1.0..1.0)).normalize() * 0.1
}

#[test]
fn stretched_arm_and_aligned_wrist_are_singular() {
    let chain = Chain::motomini().unwrap();
    let upper_3 = chain.limits()[2].upper_rad; // 1.5707, just short of pi/2
    let general = JointVector::new(0.3, 0.2, 0.4, 0.5, 1.0, 0.1);
    let stretched = JointVector::new(0.3, 0.2, upper_3, 0.5, 1.0, 0.1);
    let wrist_aligned = JointVector::new(0.3, 0.2, 0.4, 0.5, FRAC_PI_2, 0.1);
    let both = JointVector::new(0.0, 0.0, upper_3, 0.0, FRAC_PI_2, 0.0);
    for q in [stretched, wrist_aligned, both] {
        assert!(chain.within_limits(&q), "{q:?} outside the limits");
    }
    let s_general = sigma_min(&chain.jacobian(&general));
    let s_stretched = sigma_min(&chain.jacobian(&stretched));
    let s_wrist = sigma_min(&chain.jacobian(&wrist_aligned));
    let svd_both = chain.jacobian(&both).singular_values();
    println!("sigma_min: general {s_general:.3e}, stretched {s_stretched:.3e}, wrist aligned {s_wrist:.3e}, both {svd_both:?}");
    assert!(s_general > 1e-2, "general configuration should be well conditioned: {s_general}");
    assert!(s_stretched < 1e-4, "stretched arm: sigma_min {s_stretched}");
    assert!(s_wrist < 1e-12, "aligned wrist: sigma_min {s_wrist}");
    // Both at once: rank 4 (two sigmas ~ 0).
    let mut sorted: Vec<f64> = svd_both.iter().copied().collect();
    sorted.sort_by(f64::total_cmp);
    assert!(sorted[0] < 1e-12 && sorted[1] < 1e-4 && sorted[2] > 1e-2, "{sorted:?}");
}

#[test]
fn damping_bounds_joint_velocity_near_singularity_where_pseudo_inverse_blows_up() {
    let chain = Chain::motomini().unwrap();
    let upper_3 = chain.limits()[2].upper_rad;
    let mut rng = StdRng::seed_from_u64(21);
    let damping = 0.05;
    let mut worst_pinv_ratio = 0.0f64;
    for _ in 0..200 {
        // Around the stretched-arm / aligned-wrist configuration.
        let q = JointVector::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-0.5..0.5),
            upper_3 - rng.gen_range(0.0..1e-3),
            rng.gen_range(-1.0..1.0),
            FRAC_PI_2 + rng.gen_range(-1e-6..1e-6),
            rng.gen_range(-1.0..1.0),
        );
        let j = chain.jacobian(&q);
        let svd = j.svd(true, false);
        let u = svd.u.unwrap();
        let weakest = svd.singular_values.imin();
        // Random twists, and the twist along the least-manipulable direction.
        let mut twists: Vec<Vector6<f64>> = (0..5).map(|_| random_twist(&mut rng)).collect();
        twists.push(u.column(weakest).into_owned() * 0.1);
        for v in &twists {
            let q_dot = damped_least_squares(&j, damping, v).unwrap();
            let bound = v.norm() / (2.0 * damping);
            assert!(q_dot.iter().all(|x| x.is_finite()));
            assert!(q_dot.norm() <= bound * (1.0 + 1e-9), "|q_dot| {} > |v|/(2k) = {bound}", q_dot.norm());
        }
        let v = twists.last().unwrap();
        let q_dot_pinv = pseudo_inverse_solve(&j, v);
        worst_pinv_ratio = worst_pinv_ratio.max(q_dot_pinv.norm() / v.norm());
        assert!(
            q_dot_pinv.norm() > 1e3 * v.norm(),
            "undamped pseudo-inverse stays small ({}), not near a singularity?",
            q_dot_pinv.norm()
        );
    }
    println!("undamped |q_dot|/|v| up to {worst_pinv_ratio:.3e}; damped bound 1/(2k) = {}", 1.0 / (2.0 * damping));
}

#[test]
fn damped_solution_is_eq_19() {
    // J^T (J J^T + k^2 I)^-1 v, written out with a general inverse, at random configurations.
    let chain = Chain::motomini().unwrap();
    let mut rng = StdRng::seed_from_u64(22);
    for _ in 0..200 {
        let q = JointVector::from_fn(|i, _| {
            let l = &chain.limits()[i];
            rng.gen_range(l.lower_rad..=l.upper_rad)
        });
        let j = chain.jacobian(&q);
        let v = random_twist(&mut rng);
        let k = 0.01;
        let direct = j.transpose() * (j * j.transpose() + Matrix6::identity() * (k * k)).try_inverse().unwrap() * v;
        let ours = damped_least_squares(&j, k, &v).unwrap();
        assert!((ours - direct).norm() < 1e-9 * (1.0 + direct.norm()), "{ours:?} vs {direct:?}");
        // Away from singularities, a small damping tracks v closely: J q_dot ~ v.
        if j.singular_values().min() > 0.05 {
            assert!((j * ours - v).norm() < 0.05 * v.norm());
        }
    }
}

#[test]
fn dls_rejects_bad_input() {
    let chain = Chain::motomini().unwrap();
    let j = chain.jacobian(&JointVector::zeros());
    let v = Vector6::repeat(0.01);
    assert_eq!(damped_least_squares(&j, -0.1, &v), Err(DlsError::BadDamping(-0.1)));
    assert!(matches!(damped_least_squares(&j, f64::NAN, &v), Err(DlsError::BadDamping(_))));
    let mut bad_v = v;
    bad_v[3] = f64::NAN;
    assert_eq!(damped_least_squares(&j, 0.1, &bad_v), Err(DlsError::NonFinite));
    // Zero damping on an exactly singular Jacobian (a zero column pair) has no solution.
    let singular = Jacobian::zeros();
    assert_eq!(damped_least_squares(&singular, 0.0, &v), Err(DlsError::Singular));
    assert!(DlsError::Singular.to_string().contains("not positive definite"));
}
