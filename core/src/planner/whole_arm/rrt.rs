//! RRT-Connect (Kuffner & LaValle 2000) in the joint space, on the orientation constraint.
//!
//! Two trees: one rooted at the start configuration(s) (and holding the field's path, whose
//! edges are certified already), one at the goal's collision-free IK solutions. Each iteration
//! draws a configuration uniformly in the joint limits, **extends** one tree towards it by at
//! most `joint_step_max_rad` and **connects** the other tree to the new node (extends until it
//! reaches it or is trapped); then the trees swap roles. Every new state is projected onto the
//! orientation constraint ([`super::constraint::ToolConstraint::project`]) and every edge is
//! certified by the continuous check. A step is trapped when the projection fails, moves the
//! state too far, makes no progress towards the target, or the edge fails the check.
//!
//! Distances ignore joint 6: it moves no capsule, and on the constraint the projection sets it.
//! Nearest neighbours by linear scan (the trees stay at a few thousand nodes).

use super::Problem;
use crate::kinematics::JointVector;
use crate::planner::random::SplitMix64;

/// Weights of the joints in the tree metric (joint 6 moves no capsule).
const WEIGHTS: [f64; 6] = [1.0, 1.0, 1.0, 1.0, 1.0, 0.0];
/// Within this distance (rad) a target is reached.
const REACHED_RAD: f64 = 1e-9;

#[inline]
fn distance2(a: &JointVector, b: &JointVector) -> f64 {
    (0..6).map(|i| WEIGHTS[i] * (a[i] - b[i]) * (a[i] - b[i])).sum()
}

struct Tree {
    q: Vec<JointVector>,
    parent: Vec<usize>,
}

const ROOT: usize = usize::MAX;

impl Tree {
    fn new(capacity: usize) -> Tree {
        Tree { q: Vec::with_capacity(capacity), parent: Vec::with_capacity(capacity) }
    }
    fn add(&mut self, q: JointVector, parent: usize) -> usize {
        self.q.push(q);
        self.parent.push(parent);
        self.q.len() - 1
    }
    fn nearest(&self, target: &JointVector) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (i, q) in self.q.iter().enumerate() {
            let d = distance2(q, target);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }
    /// Configurations from the root to node `i`.
    fn branch(&self, mut i: usize) -> Vec<JointVector> {
        let mut out = Vec::new();
        while i != ROOT {
            out.push(self.q[i]);
            i = self.parent[i];
        }
        out.reverse();
        out
    }
}

enum Grow {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

/// One projected step of `tree` towards `target` (`node`: a node of the other tree, on the
/// constraint; otherwise a random sample).
fn extend(problem: &Problem, tree: &mut Tree, target: &JointVector, node: bool) -> Grow {
    let step = problem.options.joint_step_max_rad;
    let near_index = tree.nearest(target);
    let near = tree.q[near_index];
    let d = distance2(&near, target).sqrt();
    // Joint 6 follows the projection (or stays, with the yaw free), never a random sample;
    // on the last step to a tree node with the yaw fixed it takes the node's value (its turn
    // nearest to ours: the same orientation), so the trees can meet exactly.
    let mut goal = *target;
    goal[5] = if node && d <= step && !problem.constraint.yaw_free {
        let tau = std::f64::consts::TAU;
        target[5] + tau * ((near[5] - target[5]) / tau).round()
    } else {
        near[5]
    };
    let candidate = if d <= step { goal } else { near + (goal - near) * (step / d) };
    let Some(new) = problem.constraint.project(problem.chain(), problem.validity.rules(), &candidate) else {
        return Grow::Trapped;
    };
    let moved = (new - near).amax();
    let remaining = distance2(&new, target).sqrt();
    if moved < 1e-6 || moved > 2.0 * step || remaining >= d {
        return Grow::Trapped;
    }
    if problem.check(&near, &new).is_err() {
        return Grow::Trapped;
    }
    let index = tree.add(new, near_index);
    if remaining <= REACHED_RAD {
        Grow::Reached(index)
    } else {
        Grow::Advanced(index)
    }
}

/// Extends `tree` towards `target` until it reaches it or is trapped.
fn connect(problem: &Problem, tree: &mut Tree, target: &JointVector) -> Grow {
    loop {
        match extend(problem, tree, target, true) {
            Grow::Advanced(_) => continue,
            other => return other,
        }
    }
}

/// The path through the two branches, which meet at (nearly) the same configuration up to
/// joint 6. With the yaw fixed, joint 6 of the two sides may differ by whole turns (the same
/// orientation): the goal side is shifted by them if its joint 6 stays within the limits.
fn join(problem: &Problem, mut path: Vec<JointVector>, mut back: Vec<JointVector>) -> Option<Vec<JointVector>> {
    let (Some(meet_a), Some(meet_b)) = (path.last(), back.last()) else { return None };
    if !problem.constraint.yaw_free {
        let tau = std::f64::consts::TAU;
        let delta = meet_a[5] - meet_b[5];
        let turns = (delta / tau).round();
        if (delta - turns * tau).abs() > 1e-6 {
            return None;
        }
        if turns != 0.0 {
            let rules = problem.validity.rules();
            for q in back.iter_mut() {
                q[5] += turns * tau;
                if rules.check_range(q).is_err() {
                    return None;
                }
            }
        }
    }
    back.reverse();
    // The meeting configuration is in both branches: keep the start side's.
    path.extend(back.into_iter().skip(1));
    Some(path)
}

/// Result of [`connect_trees`].
pub(crate) struct Found {
    pub path: Option<Vec<JointVector>>,
    pub iterations: usize,
    pub nodes: usize,
}

/// RRT-Connect from `starts` (and the certified `seed_path`, which begins at `starts[0]`) to
/// any of `goals`.
pub(crate) fn connect_trees(
    problem: &Problem,
    starts: &[JointVector],
    goals: &[JointVector],
    seed_path: &[JointVector],
    rng: &mut SplitMix64,
) -> Found {
    let capacity = 4096;
    let mut a = Tree::new(capacity);
    let mut b = Tree::new(capacity);
    for q in starts {
        a.add(*q, ROOT);
    }
    // The field's path hangs from the first start.
    let mut parent = 0;
    for q in seed_path.iter().skip(1) {
        parent = a.add(*q, parent);
    }
    for q in goals {
        b.add(*q, ROOT);
    }
    let limits = problem.chain().limits().clone();
    let mut a_is_start = true;
    let max = problem.options.rrt_iterations_max;
    // The first sample is the goal itself: a direct connection is often enough.
    for iteration in 0..max {
        let sample = if iteration == 0 {
            goals[0]
        } else {
            JointVector::from_fn(|i, _| rng.range(limits[i].lower_rad, limits[i].upper_rad))
        };
        let new = match extend(problem, &mut a, &sample, iteration == 0) {
            Grow::Trapped => None,
            Grow::Advanced(i) | Grow::Reached(i) => Some(i),
        };
        if let Some(i) = new {
            let target = a.q[i];
            if let Grow::Reached(j) = connect(problem, &mut b, &target) {
                let (start_tree, start_node, goal_tree, goal_node) =
                    if a_is_start { (&a, i, &b, j) } else { (&b, j, &a, i) };
                if let Some(path) = join(problem, start_tree.branch(start_node), goal_tree.branch(goal_node)) {
                    return Found { path: Some(path), iterations: iteration + 1, nodes: a.q.len() + b.q.len() };
                }
            }
        }
        std::mem::swap(&mut a, &mut b);
        a_is_start = !a_is_start;
    }
    Found { path: None, iterations: max, nodes: a.q.len() + b.q.len() }
}
