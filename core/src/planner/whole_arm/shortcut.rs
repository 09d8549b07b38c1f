//! Shortcutting a sampled joint path with straight tool lines.
//!
//! A shortcut between path vertices i < j moves the tool point on the straight line from p_i
//! to p_j, the tool axis on the great circle between theirs and the twist linearly (so every
//! pose is admissible), in steps of at most `line_step_m` (and [`LINE_STEP_RAD`] of turn);
//! each pose is solved by Newton steps (damped least squares, paper eq. 19) from the previous
//! configuration, which keeps the arm on its branch, and every joint segment is certified by
//! the continuous check. The line must end on vertex j itself (the same branch); it replaces
//! the vertices between when it shortens the tool's path. First the whole path is tried, then
//! random pairs of vertices (OMPL's `reduceVertices`, with the tool's path length as the cost).

use super::constraint::{angle_between, tool_axis};
use super::Problem;
use crate::arm::validity::solve_pose;
use crate::kinematics::{Jacobian, JointVector, Pose};
use crate::planner::random::SplitMix64;

/// Largest turn of the tool between two line poses (rad).
pub const LINE_STEP_RAD: f64 = 0.05;
/// Consecutive failed attempts after which shortcutting stops.
const GIVE_UP_AFTER: usize = 20;

/// Result of [`shorten`].
pub(crate) struct ShortcutStats {
    pub attempts: usize,
    pub accepted: usize,
}

/// Newton steps from `q` to `target` in the planner's joint ranges (the solution and its
/// Jacobian); `None` if they do not converge.
fn solve(problem: &Problem, q: &JointVector, target: &Pose) -> Option<(JointVector, Jacobian)> {
    solve_pose(problem.chain(), problem.validity.rules(), q, target)
}

/// The straight tool line from `from` to `to` as certified joint configurations (the first
/// excluded, the last `to` itself), or `None`.
pub(crate) fn tool_line(problem: &Problem, from: &JointVector, to: &JointVector, out: &mut Vec<JointVector>) -> bool {
    out.clear();
    let chain = problem.chain();
    let c = &problem.constraint;
    let (a, b) = (chain.forward(from), chain.forward(to));
    let (pa, pb) = (a.translation.vector, b.translation.vector);
    let (za, zb) = (tool_axis(&a.rotation), tool_axis(&b.rotation));
    let (ta, tb) = (c.twist_rad(&a.rotation), c.twist_rad(&b.rotation));
    let turn = angle_between(&za, &zb);
    let mut twist_change = tb - ta;
    let tau = std::f64::consts::TAU;
    twist_change -= tau * (twist_change / tau).round();
    let steps = ((pb - pa).norm() / problem.options.line_step_m)
        .max(turn / LINE_STEP_RAD)
        .max(if c.yaw_free { twist_change.abs() / LINE_STEP_RAD } else { 0.0 })
        .ceil()
        .max(1.0) as usize;
    let joint_step = problem.options.joint_step_max_rad;
    let mut q = *from;
    for k in 1..=steps {
        let s = k as f64 / steps as f64;
        let (next, jacobian) = if k == steps {
            // The line must land on `to` itself (its branch, its joint 6).
            let Some((last, _)) = solve(problem, &q, &b) else { return false };
            if (last - to).amax() > 1e-6 {
                return false;
            }
            (*to, None)
        } else {
            let axis = if turn > 1e-12 { za.slerp(&zb, s) } else { za };
            let target = c.pose(&(pa + s * (pb - pa)), &axis, ta + s * twist_change);
            let Some((v, j)) = solve(problem, &q, &target) else { return false };
            (v, Some(j))
        };
        if (next - q).amax() > joint_step {
            return false;
        }
        let valid = match jacobian {
            Some(j) => problem.validity.check_joint_step_with(&q, &next, &j, problem.side),
            None => problem.check(&q, &next),
        };
        if valid.is_err() {
            return false;
        }
        out.push(next);
        q = next;
    }
    true
}

fn tool_length(problem: &Problem, path: &[JointVector]) -> f64 {
    path.windows(2).map(|w| (problem.tool_point(&w[1]) - problem.tool_point(&w[0])).norm()).sum()
}

/// Greedy string pulling: from each vertex i, the farthest vertex j a tool line reaches
/// (the end first, then a binary search between i + 1 and the end), then on from j.
fn pull(problem: &Problem, path: &mut Vec<JointVector>, stats: &mut ShortcutStats, line: &mut Vec<JointVector>) {
    let n = path.len();
    let mut out = Vec::with_capacity(n);
    out.push(path[0]);
    let mut best_line = Vec::with_capacity(256);
    let mut i = 0;
    while i + 1 < n {
        let budget = |stats: &ShortcutStats| stats.attempts < problem.options.shortcut_attempts;
        let mut reached = None;
        let end = n - 1;
        if end > i + 1 && budget(stats) {
            stats.attempts += 1;
            if tool_line(problem, &path[i], &path[end], line) {
                reached = Some(end);
                std::mem::swap(&mut best_line, line);
            }
        }
        if reached.is_none() {
            // lo: reachable (the path's own segment, or a line found); hi: the highest untried.
            let (mut lo, mut hi) = (i + 1, end.saturating_sub(1));
            while lo < hi && budget(stats) {
                let j = (lo + hi).div_ceil(2);
                stats.attempts += 1;
                if tool_line(problem, &path[i], &path[j], line) {
                    reached = Some(j);
                    std::mem::swap(&mut best_line, line);
                    lo = j;
                } else {
                    hi = j - 1;
                }
            }
        }
        match reached {
            Some(j) => {
                stats.accepted += 1;
                out.extend_from_slice(&best_line);
                i = j;
            }
            None => {
                out.push(path[i + 1]);
                i += 1;
            }
        }
    }
    *path = out;
}

/// Shortens `path` (vertices; every segment certified) in place; it stays certified.
pub(crate) fn shorten(problem: &Problem, path: &mut Vec<JointVector>, rng: &mut SplitMix64) -> ShortcutStats {
    let mut stats = ShortcutStats { attempts: 0, accepted: 0 };
    let mut line = Vec::with_capacity(256);
    if path.len() > 2 {
        pull(problem, path, &mut stats, &mut line);
    }
    let mut failures = 0;
    while stats.attempts < problem.options.shortcut_attempts && path.len() > 2 && failures < GIVE_UP_AFTER {
        let n = path.len();
        let i = (rng.unit() * (n - 2) as f64) as usize;
        let j = (i + 2 + (rng.unit() * (n - i - 2) as f64) as usize).min(n - 1);
        stats.attempts += 1;
        let before = tool_length(problem, &path[i..=j]);
        if tool_line(problem, &path[i], &path[j], &mut line) {
            let mut candidate = Vec::with_capacity(line.len() + 1);
            candidate.push(path[i]);
            candidate.extend_from_slice(&line);
            if tool_length(problem, &candidate) < before - 1e-6 {
                path.splice(i + 1..=j, line.iter().copied());
                stats.accepted += 1;
                failures = 0;
                continue;
            }
        }
        failures += 1;
    }
    stats
}
