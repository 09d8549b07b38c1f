//! The APF iteration (eq. 12) with the traditional or the modified fields, the adaptive step
//! (eq. 13), goal and collision checks, and local-minimum detection and escape.
//!
//! # Step rules
//! - Traditional: `p_t = p_{t-1} + λ F_all` with the constant λ of the scene (eq. 12), the
//!   fields of eqs. (3) and (8) (first lines). Nothing else: this is the paper's baseline.
//! - Modified: the fields of eqs. (3), (8) (second lines), total force (11), and
//!   `λ = β1 + β2 d(p, goal) + β3 d(p, nearest obstacle)` (eq. 13, distances of eq. 9). Two
//!   guards the paper leaves implicit: a step never goes past the goal (λ is capped at
//!   `d(p, goal) / |F_all|`, so the last step lands on it), and a step that would take the
//!   end-effector's distance (eq. 9) to an obstacle below the safety shell `d1` loses its
//!   inward component (it slides along the shell). Within [`GOAL_CAPTURE_D0`] d0 of the goal,
//!   with a free straight line to it, the repulsion is left out (goal capture).
//!
//! # Local minima
//! A **stall** is declared when the best goal distance so far has not improved by
//! [`STALL_PROGRESS`] (relative) within the last [`STALL_WINDOW`] iterations: the point is
//! trapped where attraction and repulsion cancel (an obstacle on the line to the goal) or it
//! is chattering around such a point. The traditional planner stops there with
//! [`Outcome::LocalMinimum`]. The modified planner drops the stalled iterations from the path
//! (it rewinds to the point of last progress) and **escapes** from there by following the surface of the
//! blocking obstacle (the nearest one): the step is `λ |F_att| t` with `t` the tangent of the
//! obstacle's sphere nearest to the goal direction (for a head-on stall, the tangent with the
//! most room from the other obstacles), carried along the sphere from step to step (a great
//! circle); where another sphere becomes the nearest (a cluster), the tangent is carried onto
//! it. The escape ends as soon as the straight line from p to the goal clears every sphere
//! by `d0`, or p is [`ESCAPE_PROGRESS`] times closer to the goal than at the stall (as in
//! Bug2's leave condition); the normal field then takes over. At most [`MAX_ESCAPES`] escapes
//! of at most [`MAX_ESCAPE_STEPS`] steps each; beyond that the outcome is a local minimum.
//!
//! With [`PlanOptions::arm_aware`] the arm's links are repelled too ([`super::arm_clearance::ArmField`]:
//! IK at every iteration). A stall where the arm's push outweighs the end-effector's is an
//! arm stall: the escape then slides along the arm's constraint (the attraction's part off the
//! arm's push, straight up when they are opposed, turned off the push at every step) until the
//! goal is [`ESCAPE_PROGRESS`] times closer than at the stall. Arm-aware planning also stops
//! with [`Outcome::ArmCollision`] or [`Outcome::Unreachable`] (no IK solution).
//!
//! # Collisions
//! Every step's segment is checked against every sphere: the minimum over the segment of
//! eq. (9) (surface distance minus r_thick) is the clearance. A negative clearance stops the
//! plan with [`Outcome::Collision`]; the colliding step is not added.

use std::ops::ControlFlow;

use nalgebra::Vector3;

use super::arm_clearance::ArmField;
use super::field;
use crate::arm::scene::Scene;
use crate::arm::sphere::segment_clearance;

mod escape;
mod trace;

use escape::{carried_tangent, Escape};
pub use trace::{StepKind, Trace};

/// Which fields and step rule to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Khatib's fields with a constant λ: eqs. (1), (3), (6), (8), (12).
    Traditional,
    /// The paper's exponential/Gaussian fields with the adaptive λ: eqs. (2), (3), (7)-(11), (13).
    Modified,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Traditional => "traditional",
            Method::Modified => "modified",
        }
    }
}

/// Iterations without relative progress of [`STALL_PROGRESS`] that make a stall.
pub const STALL_WINDOW: usize = 30;
/// Relative improvement of the best goal distance required within [`STALL_WINDOW`].
pub const STALL_PROGRESS: f64 = 0.005;
/// Goal capture radius in units of d0 (modified planner): closer to the goal than this, with a
/// straight line to the goal that keeps `d1` from every sphere, the step follows the attraction
/// alone. Without it, spheres near the goal can move the equilibrium off the goal (the
/// "goal non-reachable with obstacles nearby" problem of APF) and the point circles there.
pub const GOAL_CAPTURE_D0: f64 = 2.0;
/// An escape also ends once d(p, goal) is below this fraction of its value at the stall.
pub const ESCAPE_PROGRESS: f64 = 0.8;
/// Escapes allowed per plan.
pub const MAX_ESCAPES: usize = 8;
/// Steps allowed per escape.
pub const MAX_ESCAPE_STEPS: usize = 600;

/// How a plan ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    /// The end-effector is within the goal tolerance.
    Reached,
    /// Stalled at `position_m` (traditional), or could not escape (modified).
    LocalMinimum { iteration: usize, position_m: Vector3<f64> },
    /// The step leaving point `iteration` would enter obstacle `obstacle` (clearance < 0).
    Collision { iteration: usize, obstacle: usize, clearance_m: f64 },
    /// `max_iterations` steps without reaching the goal.
    IterationLimit,
    /// Arm-aware planning only: an arm link enters obstacle `obstacle` at point `iteration`.
    ArmCollision { iteration: usize, link: usize, obstacle: usize, clearance_m: f64 },
    /// Arm-aware planning only: no IK solution for point `iteration` (outside the workspace
    /// for the tool orientation, or beyond the joint limits).
    Unreachable { iteration: usize, position_m: Vector3<f64> },
}

impl Outcome {
    pub fn reached(&self) -> bool {
        matches!(self, Outcome::Reached)
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Outcome::Reached => write!(f, "goal reached"),
            Outcome::LocalMinimum { iteration, position_m: p } => {
                write!(f, "local minimum: stalled at iteration {iteration}, p = [{:.4}, {:.4}, {:.4}] m", p.x, p.y, p.z)
            }
            Outcome::Collision { iteration, obstacle, clearance_m } => write!(
                f,
                "collision: the step leaving point {iteration} enters obstacles[{obstacle}] (clearance {:.4} m)",
                clearance_m
            ),
            Outcome::IterationLimit => write!(f, "iteration limit reached before the goal"),
            Outcome::ArmCollision { iteration, link, obstacle, clearance_m } => write!(
                f,
                "arm collision: link `{}` enters obstacles[{obstacle}] at point {iteration} (clearance {:.4} m)",
                super::arm_clearance::LINK_NAMES[*link],
                clearance_m
            ),
            Outcome::Unreachable { iteration, position_m: p } => write!(
                f,
                "unreachable: no IK solution at point {iteration}, p = [{:.4}, {:.4}, {:.4}] m",
                p.x, p.y, p.z
            ),
        }
    }
}

/// Result of one plan; the point-by-point data stays in the [`Trace`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanSummary {
    pub method: Method,
    pub outcome: Outcome,
    pub iterations: usize,
    pub path_length_m: f64,
    pub total_time_s: f64,
    /// Number of local-minimum escapes performed (modified only).
    pub escapes: usize,
}

/// Per-plan knobs that are not scene parameters (default: the paper's planners, nothing added).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlanOptions {
    /// Overrides the traditional λ (`--lambda`); ignored by the modified planner.
    pub lambda_s: Option<f64>,
    /// Overrides the modified β1..β3.
    pub beta: Option<[f64; 3]>,
    /// Escape local minima (default: on for modified, and never for traditional, which is the
    /// paper's baseline; set `Some(true)` to give the traditional planner the same escape).
    pub escape: Option<bool>,
    /// Modified planner only: also repel the arm's links from the spheres (IK at every
    /// iteration, [`super::arm_clearance::ArmField`]); ~20x slower. Default off (the paper's planner).
    pub arm_aware: bool,
}

/// Plans with default options into a fresh trace.
pub fn plan(scene: &Scene, method: Method) -> (PlanSummary, Trace) {
    let mut trace = Trace::default();
    let summary = plan_into(scene, method, &PlanOptions::default(), &mut trace);
    (summary, trace)
}

/// The fields at one point (the arm's repulsion, when planned arm-aware, is part of `f_rep`).
struct Fields {
    f_att: Vector3<f64>,
    f_rep: Vector3<f64>,
    d_goal: f64,
    /// Nearest obstacle and its eq. (9) distance (`usize::MAX`, +∞ without obstacles).
    nearest: usize,
    d_nearest: f64,
}

/// The fields at the current point with the arm's share of the repulsion apart.
struct Forces {
    f: Fields,
    /// F_all = F_att + F_rep (eq. 11).
    f_all: Vector3<f64>,
    /// The arm links' repulsion (zero unless arm-aware).
    f_arm: Vector3<f64>,
    /// The arm links' smallest clearance (+∞ unless arm-aware).
    arm_clearance: f64,
}

/// One plan's constants: the scene, the method and the knobs of [`PlanOptions`] resolved.
struct Planner<'a> {
    scene: &'a Scene,
    method: Method,
    r_thick: f64,
    d0: f64,
    lambda_const: f64,
    beta: [f64; 3],
    escape_enabled: bool,
}

/// What carries from one iteration to the next.
struct Progress {
    /// The current point.
    p: Vector3<f64>,
    escape: Option<Escape>,
    escapes: usize,
    /// Stall detection: best goal distance so far, and when it last improved by STALL_PROGRESS.
    best: f64,
    best_at: usize,
    /// A stall was rewound: the next iteration starts an escape.
    pending_escape: bool,
}

/// Runs one plan, filling `trace` (cleared first). Allocation-free once `trace` is warm.
pub fn plan_into(scene: &Scene, method: Method, options: &PlanOptions, trace: &mut Trace) -> PlanSummary {
    trace.clear(scene.obstacles.len());
    let planner = Planner::new(scene, method, options);
    let mut arm_field = if options.arm_aware && method == Method::Modified {
        match super::arm_clearance::ArmField::new(scene) {
            Ok(a) => Some(a),
            Err(_) => {
                trace.positions_m.push(scene.start_m);
                let outcome = Outcome::Unreachable { iteration: 0, position_m: scene.start_m };
                return summary(method, outcome, trace, 0);
            }
        }
    } else {
        None
    };
    let mut progress =
        Progress { p: scene.start_m, escape: None, escapes: 0, best: f64::INFINITY, best_at: 0, pending_escape: false };
    let mut outcome = Outcome::IterationLimit;
    // Work bound: the iterations kept plus those dropped when rewinding stalls.
    let max_work = scene.max_iterations + MAX_ESCAPES * (STALL_WINDOW + 1) + 1;
    for _ in 0..max_work {
        if let ControlFlow::Break(end) = planner.iterate(&mut progress, arm_field.as_mut(), trace) {
            outcome = end;
            break;
        }
    }
    summary(method, outcome, trace, progress.escapes)
}

impl<'a> Planner<'a> {
    /// The method's r_thick and d0, and λ, β and the escape from the options or the scene.
    fn new(scene: &'a Scene, method: Method, options: &PlanOptions) -> Self {
        let (r_thick, d0) = match method {
            Method::Traditional => (scene.traditional.r_thick, scene.traditional.d0),
            Method::Modified => (scene.modified.r_thick, scene.modified.d0),
        };
        Planner {
            scene,
            method,
            r_thick,
            d0,
            lambda_const: options.lambda_s.unwrap_or(scene.traditional.lambda),
            beta: options.beta.unwrap_or(scene.modified.beta),
            escape_enabled: options.escape.unwrap_or(method == Method::Modified),
        }
    }

    /// One iteration at the current point: its fields recorded, the goal and the iteration
    /// limit checked, an escape started or a stall detected, and the step taken. `Break` ends
    /// the plan with its outcome.
    fn iterate(&self, s: &mut Progress, arm: Option<&mut ArmField>, trace: &mut Trace) -> ControlFlow<Outcome> {
        let iteration = trace.iterations(); // index of the current point p
        let forces = self.forces_at(&s.p, iteration, arm, trace)?;
        record_point(trace, &s.p, &forces.f);
        if forces.f.d_goal <= self.scene.goal_tolerance_m {
            return ControlFlow::Break(Outcome::Reached);
        }
        if iteration >= self.scene.max_iterations {
            return ControlFlow::Break(Outcome::IterationLimit);
        }
        if s.pending_escape {
            s.pending_escape = false;
            s.escapes += 1;
            let incoming = if iteration > 0 { s.p - trace.positions_m[iteration - 1] } else { Vector3::zeros() };
            s.escape = Some(Escape::start(self.scene, &s.p, &forces.f, &forces.f_arm, self.r_thick, &incoming));
        } else if s.escape.is_none() && self.rewind_stall(s, &forces.f, iteration, trace)? {
            return ControlFlow::Continue(());
        }
        let (step, lambda, kind) = match self.method {
            Method::Traditional => self.traditional_step(s, &forces),
            Method::Modified => self.modified_step(s, &forces),
        };
        self.take_step(s, step, lambda, kind, iteration, trace)?;
        self.follow_escape(s, trace)
    }

    /// The fields at `p` (eqs. 3, 8 and 5, 9); records p's distance to every obstacle.
    fn fields(&self, p: &Vector3<f64>, trace: &mut Trace) -> Fields {
        let scene = self.scene;
        let mut f_rep = Vector3::zeros();
        let mut nearest = usize::MAX;
        let mut d_nearest = f64::INFINITY;
        for (j, sphere) in scene.obstacles.iter().enumerate() {
            let (d, gradient) = field::surface_distance(p, sphere, self.r_thick);
            trace.distances_m.push(d);
            f_rep += match self.method {
                Method::Traditional => field::traditional_repulsion(d, &gradient, scene.traditional.k_rep, self.d0),
                Method::Modified => field::modified_repulsion(d, &gradient, scene.modified.k_rep, self.d0),
            };
            if d < d_nearest {
                d_nearest = d;
                nearest = j;
            }
        }
        let goal = scene.goal_m;
        let f_att = match self.method {
            Method::Traditional => field::traditional_attraction(p, &goal, scene.traditional.k_att),
            Method::Modified => field::modified_attraction(p, &goal, scene.modified.k_att, scene.modified.alpha),
        };
        Fields { f_att, f_rep, d_goal: (p - goal).norm(), nearest, d_nearest }
    }

    /// The fields at point `iteration` with, arm-aware, the links' repulsion added; `Break`
    /// (the point's distances dropped) when the arm cannot reach p or one of its links collides.
    fn forces_at(
        &self,
        p: &Vector3<f64>,
        iteration: usize,
        arm: Option<&mut ArmField>,
        trace: &mut Trace,
    ) -> ControlFlow<Outcome, Forces> {
        let mut f = self.fields(p, trace);
        let mut arm_clearance = f64::INFINITY;
        let mut f_arm = Vector3::zeros();
        if let Some(arm) = arm {
            let end = if arm.follow(p).is_err() {
                Some(Outcome::Unreachable { iteration, position_m: *p })
            } else {
                let scene = self.scene;
                let (c, link, obstacle, force) =
                    arm.repulsion(&scene.obstacles, &scene.arm.link_radii, scene.modified.k_rep, self.d0);
                arm_clearance = c;
                f_arm = force;
                f.f_rep += force;
                (c < 0.0).then_some(Outcome::ArmCollision { iteration, link, obstacle, clearance_m: c })
            };
            if let Some(end) = end {
                trace.distances_m.truncate(iteration * self.scene.obstacles.len());
                return ControlFlow::Break(end);
            }
        }
        let f_all = f.f_att + f.f_rep; // eq. (11)
        ControlFlow::Continue(Forces { f, f_all, f_arm, arm_clearance })
    }

    /// Stall detection on the best goal distance: `Continue(true)` when the stalled iterations
    /// were dropped (the point only crept or chattered there) to escape from the point of last
    /// progress; `Break` with a local minimum when no escape is left.
    fn rewind_stall(
        &self,
        s: &mut Progress,
        f: &Fields,
        iteration: usize,
        trace: &mut Trace,
    ) -> ControlFlow<Outcome, bool> {
        if f.d_goal < s.best * (1.0 - STALL_PROGRESS) {
            s.best = f.d_goal;
            s.best_at = iteration;
        }
        if iteration - s.best_at < STALL_WINDOW {
            return ControlFlow::Continue(false);
        }
        if !self.escape_enabled || s.escapes >= MAX_ESCAPES || f.nearest == usize::MAX {
            return ControlFlow::Break(Outcome::LocalMinimum { iteration, position_m: s.p });
        }
        s.p = trace.positions_m[s.best_at];
        trace.truncate_to(s.best_at);
        s.pending_escape = true;
        ControlFlow::Continue(true)
    }

    /// The traditional step: `λ F_all` (eq. 12) with the constant λ, or `λ |F_att|` along the
    /// carried tangent while escaping.
    fn traditional_step(&self, s: &mut Progress, forces: &Forces) -> (Vector3<f64>, f64, StepKind) {
        let lambda = self.lambda_const;
        match &mut s.escape {
            None => (lambda * forces.f_all, lambda, StepKind::Field),
            Some(e) => {
                let dir = carried_tangent(self.scene, e, forces.f.nearest, &s.p);
                (lambda * forces.f.f_att.norm() * dir, lambda, StepKind::Escape)
            }
        }
    }

    /// The modified step: the adaptive λ (eq. 13) capped so as not to pass the goal, the force
    /// of the field, the goal capture or the escape, and the safety shell.
    fn modified_step(&self, s: &mut Progress, forces: &Forces) -> (Vector3<f64>, f64, StepKind) {
        let f = &forces.f;
        // Eq. (13): λ = β1 + β2 d(p, goal) + β3 d(p, nearest obstacle).
        let d_obs = if f.nearest == usize::MAX { 0.0 } else { f.d_nearest.max(0.0) };
        let d_obs = d_obs.min(forces.arm_clearance);
        let mut lambda = self.beta[0] + self.beta[1] * f.d_goal + self.beta[2] * d_obs;
        let capture = self.goal_capture(&s.p, f.d_goal);
        if capture {
            s.escape = None;
        }
        let force = self.modified_force(s, forces, capture);
        let magnitude = force.norm();
        // Never past the goal: the last step lands on it.
        if magnitude * lambda > f.d_goal {
            lambda = f.d_goal / magnitude;
        }
        let step = self.shell_limited(&s.p, lambda * force);
        let kind = match (&s.escape, capture) {
            (Some(_), _) => StepKind::Escape,
            (None, true) => StepKind::Capture,
            (None, false) => StepKind::Field,
        };
        (step, lambda, kind)
    }

    /// Goal capture: near the goal with a free straight line to it (attraction only).
    fn goal_capture(&self, p: &Vector3<f64>, d_goal: f64) -> bool {
        let scene = self.scene;
        d_goal < GOAL_CAPTURE_D0 * self.d0
            && scene
                .obstacles
                .iter()
                .all(|sphere| segment_clearance(p, &scene.goal_m, sphere, self.r_thick + scene.modified.d1) > 0.0)
    }

    /// The modified step's force: F_all, F_att under goal capture, or the escape's (along the
    /// arm's constraint, or the carried tangent).
    fn modified_force(&self, s: &mut Progress, forces: &Forces, capture: bool) -> Vector3<f64> {
        let f = &forces.f;
        match &mut s.escape {
            None if capture => f.f_att,
            None => forces.f_all,
            Some(Escape { arm: Some(dir), .. }) => {
                // Follow the arm's constraint: turn the direction off the arm's push.
                let f_arm = forces.f_arm;
                if f_arm.norm() > 1e-9 {
                    let push = f_arm.normalize();
                    let along = *dir - dir.dot(&push).min(0.0) * push;
                    if along.norm() > 1e-9 {
                        *dir = along.normalize();
                    }
                }
                f.f_att.norm() * *dir + f.f_rep
            }
            Some(e) => {
                let dir = carried_tangent(self.scene, e, f.nearest, &s.p);
                f.f_att.norm() * dir
            }
        }
    }

    /// Safety shell d1: removes the inward part of a step that would cross it.
    fn shell_limited(&self, p: &Vector3<f64>, mut step: Vector3<f64>) -> Vector3<f64> {
        for sphere in &self.scene.obstacles {
            let next = p + step;
            let (d_next, _) = field::surface_distance(&next, sphere, self.r_thick);
            if d_next < self.scene.modified.d1 {
                let (_, normal) = field::surface_distance(p, sphere, self.r_thick);
                let inward = step.dot(&normal);
                if inward < 0.0 {
                    step -= inward * normal;
                }
            }
        }
        step
    }

    /// Checks the step's segment against every sphere and takes it (records λ and its kind);
    /// `Break` with the collision, the step not added, when it enters one.
    fn take_step(
        &self,
        s: &mut Progress,
        step: Vector3<f64>,
        lambda: f64,
        kind: StepKind,
        iteration: usize,
        trace: &mut Trace,
    ) -> ControlFlow<Outcome> {
        let next = s.p + step;
        let mut collided = None;
        for (j, sphere) in self.scene.obstacles.iter().enumerate() {
            let c = segment_clearance(&s.p, &next, sphere, self.r_thick);
            trace.step_clearance_m.push(c);
            if c < 0.0 && collided.is_none() {
                collided = Some((j, c));
            }
        }
        if let Some((obstacle, clearance_m)) = collided {
            trace.step_clearance_m.truncate(iteration * self.scene.obstacles.len());
            return ControlFlow::Break(Outcome::Collision { iteration, obstacle, clearance_m });
        }
        trace.lambda_s.push(lambda);
        trace.step_kind.push(kind);
        s.p = next;
        ControlFlow::Continue(())
    }

    /// After an escape's step: ends the escape once the goal is in sight (not for the arm's
    /// escape) or [`ESCAPE_PROGRESS`] closer; `Break` with a local minimum (the final point
    /// recorded) after [`MAX_ESCAPE_STEPS`].
    fn follow_escape(&self, s: &mut Progress, trace: &mut Trace) -> ControlFlow<Outcome> {
        let Some(e) = &mut s.escape else {
            return ControlFlow::Continue(());
        };
        let (p, goal) = (s.p, self.scene.goal_m);
        e.steps += 1;
        let line_of_sight = self
            .scene
            .obstacles
            .iter()
            .all(|sphere| segment_clearance(&p, &goal, sphere, self.r_thick + self.d0) > 0.0);
        let progressed = (p - goal).norm() < ESCAPE_PROGRESS * e.hit_goal_distance_m;
        let done = match e.arm {
            Some(_) => progressed,
            None => line_of_sight || progressed,
        };
        if done {
            s.escape = None;
            s.best = (p - goal).norm();
            s.best_at = trace.iterations();
        } else if e.steps >= MAX_ESCAPE_STEPS {
            let outcome = Outcome::LocalMinimum { iteration: trace.iterations(), position_m: p };
            // Record the final point for the trace's consistency.
            let f = self.fields(&p, trace);
            record_point(trace, &p, &f);
            return ControlFlow::Break(outcome);
        }
        ControlFlow::Continue(())
    }
}

/// Records point p and its fields (F_all = F_att + F_rep, eq. 11).
fn record_point(trace: &mut Trace, p: &Vector3<f64>, f: &Fields) {
    trace.positions_m.push(*p);
    trace.f_att.push(f.f_att);
    trace.f_rep.push(f.f_rep);
    trace.f_total.push(f.f_att + f.f_rep);
    trace.goal_distance_m.push(f.d_goal);
}

fn summary(method: Method, outcome: Outcome, trace: &Trace, escapes: usize) -> PlanSummary {
    PlanSummary {
        method,
        outcome,
        iterations: trace.iterations(),
        path_length_m: trace.path_length_m(),
        total_time_s: trace.total_time_s(),
        escapes,
    }
}
