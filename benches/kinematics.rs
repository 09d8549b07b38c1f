//! FK + Jacobian + DLS step: this project's chain against the `k` crate (openrr), side by
//! side on the same 1024 random in-limit configurations of the MotoMINI URDF.
//!
//! Run: `motomini_cargo bench --bench kinematics` (after `source scripts/env.sh`).
//! Each step: forward kinematics of tool0, the 6x6 geometric Jacobian, the task error to a
//! fixed tool-down target, and the damped least-squares joint velocity (paper eq. 19, k = 0.05).
//! `k` side: set joint positions, end transform, `k::jacobian`, then the same error and the
//! same DLS solve (its Jacobian copied into a fixed 6x6 matrix).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use motomini_dik::dls::damped_least_squares;
use motomini_dik::kinematics::{
    orientation_error, tool_down_pose, Chain, Jacobian, JointVector, Pose,
};
use nalgebra::{Matrix3, Vector3, Vector6};
use rand::{rngs::StdRng, Rng, SeedableRng};

const URDF_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/urdf/motomini.urdf");
const DAMPING: f64 = 0.05;

fn configurations(chain: &Chain) -> Vec<JointVector> {
    let mut rng = StdRng::seed_from_u64(2026);
    (0..1024)
        .map(|_| {
            JointVector::from_fn(|i, _| {
                let l = &chain.limits()[i];
                rng.gen_range(l.lower_rad..=l.upper_rad)
            })
        })
        .collect()
}

#[inline]
fn twist_to(target: &Pose, position: &Vector3<f64>, rotation: &Matrix3<f64>) -> Vector6<f64> {
    let ep = target.translation.vector - position;
    let eo = orientation_error(target.rotation.matrix(), rotation);
    Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z)
}

fn ours_step(chain: &Chain, target: &Pose, q: &JointVector) -> JointVector {
    let (pose, jacobian) = chain.forward_and_jacobian(q);
    let twist = twist_to(target, &pose.translation.vector, pose.rotation.matrix());
    damped_least_squares(&jacobian, DAMPING, &twist).unwrap()
}

fn k_step(arm: &k::SerialChain<f64>, target: &Pose, q: &JointVector) -> JointVector {
    arm.set_joint_positions_unchecked(q.as_slice());
    let end = arm.end_transform();
    let j = k::jacobian(arm);
    let jacobian = Jacobian::from_fn(|r, c| j[(r, c)]);
    let t = end.translation.vector;
    let r = end.rotation.to_rotation_matrix();
    let position = Vector3::new(t.x, t.y, t.z);
    let rotation = Matrix3::from_fn(|i, c| r[(i, c)]);
    let twist = twist_to(target, &position, &rotation);
    damped_least_squares(&jacobian, DAMPING, &twist).unwrap()
}

fn bench_step(c: &mut Criterion) {
    // Both in base_link, k's world frame, so the two compute the very same numbers.
    let ours = Chain::from_urdf_file(URDF_PATH, "base_link", "tool0").unwrap();
    let k_chain = k::Chain::<f64>::from_urdf_file(URDF_PATH).unwrap();
    let arm = k::SerialChain::from_end(k_chain.find("joint_6_t-tool0").unwrap());
    let target = tool_down_pose(&Vector3::new(0.2, 0.05, 0.16));
    let qs = configurations(&ours);

    // Same answers, or the comparison means nothing.
    for q in &qs {
        let (a, b) = (ours_step(&ours, &target, q), k_step(&arm, &target, q));
        assert!(
            (a - b).norm() <= 1e-9 * (1.0 + a.norm()),
            "ours {a:?} vs k {b:?} at {q:?}"
        );
    }

    let mut group = c.benchmark_group("fk_jacobian_dls_step");
    let mut i = 0;
    group.bench_function("motomini_dik", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            ours_step(black_box(&ours), &target, black_box(&qs[i]))
        })
    });
    let mut i = 0;
    group.bench_function("k", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            k_step(black_box(&arm), &target, black_box(&qs[i]))
        })
    });
    group.finish();

    let mut group = c.benchmark_group("fk_jacobian");
    let mut i = 0;
    group.bench_function("motomini_dik", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            ours.forward_and_jacobian(black_box(&qs[i]))
        })
    });
    let mut i = 0;
    group.bench_function("k", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            arm.set_joint_positions_unchecked(black_box(&qs[i]).as_slice());
            (arm.end_transform(), k::jacobian(&arm))
        })
    });
    group.finish();
}

/// Where the step's time goes: each part alone, on the same configurations, plus the DLS
/// solve written with nalgebra's generic Cholesky for comparison with ours.
fn bench_parts(c: &mut Criterion) {
    let ours = Chain::from_urdf_file(URDF_PATH, "base_link", "tool0").unwrap();
    let qs = configurations(&ours);
    let target = tool_down_pose(&Vector3::new(0.2, 0.05, 0.16));
    let fkj: Vec<_> = qs.iter().map(|q| ours.forward_and_jacobian(q)).collect();
    let v = Vector6::repeat(0.1);
    let mut group = c.benchmark_group("parts");
    let mut i = 0;
    group.bench_function("sin_cos_x6", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(&qs[i]).map(|x| x.sin_cos().0)
        })
    });
    let mut i = 0;
    group.bench_function("forward", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            ours.forward(black_box(&qs[i]))
        })
    });
    let mut i = 0;
    group.bench_function("task_error", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            let (pose, _) = black_box(&fkj[i]);
            twist_to(&target, &pose.translation.vector, pose.rotation.matrix())
        })
    });
    let mut i = 0;
    group.bench_function("dls", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            let (_, jacobian) = black_box(&fkj[i]);
            damped_least_squares(jacobian, DAMPING, black_box(&v))
        })
    });
    let mut i = 0;
    group.bench_function("dls_nalgebra_cholesky", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            let (_, j) = black_box(&fkj[i]);
            let jjt = j * j.transpose() + nalgebra::Matrix6::identity() * (DAMPING * DAMPING);
            j.transpose() * jjt.cholesky().unwrap().solve(black_box(&v))
        })
    });
    group.finish();
}

criterion_group!(benches, bench_step, bench_parts);
criterion_main!(benches);
