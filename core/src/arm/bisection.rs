//! The certified bisection of a joint motion, one routine for every distance the arm keeps:
//! its capsules from the obstacles ([`super::swept`]) and from each other
//! ([`super::self_collision`]).
//!
//! On the joint-space segment q(s) = q_a + s Δq, s in [0, 1], each capsule moves by at most
//! `s b_a` from its place at q_a and `(1 - s) b_b` from its place at q_b
//! ([`ArmModel::swept_bound_m`] at either end). A distance that changes by at most that motion
//! (1-Lipschitz in it) and is `c_a`, `c_b` at the ends is at least
//! `max(c_a - s b_a, c_b - (1 - s) b_b)` at s ([`lower_bound`]). Where the least of these bounds is
//! below the floor the segment is halved (the midpoint's own distances are checked: below the
//! floor is a failure there) until every piece is certified or [`MAX_BISECTION_DEPTH`] is
//! reached, reported as an unresolved failure: a motion is never called clear without a proof.
//!
//! No heap allocation: the recursion is on the stack, at most [`MAX_BISECTION_DEPTH`] deep.

use super::model::{ArmModel, ArmState, MAX_CAPSULES};
use crate::kinematics::JointVector;

/// Deepest bisection of a segment: 2^-24 of it. A segment whose distance is still within the
/// bound of the floor there is reported as unresolved.
pub const MAX_BISECTION_DEPTH: usize = 24;

/// min over s in [0, 1] of max(c_a - s b_a, c_b - (1 - s) b_b): the least distance a motion can
/// have between two nodes of distance `c_a`, `c_b` whose motion bounds from each are `b_a`, `b_b`.
#[inline]
pub fn lower_bound(c_a: f64, c_b: f64, b_a: f64, b_b: f64) -> f64 {
    let total = b_a + b_b;
    if total <= 0.0 {
        return c_a.max(c_b);
    }
    let s = ((c_a - c_b + b_b) / total).clamp(0.0, 1.0);
    (c_a - s * b_a).max(c_b - (1.0 - s) * b_b)
}

/// Per-capsule motion bounds (m) from one end of a segment ([`ArmModel::swept_bound_m`]).
pub type MotionBounds = [f64; MAX_CAPSULES];

/// The distances a bisection certifies: what one configuration gives (a node), the least
/// bound between two nodes, and the failure reported where a node is below the floor.
pub trait Distances {
    /// One configuration with its distances.
    type Node;
    /// Why a motion is not certified.
    type Failure;

    /// The node at `q_rad`.
    fn node(&self, model: &ArmModel, q_rad: &JointVector) -> Self::Node;
    /// The node's arm state (its configuration and capsules).
    fn state(node: &Self::Node) -> &ArmState;
    /// The node's smallest distance (m).
    fn worst_m(node: &Self::Node) -> f64;
    /// The least distance (m) the motion from `a` to `b` can have, given each capsule's motion
    /// bounds from either end ([`lower_bound`] of each distance).
    fn lower_bound_m(&self, a: &Self::Node, b: &Self::Node, bound_a: &MotionBounds, bound_b: &MotionBounds) -> f64;
    /// The failure at `node`, `s` along the motion, for the floor `floor_m`; `unresolved`: the
    /// node itself is above the floor but the bound could not certify the piece.
    fn failure(&self, node: &Self::Node, s: f64, floor_m: f64, unresolved: bool) -> Self::Failure;
}

/// Certifies the joint motion `q_a -> q_b` (linear in the joints) against `floor_m` (module
/// doc): `Ok` a certified lower bound (m, >= the floor) of the smallest distance over the motion,
/// `Err` the first place found below the floor (or where the bound could not decide).
pub fn certify<D: Distances>(
    distances: &D,
    model: &ArmModel,
    q_a: &JointVector,
    q_b: &JointVector,
    floor_m: f64,
) -> Result<f64, D::Failure> {
    let a = distances.node(model, q_a);
    check(distances, &a, 0.0, floor_m)?;
    let b = distances.node(model, q_b);
    check(distances, &b, 1.0, floor_m)?;
    bisect(distances, model, &a, &b, (0.0, 1.0), floor_m, 0)
}

/// A node below the floor is a failure at `s`.
fn check<D: Distances>(distances: &D, node: &D::Node, s: f64, floor_m: f64) -> Result<(), D::Failure> {
    if D::worst_m(node) < floor_m {
        return Err(distances.failure(node, s, floor_m, false));
    }
    Ok(())
}

fn bisect<D: Distances>(
    distances: &D,
    model: &ArmModel,
    a: &D::Node,
    b: &D::Node,
    (s_a, s_b): (f64, f64),
    floor_m: f64,
    depth: usize,
) -> Result<f64, D::Failure> {
    let (state_a, state_b) = (D::state(a), D::state(b));
    let dq = state_b.q_rad - state_a.q_rad;
    let bound_a = model.swept_bound_m(state_a, &dq);
    let bound_b = model.swept_bound_m(state_b, &dq);
    let lb = distances.lower_bound_m(a, b, &bound_a, &bound_b);
    if lb >= floor_m {
        return Ok(lb);
    }
    let s_m = 0.5 * (s_a + s_b);
    let m = distances.node(model, &(state_a.q_rad + 0.5 * dq));
    check(distances, &m, s_m, floor_m)?;
    if depth >= MAX_BISECTION_DEPTH {
        return Err(distances.failure(&m, s_m, floor_m, true));
    }
    let left = bisect(distances, model, a, &m, (s_a, s_m), floor_m, depth + 1)?;
    let right = bisect(distances, model, &m, b, (s_m, s_b), floor_m, depth + 1)?;
    Ok(left.min(right))
}

#[cfg(test)]
mod tests {
    use super::lower_bound;

    #[test]
    fn the_bound_is_the_meeting_point_of_the_two_cones_and_never_above_either_end() {
        // c_a = 1, c_b = 1, both move 1: the cones meet at s = 0.5 with 0.5.
        assert!((lower_bound(1.0, 1.0, 1.0, 1.0) - 0.5).abs() < 1e-12);
        // No motion: the larger end (both ends are the same configuration's distance).
        assert_eq!(lower_bound(0.3, 0.2, 0.0, 0.0), 0.3);
        // c_a = 0.1, c_b = 0.5, both move 0.5: the cones meet at s = 0.1, 0.05, below both ends.
        assert!((lower_bound(0.1, 0.5, 0.5, 0.5) - 0.05).abs() < 1e-12);
    }
}
