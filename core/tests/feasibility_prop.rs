//! Property test of the feasibility pass (issue 12): random data files within and beyond the
//! arm's reach, from the mock's start pose (the paper's start, tool down).
//!
//! Oracle, independent of the library's kinematics and IK: the `k` crate's forward kinematics
//! and Jacobian (URDF read by `k`, world frame `base_link`) and a plain Levenberg-Marquardt
//! solve written here, swept densely along the reference (every 25 ms sample split in
//! `SWEEP_SPLIT` pieces, each solved from the previous solution: a continuous joint path),
//! inside the URDF limits less the loop's margin (pieces whose joints change more than 0.25 rad
//! halved again). A data file is feasible for the oracle when every piece converges, every
//! sample's solution (what the node commands) lies inside those limits, and the smallest singular value of k's Jacobian (nalgebra's SVD) stays at or
//! above the loop's halt threshold (0.004) along the sweep.
//!
//! Property: `feasibility::preflight` lets the node move (`may_move`) exactly for the files the
//! oracle finds feasible; for the others the node sends nothing (it returns before
//! robot_enable: `may_move` is false and the refusal names the sample's data-file line). For
//! an accepted file, the closed-loop DIK computed ahead (what `~mode: trajectory` sends, the
//! streaming law on an ideal plant) stays inside the joint limits and either reaches the goal or
//! ends with an error (the node's goal timeout), never runs on: IK feasibility does not
//! guarantee the DIK law completes. A fast path whose joint path runs close to a joint limit
//! can hold the law at that limit (the whole joint velocity is scaled, so the other joints
//! cannot make up for it); `the_generator_gives_both_feasible_and_infeasible_files` prints how
//! often.
//! The pieces between two samples are solved without the limits: the arm is commanded at the
//! samples only and the controller interpolates the joint commands between them, so the IK
//! solutions of the poses in between are never commanded.
//! Cases where the oracle's verdict changes with the limits moved by ±1 mrad, or whose smallest
//! singular value is within 25 % of the halt threshold, are borderline and discarded.

use motomini_dik::arm::feasibility::{preflight, ArmSetup, FeasibilityOptions, Preflight};
use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::datafile;
use motomini_dik::dik::modes::ahead::joint_trajectory;
use motomini_dik::dik::TrackerConfig;
use motomini_dik::kinematics::{tool_down_rotation, Chain, JointVector};
use motomini_dik::reference::Reference;
use nalgebra::{Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};
use proptest::prelude::*;

const URDF_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../urdf/motomini.urdf");
const MOCK_START: [f64; 6] =
    [0.4500297738086902, 0.4612176557953227, -0.13579926600132586, 0.0, 0.5970169217966892, -0.4500297738086963];
const START: [f64; 3] = [0.207, 0.1, 0.015];
/// `base` is 0.103 m above `base_link` (URDF joint base_link-base).
const BASE_IN_BASE_LINK_Z_M: f64 = 0.103;
const MARGIN_RAD: f64 = 0.01;
const SWEEP_SPLIT: usize = 4;
const SINGULARITY_HALT: f64 = 0.004;

struct Oracle {
    arm: k::SerialChain<f64>,
    lower: [f64; 6],
    upper: [f64; 6],
    /// Smallest σ_min of the Jacobian met by the last sweep ...
    min_sigma: std::cell::Cell<f64>,
    /// ... and the sign of det J at the last solution, and whether it changed (a singularity
    /// crossed between two pieces).
    det_sign: std::cell::Cell<f64>,
    crossed: std::cell::Cell<bool>,
}

impl Oracle {
    fn new(shift_rad: f64) -> Oracle {
        let chain = k::Chain::<f64>::from_urdf_file(URDF_PATH).unwrap();
        let end = chain.find("joint_6_t-tool0").unwrap().clone();
        let arm = k::SerialChain::from_end(&end);
        let mut lower = [0.0; 6];
        let mut upper = [0.0; 6];
        for (i, j) in arm.iter_joints().enumerate() {
            let l = j.limits.as_ref().unwrap();
            lower[i] = l.min + MARGIN_RAD + shift_rad;
            upper[i] = l.max - MARGIN_RAD - shift_rad;
        }
        Oracle {
            arm,
            lower,
            upper,
            min_sigma: std::cell::Cell::new(f64::INFINITY),
            det_sign: std::cell::Cell::new(0.0),
            crossed: std::cell::Cell::new(false),
        }
    }

    fn clamp(&self, q: &mut [f64; 6]) {
        for i in 0..6 {
            q[i] = q[i].clamp(self.lower[i], self.upper[i]);
        }
    }

    fn error(&self, q: &[f64; 6], p_base_link: &Vector3<f64>, r: &Rotation3<f64>) -> (Vector6<f64>, Matrix6<f64>) {
        self.arm.set_joint_positions_unchecked(q);
        self.arm.update_transforms();
        // k's nalgebra is another version: through plain numbers.
        let t = self.arm.end_transform().to_homogeneous();
        let j = k::jacobian(&self.arm);
        let ep = p_base_link - Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
        let rot = Rotation3::from_matrix_unchecked(Matrix3::from_fn(|a, b| t[(a, b)]));
        let eo = UnitQuaternion::from_rotation_matrix(&(r * rot.inverse())).scaled_axis();
        (Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z), Matrix6::from_fn(|a, b| j[(a, b)]))
    }

    /// Levenberg-Marquardt from `q`, projected into the limits when `commanded` (a sample), free
    /// between samples; Some(solution) on convergence.
    fn solve(&self, q: &[f64; 6], p_base_link: &Vector3<f64>, r: &Rotation3<f64>, commanded: bool) -> Option<[f64; 6]> {
        let mut q = *q;
        if commanded {
            self.clamp(&mut q);
        }
        let (mut e, mut j) = self.error(&q, p_base_link, r);
        let mut lambda = 1e-3;
        for _ in 0..400 {
            if e.fixed_rows::<3>(0).norm() < 1e-7 && e.fixed_rows::<3>(3).norm() < 1e-6 {
                let sigma = j.svd(false, false).singular_values.min();
                self.min_sigma.set(self.min_sigma.get().min(sigma));
                let sign = j.determinant().signum();
                if self.det_sign.get() * sign < 0.0 {
                    self.crossed.set(true);
                }
                self.det_sign.set(sign);
                return Some(q);
            }
            let a = j * j.transpose() + Matrix6::identity() * (lambda * lambda);
            let dq = j.transpose() * a.lu().solve(&e)?;
            let mut trial = q;
            for i in 0..6 {
                trial[i] += dq[i].clamp(-0.3, 0.3);
            }
            if commanded {
                self.clamp(&mut trial);
            }
            let (e2, j2) = self.error(&trial, p_base_link, r);
            if e2.norm() < e.norm() {
                q = trial;
                e = e2;
                j = j2;
                lambda = (lambda * 0.3).max(1e-6);
            } else {
                lambda *= 10.0;
                if lambda > 1e3 {
                    return None;
                }
            }
        }
        None
    }

    /// From `q` (a solution at `a`) to `b` in small, continuous moves: pieces whose joint change
    /// exceeds 0.25 rad are halved again (down to 1/1024 of a sample step).
    fn follow(
        &self,
        q: &[f64; 6],
        a: &Vector3<f64>,
        b: &Vector3<f64>,
        r: &Rotation3<f64>,
        depth: u32,
        commanded: bool,
    ) -> Option<[f64; 6]> {
        if let Some(next) = self.solve(q, b, r, commanded) {
            if (0..6).all(|i| (next[i] - q[i]).abs() <= 0.25) {
                return Some(next);
            }
        }
        if depth >= 10 {
            return None;
        }
        let mid = (a + b) * 0.5;
        let q_mid = self.follow(q, a, &mid, r, depth + 1, false)?;
        self.follow(&q_mid, &mid, b, r, depth + 1, commanded)
    }

    /// The dense continuous sweep along the reference's samples.
    fn feasible(&self, reference: &Reference, q0: &[f64; 6]) -> bool {
        self.min_sigma.set(f64::INFINITY);
        self.det_sign.set(0.0);
        self.crossed.set(false);
        self.reachable(reference, q0) && self.min_sigma.get() >= SINGULARITY_HALT && !self.crossed.get()
    }

    fn reachable(&self, reference: &Reference, q0: &[f64; 6]) -> bool {
        let r = tool_down_rotation();
        let up = Vector3::new(0.0, 0.0, BASE_IN_BASE_LINK_Z_M);
        let samples = reference.samples();
        let Some(mut q) = self.solve(q0, &(samples[0].position_m + up), &r, true) else { return false };
        for w in samples.windows(2) {
            for s in 1..=SWEEP_SPLIT {
                let a =
                    w[0].position_m + (w[1].position_m - w[0].position_m) * ((s - 1) as f64 / SWEEP_SPLIT as f64) + up;
                let b = w[0].position_m + (w[1].position_m - w[0].position_m) * (s as f64 / SWEEP_SPLIT as f64) + up;
                let Some(next) = self.follow(&q, &a, &b, &r, 0, s == SWEEP_SPLIT) else { return false };
                q = next;
            }
        }
        true
    }
}

/// A data file: the start, then 1-3 points around the arm, from well inside the tool-down
/// workspace to beyond it (cylindrical: horizontal distance from joint 1's axis, bearing, height).
fn data_file() -> impl Strategy<Value = String> {
    let point = (0.08f64..0.4, -1.6f64..1.6, -0.14f64..0.16, 0.1f64..0.6);
    prop::collection::vec(point, 1..=3).prop_map(|pts| {
        let mut text = format!("# random\n{} {} {} 0.4\n", START[0], START[1], START[2]);
        for (r, bearing, z, dt) in pts {
            text.push_str(&format!("{:.4} {:.4} {z:.4} {dt:.3}\n", r * bearing.cos(), r * bearing.sin()));
        }
        text
    })
}

/// What a case came out as.
#[derive(Debug, PartialEq, Eq)]
enum Verdict {
    Accepted,
    /// Accepted, and the DIK computed ahead ended with an error instead of at the goal.
    AcceptedDikStalled,
    Refused,
}

/// The property on one data file (see the module doc).
fn property(text: &str) -> Result<Verdict, TestCaseError> {
    let chain = Chain::motomini().unwrap();
    let limiter = JointLimiter::new(&chain, 0.9, MARGIN_RAD, 10.0).unwrap();
    let n = datafile::parse_numbered(text, "random.txt").unwrap();
    let reference = Reference::from_path(&n.points, 0.025).unwrap().with_source_lines(&n.lines).unwrap();
    let rd: Matrix3<f64> = *tool_down_rotation().matrix();
    let q0 = JointVector::from_column_slice(&MOCK_START);

    let strict_oracle = Oracle::new(1e-3);
    let strict = strict_oracle.feasible(&reference, &MOCK_START);
    let loose = Oracle::new(-1e-3).feasible(&reference, &MOCK_START);
    if strict != loose {
        return Err(TestCaseError::reject("borderline: a joint within 1 mrad of the margin"));
    }
    let sigma = strict_oracle.min_sigma.get();
    if (0.8 * SINGULARITY_HALT..1.25 * SINGULARITY_HALT).contains(&sigma) {
        return Err(TestCaseError::reject("borderline: near the singularity threshold"));
    }
    let decision =
        preflight(&ArmSetup::new(&chain, &rd, &limiter), &reference, &q0, 0.001, 0.01, &FeasibilityOptions::default());
    match &decision {
        Preflight::Refuse(e) => {
            prop_assert!(!strict, "refused, but the oracle follows it: {e}\n{text}");
            prop_assert!(!decision.may_move());
            let line = e.line().unwrap();
            prop_assert!(n.lines.contains(&line) && line > n.lines[0], "line {line} of\n{text}");
            Ok(Verdict::Refused)
        }
        Preflight::Go(_) => {
            prop_assert!(strict, "accepted, but the oracle cannot follow it\n{text}");
            prop_assert!(decision.may_move());
            // What trajectory mode would send: the DIK computed ahead reaches the goal.
            let config = TrackerConfig::default();
            let ahead = match joint_trajectory(&ArmSetup::new(&chain, &rd, &limiter), &reference, &config, &q0, 0.025) {
                Ok(a) => a,
                Err(e) => {
                    let e = e.to_string();
                    prop_assert!(e.contains("not reached"), "the DIK ended with an unexpected error: {e}\n{text}");
                    return Ok(Verdict::AcceptedDikStalled);
                }
            };
            for s in &ahead.samples {
                prop_assert!(chain.within_limits(&s.q_rad));
            }
            let last = ahead.samples.last().unwrap();
            let error_m = (chain.forward(&last.q_rad).translation.vector - reference.goal_m()).norm();
            prop_assert!(error_m < 1e-3, "the DIK ends {:.3} mm from the goal\n{}", error_m * 1e3, text);
            Ok(Verdict::Accepted)
        }
        other => Err(TestCaseError::fail(format!("unexpected {other:?}"))),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn the_pass_accepts_exactly_what_a_dense_independent_ik_sweep_can_follow(text in data_file()) {
        property(&text)?;
    }
}

/// Found by the search: a fast move whose IK between two samples runs 1-5 mrad into the
/// margin while every sample stays out of it. The node commands the samples only, so it moves.
#[test]
fn a_path_whose_ik_between_samples_enters_the_margin_is_judged_at_the_samples() {
    let text = "# random\n0.207 0.1 0.015 0.4\n0.0406 0.2832 0.0853 0.370\n0.1755 -0.0924 -0.1076 0.100\n";
    match property(text) {
        Ok(_) | Err(TestCaseError::Reject(_)) => {}
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn the_generator_gives_both_feasible_and_infeasible_files() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut accepted, mut stalled, mut refused, mut borderline) = (0, 0, 0, 0);
    for _ in 0..200 {
        let text = data_file().new_tree(&mut runner).unwrap().current();
        match property(&text) {
            Ok(Verdict::Accepted) => accepted += 1,
            Ok(Verdict::AcceptedDikStalled) => stalled += 1,
            Ok(Verdict::Refused) => refused += 1,
            Err(TestCaseError::Reject(_)) => borderline += 1,
            Err(e) => panic!("{e}"),
        }
    }
    println!("200 random data files: {accepted} accepted (the DIK reaches the goal), {stalled} accepted (the DIK computed ahead stops at its goal timeout), {refused} refused, {borderline} borderline (discarded)");
    assert!(accepted + stalled >= 30 && refused >= 30, "{accepted} + {stalled} accepted, {refused} refused");
}
