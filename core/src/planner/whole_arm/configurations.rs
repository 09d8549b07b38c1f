//! The IK configurations the whole-arm planner starts and ends at: every pose's distinct IK
//! solutions with their clearances, the valid ones, the sides of a singularity start and goal
//! share, joint 1's passage between them, and the other branches of a point.

use nalgebra::{Translation3, Vector3};

use crate::arm::model::Clearance;
use crate::arm::validity::{name_singularity, Invalid};
use crate::kinematics::{ik, IkError, IkOptions, JointVector, Pose};
use crate::planner::random::SplitMix64;

use super::{option_error, Problem, WholeArmError, START_Q_TOLERANCE};

/// Further seeds of the search for distinct IK solutions (branches), after q = 0 (and the
/// start, for the goal), spread over the limits. The MotoMINI's limits leave one branch for a
/// tool-down pose in front of it (no elbow-down, no shoulder-back, no wrist flip), so a few suffice.
const IK_SEEDS: usize = 3;
/// Iterations of the IK from each further seed.
const IK_SEED_ITERATIONS: usize = 40;

/// Distinct IK solutions of the pose at `p` with the nominal orientation, with their
/// clearances; the error names `key` (`start`, `goal`) or `arm.tool_rpy`.
pub(super) fn pose_solutions(
    problem: &Problem,
    p: &Vector3<f64>,
    key: &'static str,
    seed_q: &[JointVector],
) -> Result<Vec<(JointVector, Clearance)>, WholeArmError> {
    let chain = problem.chain();
    let target = Pose::from_parts(Translation3::from(*p), problem.constraint.nominal);
    let mut rng = SplitMix64::new(0x5EED_0F1C);
    let limits = chain.limits().clone();
    let mut seeds: Vec<JointVector> = vec![JointVector::zeros()];
    seeds.extend_from_slice(seed_q);
    for _ in 0..IK_SEEDS {
        seeds.push(JointVector::from_fn(|i, _| {
            let l = &limits[i];
            l.lower_rad + (l.upper_rad - l.lower_rad) * (0.1 + 0.8 * rng.unit())
        }));
    }
    let mut found: Vec<(JointVector, Clearance)> = Vec::new();
    let mut first_error: Option<IkError> = None;
    let mut k = 0;
    while k < seeds.len() {
        let seed = seeds[k];
        let options = if k == 0 {
            IkOptions::default()
        } else {
            IkOptions { restarts: 0, max_iterations: IK_SEED_ITERATIONS, ..IkOptions::default() }
        };
        match ik(chain, &target, &seed, &options) {
            Ok(s) => {
                let q = s.q_rad;
                // Same branch: the same arm shape (joint 6 does not move a capsule).
                if !found.iter().any(|(f, _)| (0..5).all(|i| (f[i] - q[i]).abs() < 1e-3)) {
                    found.push((q, problem.clearance(&q)));
                    // The other wrist (joint_5_b mirrored about its singularity at π/2,
                    // joints 4 and 6 half a turn on), where the limits allow it.
                    if seeds.len() < 16 {
                        let pi = std::f64::consts::PI;
                        let mut flip = q;
                        flip[3] += if q[3] > 0.0 { -pi } else { pi };
                        flip[4] = pi - q[4];
                        flip[5] += if q[5] > 0.0 { -pi } else { pi };
                        if chain.within_limits(&flip) {
                            seeds.push(flip);
                        }
                    }
                }
            }
            Err(e) => {
                if first_error.is_none() {
                    first_error = Some(e);
                }
            }
        }
        k += 1;
    }
    if found.is_empty() {
        let [r, pi, y] = problem.scene.arm.tool_rpy;
        return Err(match first_error {
            Some(IkError::Unreachable { distance_m, reach_m, .. }) => WholeArmError::Scene {
                key,
                message: format!(
                    "[{:.4}, {:.4}, {:.4}] m is {distance_m:.4} m from the first joint, beyond the arm's reach of {reach_m:.4} m",
                    p.x, p.y, p.z
                ),
            },
            _ => WholeArmError::Scene {
                key: "arm.tool_rpy",
                message: format!(
                    "the tool orientation [{r}, {pi}, {y}] rad is not reachable at `{key}` [{:.4}, {:.4}, {:.4}] m: no joint configuration within the limits",
                    p.x, p.y, p.z
                ),
            },
        });
    }
    Ok(found)
}

/// The solutions the tracker can hold ([`Validity::check_configuration`]: the padded joint
/// ranges, σ, the margin), or the error naming `key`: the least bad solution's collision, or,
/// when a solution is clear, why the tracker cannot hold it.
///
/// [`Validity::check_configuration`]: crate::arm::validity::Validity::check_configuration
pub(super) fn valid_solutions(
    problem: &Problem,
    found: Vec<(JointVector, Clearance)>,
    key: &'static str,
) -> Result<Vec<JointVector>, WholeArmError> {
    let margin_m = problem.margin_m();
    let mut valid = Vec::with_capacity(found.len());
    let mut kinematic: Option<Invalid> = None;
    for (q, _) in &found {
        match problem.validity.check_configuration(q, None) {
            Ok(_) => valid.push(*q),
            Err(Invalid::Collision(_)) => {}
            Err(e) => kinematic = kinematic.or(Some(e)),
        }
    }
    if !valid.is_empty() {
        return Ok(valid);
    }
    let best = found
        .iter()
        .max_by(|a, b| a.1.clearance_m.total_cmp(&b.1.clearance_m))
        .map(|(_, c)| *c)
        .expect("at least one solution");
    let p = if key == "start" { problem.scene.start_m } else { problem.scene.goal_m };
    if let (Some(why), true) = (kinematic, best.clearance_m >= margin_m) {
        return Err(WholeArmError::Scene {
            key,
            message: format!(
                "at the {key} pose [{:.4}, {:.4}, {:.4}] m with arm.tool_rpy, no IK solution is one the tracker can hold: {}",
                p.x,
                p.y,
                p.z,
                problem.validity.explain(&why)
            ),
        });
    }
    let obstacle = best.obstacle_name();
    let how = if best.clearance_m < 0.0 {
        format!("{:.2} mm inside {obstacle}", -best.clearance_m * 1e3)
    } else {
        format!(
            "{:.2} mm from {obstacle}, within the margin {:.2} mm (`arm.min_clearance_m` plus the tracking allowance)",
            best.clearance_m * 1e3,
            margin_m * 1e3
        )
    };
    Err(WholeArmError::Scene {
        key,
        message: format!(
            "the arm collides at the {key} pose in every IK solution (the tool at [{:.4}, {:.4}, {:.4}] m with arm.tool_rpy): link `{}` is {how}",
            p.x, p.y, p.z, best.link_name
        ),
    })
}

/// The sign of det J start and goal share, with the starts and goals on it; refused at once
/// (before any search) when every start and every goal are on opposite sides: every joint path
/// between them crosses a singularity (σ = 0), where the tracker halts.
pub(super) fn common_side(
    problem: &Problem,
    starts: Vec<JointVector>,
    goals: Vec<JointVector>,
) -> Result<(Vec<JointVector>, Vec<JointVector>, f64), WholeArmError> {
    let v = &problem.validity;
    let first = v.side(&starts[0]);
    for side in [first, -first] {
        let s: Vec<JointVector> = starts.iter().copied().filter(|q| v.side(q) == side).collect();
        let g: Vec<JointVector> = goals.iter().copied().filter(|q| v.side(q) == side).collect();
        if !s.is_empty() && !g.is_empty() {
            return Ok((s, g, side));
        }
    }
    // Where the straight joint line from the start to the goal crosses: bisection on the sign.
    let (qs, qg) = (starts[0], goals[0]);
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if v.side(&(qs + mid * (qg - qs))) == first {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let at = qs + lo * (qg - qs);
    let (s, g) = (problem.scene.start_m, problem.scene.goal_m);
    let q_text = |q: &JointVector| q.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", ");
    Err(WholeArmError::Impossible {
        reason: format!(
            "start [{:.4}, {:.4}, {:.4}] m and goal [{:.4}, {:.4}, {:.4}] m are on opposite sides of a singularity in every IK solution with arm.tool_rpy (det J {} at the start, q = [{}] rad; {} at the goal, q = [{}] rad): every joint path between them crosses it ({}), where the tracker halts (HALT_FOR_SINGULARITY); no path with the tool at arm.tool_rpy at both ends can be tracked (a tilt allowance does not move the ends); move the goal or the start",
            s.x, s.y, s.z, g.x, g.y, g.z,
            if first > 0.0 { "> 0" } else { "< 0" },
            q_text(&qs),
            if first > 0.0 { "< 0" } else { "> 0" },
            q_text(&qg),
            name_singularity(problem.chain(), &at)
        ),
    })
}

/// The starts and goals joint 1 can turn between ([`Validity::check_first_joint_sweep`]: the
/// base column and the shoulder, which only joint 1 moves, keep the margin at every joint_1_s
/// value between); refused at once when no start-goal pair can: every path from the start
/// to the goal turns joint_1_s through a value where the base column (or the shoulder) is
/// within the margin of a sphere, whatever the other joints do. Before refusing, the start
/// and goal poses are solved again from seeds with joint_1_s half a turn on (the arm reaching
/// back over its base), so that no IK branch is left out.
///
/// [`Validity::check_first_joint_sweep`]: crate::arm::validity::Validity::check_first_joint_sweep
pub(super) fn first_joint_passage(
    problem: &Problem,
    starts: Vec<JointVector>,
    goals: Vec<JointVector>,
) -> Result<(Vec<JointVector>, Vec<JointVector>), WholeArmError> {
    let v = &problem.validity;
    let passable = |starts: &[JointVector], goals: &[JointVector]| {
        let mut first_block: Option<(JointVector, JointVector, Invalid)> = None;
        let mut s_ok = vec![false; starts.len()];
        let mut g_ok = vec![false; goals.len()];
        for (i, qs) in starts.iter().enumerate() {
            for (j, qg) in goals.iter().enumerate() {
                match v.check_first_joint_sweep(qs[0], qg[0]) {
                    Ok(_) => {
                        s_ok[i] = true;
                        g_ok[j] = true;
                    }
                    Err(e) => {
                        first_block.get_or_insert((*qs, *qg, e));
                    }
                }
            }
        }
        let keep = |qs: &[JointVector], ok: &[bool]| -> Vec<JointVector> {
            qs.iter().zip(ok).filter(|(_, &k)| k).map(|(q, _)| *q).collect()
        };
        (keep(starts, &s_ok), keep(goals, &g_ok), first_block)
    };
    let (s, g, block) = passable(&starts, &goals);
    if !s.is_empty() {
        return Ok((s, g));
    }
    // Every pair blocked: look for IK branches with joint 1 half a turn on before refusing.
    let mut starts = starts;
    let mut goals = goals;
    if problem.options.start_q_rad.is_none() {
        starts.extend(back_branches(problem, &problem.scene.start_m, &starts));
    }
    goals.extend(back_branches(problem, &problem.scene.goal_m, &goals));
    let (s, g, _) = passable(&starts, &goals);
    if !s.is_empty() {
        return Ok((s, g));
    }
    let (qs, qg, why) = block.expect("a blocked pair");
    let Invalid::Collision(c) = why else {
        return Err(WholeArmError::Impossible { reason: v.explain(&why) });
    };
    let names = problem.chain().joint_names();
    Err(WholeArmError::Impossible {
        reason: format!(
            "`{j1}` must turn from {a:.3} rad at the start to {b:.3} rad at the goal (every IK solution with arm.tool_rpy; its range is one interval, so every path passes every value between), and at `{j1}` = {at:.3} rad the {link} (which only `{j1}` moves, whatever the other joints do) is {clear:.2} mm from {k}, within the margin {m:.2} mm (`arm.min_clearance_m` plus the tracking allowance): no path can pass it; move {k} away from the base, or the start or the goal to the same side of it",
            j1 = names[0],
            a = qs[0],
            b = qg[0],
            at = c.q_rad[0],
            link = if c.link_name == "base_column" { "base column" } else { c.link_name.as_str() },
            clear = c.clearance_m * 1e3,
            k = c.obstacle_name(),
            m = c.margin_m * 1e3,
        ),
    })
}

/// Valid solutions on the plan's side of the pose at `p` (arm.tool_rpy) from seeds with joint 1
/// half a turn from each of `known`'s, not already in `known`.
fn back_branches(problem: &Problem, p: &Vector3<f64>, known: &[JointVector]) -> Vec<JointVector> {
    let chain = problem.chain();
    let limits = chain.limits();
    let target = Pose::from_parts(Translation3::from(*p), problem.constraint.nominal);
    let options = IkOptions { restarts: 0, max_iterations: IK_SEED_ITERATIONS, ..IkOptions::default() };
    let mut out: Vec<JointVector> = Vec::new();
    for q in known {
        for turn in [std::f64::consts::PI, -std::f64::consts::PI] {
            let q1 = q[0] + turn;
            if !limits[0].contains(q1) {
                continue;
            }
            for (q2, q3) in [(-1.2, 0.5), (-0.6, 1.2), (0.3, 0.0)] {
                let seed = JointVector::new(q1, q2, q3, 0.0, 1.0, 0.0);
                let Ok(sol) = ik(chain, &target, &seed, &options) else { continue };
                let q = sol.q_rad;
                let new = !known.iter().chain(&out).any(|f| (0..5).all(|i| (f[i] - q[i]).abs() < 1e-3));
                if new && problem.validity.check_configuration(&q, Some(problem.side)).is_ok() {
                    out.push(q);
                }
            }
        }
    }
    out
}

/// The start configuration(s): `start_q_rad` checked, or the clear IK solutions.
pub(super) fn start_configurations(problem: &Problem) -> Result<Vec<JointVector>, WholeArmError> {
    let scene = problem.scene;
    let Some(q) = problem.options.start_q_rad else {
        let found = pose_solutions(problem, &scene.start_m, "start", &[])?;
        return valid_solutions(problem, found, "start");
    };
    let chain = problem.chain();
    if !q.iter().all(|v| v.is_finite()) {
        return Err(option_error("start_q_rad", format!("{:?} has a non-finite value", q.as_slice())));
    }
    if !chain.within_limits(&q) {
        return Err(option_error("start_q_rad", format!("{:?} rad is outside the joint limits", q.as_slice())));
    }
    let pose = chain.forward(&q);
    let off = (pose.translation.vector - scene.start_m).norm();
    if off > START_Q_TOLERANCE {
        return Err(option_error("start_q_rad", format!("puts the tool {:.4} m from `start`", off)));
    }
    if !problem.constraint.admits(&pose.rotation, START_Q_TOLERANCE) {
        return Err(option_error(
            "start_q_rad",
            "the tool orientation there is not admissible (arm.tool_rpy, arm.tool_tilt_max_deg, arm.tool_yaw)",
        ));
    }
    let q = problem.constraint.project(chain, problem.validity.rules(), &q).unwrap_or(q);
    let c = problem.clearance(&q);
    valid_solutions(problem, vec![(q, c)], "start")
}
