//! The modified APF in the joint space (paper §III with Khatib's points subject to potential).
//!
//! At configuration q, with tool point p and Jacobian J:
//! - attraction on the tool point, eq. (3) (modified, from eq. 2): `F_att = -k_att α e^{α d} ∇d`;
//! - repulsion, eq. (8) (modified, from eq. 7), on the point x of every capsule nearest to
//!   every sphere, with d the capsule's clearance above the margin (`arm.min_clearance_m` plus the tracking allowance; the
//!   margin shell plays the sphere's surface of eq. 9) and ∇d the unit normal from the sphere;
//! - joint torques `τ = J_pᵀ F_att + Σ J_xᵀ F_rep` (each force through its point's Jacobian);
//! - the equivalent wrench at the tool `W = J^{-T} τ` (damped), whose force part is `F_att`
//!   plus the links' repulsion seen at the tool; the tool moves by `λ W` (eq. 12) with the
//!   adaptive λ of eq. (13), `λ = β1 + β2 d(p, goal) + β3 d_min` (d_min: the smallest link
//!   clearance above the margin), never past the goal; the rotation part is kept only as a
//!   tilt (about axes across the tool, scaled by 1/ρ², ρ the wrist-to-tool length) when a
//!   tilt is allowed, and dropped otherwise; the joint step is `J^{-1}` of that (damped),
//!   at most `joint_step_max_rad`, projected onto the orientation constraint;
//! - goal capture as in [`crate::planner::apf`]: within [`GOAL_CAPTURE_D0`] d0 of the goal the
//!   repulsion is left out (the continuous check still guards every step).
//!
//! Every step is certified by the continuous check; a step that fails it is halved up to
//! [`STEP_HALVINGS`] times, then the field is blocked. A stall (the goal distance not improved
//! by [`STALL_PROGRESS`] in [`STALL_WINDOW`] steps) ends the field: the sampling planner takes over.

use nalgebra::{Vector3, Vector6};

use super::Problem;
use crate::arm::sphere::segment_nearest;
use crate::kinematics::damped_least_squares;
use crate::kinematics::{Jacobian, JointVector, Pose};
use crate::planner::apf::{GOAL_CAPTURE_D0, STALL_PROGRESS, STALL_WINDOW};
use crate::planner::field::{modified_attraction, modified_repulsion};

/// Spheres farther than this many d0 above the margin exert no repulsion (eq. 8 is < 1e-3 of its peak).
pub const REPULSION_RANGE_D0: f64 = 4.0;
/// Halvings of a step that fails the continuous check before the field is blocked.
pub const STEP_HALVINGS: usize = 4;
/// Damping of the Jacobian inversions.
const DAMPING: f64 = 1e-4;

/// How the field ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FieldOutcome {
    /// The field was not run (`use_field: false`).
    NotRun,
    /// The tool is within the scene's goal tolerance.
    Reached,
    /// No progress for [`STALL_WINDOW`] steps (a local minimum, or a joint limit).
    Stalled { iteration: usize },
    /// Every shortened step fails the continuous check.
    Blocked { iteration: usize },
    /// The scene's `max_iterations` steps without reaching the goal.
    IterationLimit,
}

impl std::fmt::Display for FieldOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FieldOutcome::NotRun => write!(f, "was not run"),
            FieldOutcome::Reached => write!(f, "reached the goal"),
            FieldOutcome::Stalled { iteration } => write!(f, "stalled at step {iteration}"),
            FieldOutcome::Blocked { iteration } => write!(f, "was blocked at step {iteration}"),
            FieldOutcome::IterationLimit => write!(f, "hit the iteration limit"),
        }
    }
}

/// Descends the field from `q_start`; `path` receives every configuration (start first),
/// each segment certified by the continuous check.
pub(crate) fn descend(problem: &Problem, q_start: &JointVector, path: &mut Vec<JointVector>) -> FieldOutcome {
    let scene = problem.scene;
    let chain = problem.chain();
    let goal = scene.goal_m;

    path.clear();
    path.push(*q_start);
    let mut q = *q_start;
    let mut best = f64::INFINITY;
    let mut best_at = 0usize;
    for iteration in 0..scene.max_iterations {
        let (pose, jacobian) = chain.forward_and_jacobian(&q);
        let p = pose.translation.vector;
        let d_goal = (p - goal).norm();
        if d_goal <= scene.goal_tolerance_m {
            return FieldOutcome::Reached;
        }
        if d_goal < best * (1.0 - STALL_PROGRESS) {
            best = d_goal;
            best_at = iteration;
        }
        if iteration - best_at >= STALL_WINDOW {
            return FieldOutcome::Stalled { iteration };
        }
        let (tau, d_min) = joint_torque(problem, &q, &jacobian, &p, d_goal);
        let Some(dq) = joint_step(problem, &pose, &jacobian, &tau, d_goal, d_min) else {
            return FieldOutcome::Stalled { iteration };
        };
        let Some(next) = accept_step(problem, &q, dq) else {
            return FieldOutcome::Blocked { iteration };
        };
        path.push(next);
        q = next;
    }
    FieldOutcome::IterationLimit
}

/// The field's joint torque at `q` (tool point at `p`, `d_goal` from the goal) and the arm's
/// smallest clearance above the margin: eq. (3) on the tool point through the tool's linear
/// Jacobian, eq. (8) on every capsule's point nearest to every sphere and shape through its
/// Jacobian, pushing along the shape's distance gradient (left out under goal capture).
fn joint_torque(
    problem: &Problem,
    q: &JointVector,
    jacobian: &Jacobian,
    p: &Vector3<f64>,
    d_goal: f64,
) -> (JointVector, f64) {
    let scene = problem.scene;
    let m = &scene.modified;
    let model = problem.model();
    let margin = problem.margin_m();
    let radii = model.radii_m();
    let f_att = modified_attraction(p, &scene.goal_m, m.k_att, m.alpha);
    let mut tau: JointVector = jacobian.fixed_view::<3, 6>(0, 0).transpose() * f_att;
    let capture = d_goal < GOAL_CAPTURE_D0 * m.d0;
    let state = model.state(q);
    let mut d_min = f64::INFINITY;
    for (link, radius) in radii.iter().enumerate() {
        let (a, b) = state.capsule(link);
        for sphere in &scene.obstacles {
            let near = segment_nearest(&a, &b, sphere, *radius);
            let d = near.clearance_m - margin;
            d_min = d_min.min(d);
            if capture || d > REPULSION_RANGE_D0 * m.d0 || near.away == Vector3::zeros() {
                continue;
            }
            let force = modified_repulsion(d.max(1e-9), &near.away, m.k_rep, m.d0);
            tau += model.capsule_point_torque(&state, link, near.t, &force);
        }
        for shape in &scene.shapes {
            // Exact only where it lowers d_min or repels: a shape beyond both costs a few steps.
            let range = REPULSION_RANGE_D0 * m.d0;
            let above = d_min.max(range) + margin;
            let d = shape.capsule_clearance_below(&a, &b, *radius, above) - margin;
            if d + margin >= above {
                continue;
            }
            d_min = d_min.min(d);
            if capture || d > range {
                continue;
            }
            let (t, _, away) = shape.nearest_on_capsule(&a, &b, *radius);
            if away == Vector3::zeros() {
                continue;
            }
            let force = modified_repulsion(d.max(1e-9), &away, m.k_rep, m.d0);
            tau += model.capsule_point_torque(&state, link, t, &force);
        }
    }
    (tau, d_min)
}

/// The joint step for the torque `tau`: the equivalent wrench at the tool (W = J^{-T} τ), the
/// tool's step by eq. (13) with the arm's smallest clearance `d_min` (a turn only where the
/// tool may tilt, never past the goal), back to the joints, at most `joint_step_max_rad`.
/// None where a damped solve fails (a stall).
fn joint_step(
    problem: &Problem,
    pose: &Pose,
    jacobian: &Jacobian,
    tau: &JointVector,
    d_goal: f64,
    d_min: f64,
) -> Option<JointVector> {
    let m = &problem.scene.modified;
    let wrench = damped_least_squares(&jacobian.transpose(), DAMPING, tau).ok()?;
    let force = Vector3::new(wrench[0], wrench[1], wrench[2]);
    let moment = Vector3::new(wrench[3], wrench[4], wrench[5]);
    // Eq. (13) with the arm's smallest clearance above the margin.
    let lambda = m.beta[0] + m.beta[1] * d_goal + m.beta[2] * d_min.max(0.0);
    let mut dp = lambda * force;
    let mut dtheta = if problem.constraint.tilt_max_rad > 0.0 {
        let rho = problem.model().tool_length_m().max(1e-3);
        let axis = pose.rotation * Vector3::z();
        lambda * (moment - moment.dot(&axis) * axis) / (rho * rho)
    } else {
        Vector3::zeros()
    };
    if dp.norm() > d_goal {
        let s = d_goal / dp.norm();
        dp *= s;
        dtheta *= s;
    }
    let twist = Vector6::new(dp.x, dp.y, dp.z, dtheta.x, dtheta.y, dtheta.z);
    let mut dq = damped_least_squares(jacobian, DAMPING, &twist).ok()?;
    let joint_step = problem.options.joint_step_max_rad;
    let largest = dq.amax();
    if largest > joint_step {
        dq *= joint_step / largest;
    }
    Some(dq)
}

/// The step from `q` by `dq`, projected onto the orientation constraint and certified by the
/// continuous check, halved up to [`STEP_HALVINGS`] times; None when every try fails.
fn accept_step(problem: &Problem, q: &JointVector, mut dq: JointVector) -> Option<JointVector> {
    let chain = problem.chain();
    for _ in 0..=STEP_HALVINGS {
        if let Some(next) = problem.constraint.project(chain, problem.validity.rules(), &(q + dq)) {
            if problem.check(q, &next).is_ok() {
                return Some(next);
            }
        }
        dq *= 0.5;
    }
    None
}
