//! FK + Jacobian + DLS step: this project's chain against the `k` crate (openrr), side by
//! side on the same 1024 random in-limit configurations of the MotoMINI URDF.
//!
//! Run: `motomini_cargo bench --bench kinematics` (after `source scripts/env.sh`).
//! Each step: forward kinematics of tool0, the 6x6 geometric Jacobian, the task error to a
//! fixed tool-down target, and the damped least-squares joint velocity (paper eq. 19, k = 0.05).
//! `k` side: set joint positions, end transform, `k::jacobian`, then the same error and the
//! same DLS solve (its Jacobian copied into a fixed 6x6 matrix).

use std::hint::black_box;

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use motomini_dik::kinematics::dls::damped_least_squares;
use motomini_dik::kinematics::{ik, orientation_error, tool_down_pose, Chain, IkOptions, Jacobian, JointVector, Pose};
use nalgebra::{Matrix3, Vector3, Vector6};
use rand::{rngs::StdRng, Rng, SeedableRng};

#[path = "common/cpu_time.rs"]
mod cpu_time;
use cpu_time::thread_cpu_time_ns;

const URDF_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../urdf/motomini.urdf");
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

fn bench_step<M: Measurement>(c: &mut Criterion<M>, suffix: &str) {
    // Both in base_link, k's world frame, so the two compute the very same numbers.
    let ours = Chain::from_urdf_file(URDF_PATH, "base_link", "tool0").unwrap();
    let k_chain = k::Chain::<f64>::from_urdf_file(URDF_PATH).unwrap();
    let arm = k::SerialChain::from_end(k_chain.find("joint_6_t-tool0").unwrap());
    let target = tool_down_pose(&Vector3::new(0.2, 0.05, 0.16));
    let qs = configurations(&ours);

    // Same answers, or the comparison means nothing.
    for q in &qs {
        let (a, b) = (ours_step(&ours, &target, q), k_step(&arm, &target, q));
        assert!((a - b).norm() <= 1e-9 * (1.0 + a.norm()), "ours {a:?} vs k {b:?} at {q:?}");
    }

    let mut group = c.benchmark_group(format!("fk_jacobian_dls_step{suffix}"));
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

    let mut group = c.benchmark_group(format!("fk_jacobian{suffix}"));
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
fn bench_parts<M: Measurement + 'static>(c: &mut Criterion<M>) {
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

/// Numeric IK (not part of the control cycle; for start configurations and checks): targets
/// are the poses of the benchmark configurations, seeded 0.1 rad away from the answer.
fn bench_ik<M: Measurement + 'static>(c: &mut Criterion<M>) {
    let chain = Chain::motomini().unwrap();
    let qs = configurations(&chain);
    let targets: Vec<Pose> = qs.iter().map(|q| chain.forward(q)).collect();
    let seeds: Vec<JointVector> = qs
        .iter()
        .enumerate()
        .map(|(k, q)| q + JointVector::from_fn(|i, _| 0.1 * (((k * 7 + i * 3) % 5) as f64 - 2.0) / 2.0))
        .collect();
    let options = IkOptions::default();
    let mut i = 0;
    c.bench_function("ik/near_seed", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            ik(&chain, black_box(&targets[i]), &seeds[i], &options).map(|s| s.q_rad)
        })
    });
}

fn bench_step_wall_time(c: &mut Criterion) {
    bench_step(c, "");
}

fn bench_step_cpu_time(c: &mut Criterion<ThreadCpuTime>) {
    bench_step(c, "_cpu_time");
}

/// CPU time of the benchmark thread (`CLOCK_THREAD_CPUTIME_ID`, ns): on this shared 2-core
/// machine other engineers' builds preempt the benchmark, which inflates wall-clock figures;
/// thread CPU time counts only the time the step actually ran.
struct ThreadCpuTime;

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_time_ns()
    }
    fn end(&self, start: u64) -> u64 {
        thread_cpu_time_ns() - start
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, value: &u64) -> f64 {
        *value as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &CpuNanoseconds
    }
}

struct CpuNanoseconds;

impl ValueFormatter for CpuNanoseconds {
    fn scale_values(&self, typical_ns: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if typical_ns < 1e3 {
            (1.0, "ns (cpu)")
        } else if typical_ns < 1e6 {
            (1e-3, "µs (cpu)")
        } else {
            (1e-6, "ms (cpu)")
        };
        values.iter_mut().for_each(|v| *v *= factor);
        unit
    }
    fn scale_throughputs(&self, _typical: f64, _throughput: &Throughput, values: &mut [f64]) -> &'static str {
        // Not used by these benchmarks: report per-iteration CPU time.
        values.iter_mut().for_each(|v| *v = 1e9 / *v);
        "iter/s (cpu)"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

criterion_group!(benches, bench_step_wall_time);
criterion_group! {
    name = cpu_time_benches;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = bench_step_cpu_time, bench_parts, bench_ik
}
criterion_main!(benches, cpu_time_benches);
