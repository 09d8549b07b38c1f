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
//! With [`PlanOptions::arm_aware`] the arm's links are repelled too ([`super::arm::ArmField`]:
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

use nalgebra::Vector3;

use super::field;
use crate::arm::scene::Scene;
use crate::arm::sphere::segment_clearance;
use crate::datafile::PathPoint;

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
                super::arm::LINK_NAMES[*link],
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

/// Everything the planner computed, point by point (the data behind the paper's Figs. 10-12).
///
/// Point `i` is `positions[i]`; `positions[0]` is the start. Per point: the forces acting
/// there and its distances (eq. 9) to every obstacle. Per step `i` (from point `i` to `i+1`):
/// its λ, its clearance to every obstacle (minimum of eq. 9 over the segment) and whether it
/// which rule drove it ([`StepKind`]). The buffers are reused by [`plan_into`] (no allocation once warm).
#[derive(Clone, Debug, Default)]
pub struct Trace {
    pub n_obstacles: usize,
    pub positions_m: Vec<Vector3<f64>>,
    /// F_att at each point (eq. 3).
    pub f_att: Vec<Vector3<f64>>,
    /// Σ F_rep at each point (eq. 8).
    pub f_rep: Vec<Vector3<f64>>,
    /// F_all = F_att + F_rep at each point (eq. 11).
    pub f_total: Vec<Vector3<f64>>,
    /// d(p, goal) at each point (eq. 5).
    pub goal_distance_m: Vec<f64>,
    /// Eq. (9) distance of point i to obstacle j at `[i * n_obstacles + j]`.
    pub distances_m: Vec<f64>,
    /// λ of step i (s): the Δt of point i in the data file.
    pub lambda_s: Vec<f64>,
    /// Minimum eq. (9) distance over the segment of step i to obstacle j, `[i * n_obstacles + j]`.
    pub step_clearance_m: Vec<f64>,
    /// What drove step i.
    pub step_kind: Vec<StepKind>,
}

/// What drove a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepKind {
    /// The field: `λ F_all` (eq. 12), shell-limited for the modified planner.
    Field,
    /// Goal capture (modified): `λ F_att` on a free straight line near the goal.
    Capture,
    /// Local-minimum escape along an obstacle's surface.
    Escape,
}

impl Trace {
    fn clear(&mut self, n_obstacles: usize) {
        self.n_obstacles = n_obstacles;
        self.positions_m.clear();
        self.f_att.clear();
        self.f_rep.clear();
        self.f_total.clear();
        self.goal_distance_m.clear();
        self.distances_m.clear();
        self.lambda_s.clear();
        self.step_clearance_m.clear();
        self.step_kind.clear();
    }

    /// Keeps points 0..k and steps 0..k (step k-1 led to point k, which is dropped).
    fn truncate_to(&mut self, k: usize) {
        let n = self.n_obstacles;
        self.positions_m.truncate(k);
        self.f_att.truncate(k);
        self.f_rep.truncate(k);
        self.f_total.truncate(k);
        self.goal_distance_m.truncate(k);
        self.distances_m.truncate(k * n);
        self.lambda_s.truncate(k);
        self.step_clearance_m.truncate(k * n);
        self.step_kind.truncate(k);
    }

    /// Number of steps (iterations) taken.
    pub fn iterations(&self) -> usize {
        self.lambda_s.len()
    }

    /// Distances (eq. 9) of point i to every obstacle.
    pub fn distances_at(&self, i: usize) -> &[f64] {
        &self.distances_m[i * self.n_obstacles..(i + 1) * self.n_obstacles]
    }

    /// Eq. (9) distance to obstacle j at every point.
    pub fn distance_series(&self, j: usize) -> impl Iterator<Item = f64> + '_ {
        self.distances_m.iter().skip(j).step_by(self.n_obstacles.max(1)).copied()
    }

    /// Path length Σ |p_{i+1} - p_i| (m).
    pub fn path_length_m(&self) -> f64 {
        self.positions_m.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }

    /// Total planned time Σ λ (s): the paper's Table II "Time".
    pub fn total_time_s(&self) -> f64 {
        self.lambda_s.iter().sum()
    }

    /// Minimum clearance (eq. 9 over every step's segment) to obstacle j (m); +∞ with no step.
    pub fn min_clearance_m(&self, j: usize) -> f64 {
        self.step_clearance_m.iter().skip(j).step_by(self.n_obstacles.max(1)).copied().fold(f64::INFINITY, f64::min)
    }

    /// Minimum clearance over all obstacles (m).
    pub fn min_clearance_all_m(&self) -> f64 {
        (0..self.n_obstacles).map(|j| self.min_clearance_m(j)).fold(f64::INFINITY, f64::min)
    }

    /// The path as data-file points: point i with Δt = λ of the step leaving it; the last
    /// point (no step leaves it) repeats the last step's λ. Empty when no step was taken.
    pub fn path_points(&self) -> Vec<PathPoint> {
        let n = self.iterations();
        if n == 0 {
            return Vec::new();
        }
        (0..=n)
            .map(|i| PathPoint { position_m: self.positions_m[i], rpy_rad: None, dt_s: self.lambda_s[i.min(n - 1)] })
            .collect()
    }

    /// Number of escape steps.
    pub fn escape_steps(&self) -> usize {
        self.step_kind.iter().filter(|k| **k == StepKind::Escape).count()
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
    /// iteration, [`super::arm::ArmField`]); ~20x slower. Default off (the paper's planner).
    pub arm_aware: bool,
}

/// Plans with default options into a fresh trace.
pub fn plan(scene: &Scene, method: Method) -> (PlanSummary, Trace) {
    let mut trace = Trace::default();
    let summary = plan_into(scene, method, &PlanOptions::default(), &mut trace);
    (summary, trace)
}

struct Fields {
    f_att: Vector3<f64>,
    f_rep: Vector3<f64>,
    d_goal: f64,
    /// Nearest obstacle and its eq. (9) distance (`usize::MAX`, +∞ without obstacles).
    nearest: usize,
    d_nearest: f64,
}

struct Escape {
    /// The obstacle being followed (the nearest one, updated every step).
    obstacle: usize,
    tangent: Vector3<f64>,
    steps: usize,
    /// d(p, goal) where the stall was detected.
    hit_goal_distance_m: f64,
    /// Arm-aware stalls (the arm, not the end-effector, is blocked): the escape direction. It
    /// starts as the attraction's part off the arm's push (straight up when they
    /// are opposed) and is turned off the push at every step (it follows the arm's constraint).
    arm: Option<Vector3<f64>>,
}

/// Runs one plan, filling `trace` (cleared first). Allocation-free once `trace` is warm.
pub fn plan_into(scene: &Scene, method: Method, options: &PlanOptions, trace: &mut Trace) -> PlanSummary {
    let n = scene.obstacles.len();
    trace.clear(n);
    let (r_thick, d0) = match method {
        Method::Traditional => (scene.traditional.r_thick, scene.traditional.d0),
        Method::Modified => (scene.modified.r_thick, scene.modified.d0),
    };
    let lambda_const = options.lambda_s.unwrap_or(scene.traditional.lambda);
    let beta = options.beta.unwrap_or(scene.modified.beta);
    let escape_enabled = options.escape.unwrap_or(method == Method::Modified);
    let mut arm_field = if options.arm_aware && method == Method::Modified {
        match super::arm::ArmField::new(scene) {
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
    let goal = scene.goal_m;
    let tol = scene.goal_tolerance_m;

    let mut p = scene.start_m;
    let mut escape: Option<Escape> = None;
    let mut escapes = 0usize;
    // Stall detection: best goal distance so far, and when it last improved by STALL_PROGRESS.
    let mut best = f64::INFINITY;
    let mut best_at = 0usize;
    let mut outcome = Outcome::IterationLimit;

    let fields = |p: &Vector3<f64>, trace: &mut Trace| -> Fields {
        let mut f_rep = Vector3::zeros();
        let mut nearest = usize::MAX;
        let mut d_nearest = f64::INFINITY;
        for (j, sphere) in scene.obstacles.iter().enumerate() {
            let (d, gradient) = field::surface_distance(p, sphere, r_thick);
            trace.distances_m.push(d);
            f_rep += match method {
                Method::Traditional => field::traditional_repulsion(d, &gradient, scene.traditional.k_rep, d0),
                Method::Modified => field::modified_repulsion(d, &gradient, scene.modified.k_rep, d0),
            };
            if d < d_nearest {
                d_nearest = d;
                nearest = j;
            }
        }
        let f_att = match method {
            Method::Traditional => field::traditional_attraction(p, &goal, scene.traditional.k_att),
            Method::Modified => field::modified_attraction(p, &goal, scene.modified.k_att, scene.modified.alpha),
        };
        Fields { f_att, f_rep, d_goal: (p - goal).norm(), nearest, d_nearest }
    };

    // Work bound: the iterations kept plus those dropped when rewinding stalls.
    let max_work = scene.max_iterations + MAX_ESCAPES * (STALL_WINDOW + 1) + 1;
    let mut pending_escape = false;
    for _ in 0..max_work {
        let iteration = trace.iterations(); // index of the current point p
        let mut f = fields(&p, trace);
        // Arm-aware: the links' repulsion joins the end-effector's.
        let mut arm_clearance = f64::INFINITY;
        let mut f_arm = Vector3::zeros();
        if let Some(arm) = &mut arm_field {
            if arm.follow(&p).is_err() {
                outcome = Outcome::Unreachable { iteration, position_m: p };
                trace.distances_m.truncate(iteration * n);
                break;
            }
            let (c, link, obstacle, force) =
                arm.repulsion(&scene.obstacles, &scene.arm.link_radii, scene.modified.k_rep, d0);
            if c < 0.0 {
                outcome = Outcome::ArmCollision { iteration, link, obstacle, clearance_m: c };
                trace.distances_m.truncate(iteration * n);
                break;
            }
            arm_clearance = c;
            f_arm = force;
            f.f_rep += force;
        }
        let f_all = f.f_att + f.f_rep; // eq. (11)
        trace.positions_m.push(p);
        trace.f_att.push(f.f_att);
        trace.f_rep.push(f.f_rep);
        trace.f_total.push(f_all);
        trace.goal_distance_m.push(f.d_goal);
        if f.d_goal <= tol {
            outcome = Outcome::Reached;
            break;
        }
        if iteration >= scene.max_iterations {
            break;
        }

        if pending_escape {
            pending_escape = false;
            escapes += 1;
            let sphere = &scene.obstacles[f.nearest];
            let normal = (p - sphere.center_m).normalize();
            let incoming = if iteration > 0 { p - trace.positions_m[iteration - 1] } else { Vector3::zeros() };
            // The arm is what is blocked when its repulsion dominates the end-effector's: slide
            // along the arm's constraint (the attraction without its part against the arm's
            // push), or straight up when they are opposed.
            let ee_rep = f.f_rep - f_arm;
            let arm = (f_arm.norm() > ee_rep.norm()).then(|| {
                let push = f_arm.normalize();
                let slide = f.f_att - f.f_att.dot(&push) * push;
                if slide.norm() > 0.2 * f.f_att.norm() {
                    slide.normalize()
                } else {
                    Vector3::z()
                }
            });
            escape = Some(Escape {
                obstacle: f.nearest,
                tangent: escape_tangent(scene, &p, &normal, f.nearest, r_thick, &incoming),
                steps: 0,
                hit_goal_distance_m: f.d_goal,
                arm,
            });
        } else if escape.is_none() {
            // Stall detection on the best goal distance.
            if f.d_goal < best * (1.0 - STALL_PROGRESS) {
                best = f.d_goal;
                best_at = iteration;
            }
            if iteration - best_at >= STALL_WINDOW {
                if !escape_enabled || escapes >= MAX_ESCAPES || f.nearest == usize::MAX {
                    outcome = Outcome::LocalMinimum { iteration, position_m: p };
                    break;
                }
                // Drop the stalled iterations (the point only crept or chattered there) and
                // start the escape from the point of last progress.
                p = trace.positions_m[best_at];
                trace.truncate_to(best_at);
                pending_escape = true;
                continue;
            }
        }

        let (step, lambda, kind) = match method {
            Method::Traditional => match &mut escape {
                None => (lambda_const * f_all, lambda_const, StepKind::Field),
                Some(e) => {
                    let dir = carried_tangent(scene, e, f.nearest, &p);
                    (lambda_const * f.f_att.norm() * dir, lambda_const, StepKind::Escape)
                }
            },
            Method::Modified => {
                // Eq. (13): λ = β1 + β2 d(p, goal) + β3 d(p, nearest obstacle).
                let d_obs = if f.nearest == usize::MAX { 0.0 } else { f.d_nearest.max(0.0) };
                let d_obs = d_obs.min(arm_clearance);
                let mut lambda = beta[0] + beta[1] * f.d_goal + beta[2] * d_obs;
                // Goal capture: near the goal with a free straight line to it, attraction only.
                let capture = f.d_goal < GOAL_CAPTURE_D0 * d0
                    && scene
                        .obstacles
                        .iter()
                        .all(|sphere| segment_clearance(&p, &goal, sphere, r_thick + scene.modified.d1) > 0.0);
                if capture {
                    escape = None;
                }
                let force = match &mut escape {
                    None if capture => f.f_att,
                    None => f_all,
                    Some(Escape { arm: Some(dir), .. }) => {
                        // Follow the arm's constraint: turn the direction off the arm's push.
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
                        let dir = carried_tangent(scene, e, f.nearest, &p);
                        f.f_att.norm() * dir
                    }
                };
                let magnitude = force.norm();
                // Never past the goal: the last step lands on it.
                if magnitude * lambda > f.d_goal {
                    lambda = f.d_goal / magnitude;
                }
                let mut step = lambda * force;
                // Safety shell d1: remove the inward part of a step that would cross it.
                for sphere in &scene.obstacles {
                    let next = p + step;
                    let (d_next, _) = field::surface_distance(&next, sphere, r_thick);
                    if d_next < scene.modified.d1 {
                        let (_, normal) = field::surface_distance(&p, sphere, r_thick);
                        let inward = step.dot(&normal);
                        if inward < 0.0 {
                            step -= inward * normal;
                        }
                    }
                }
                let kind = match (&escape, capture) {
                    (Some(_), _) => StepKind::Escape,
                    (None, true) => StepKind::Capture,
                    (None, false) => StepKind::Field,
                };
                (step, lambda, kind)
            }
        };

        // Collision check of the step's segment against every sphere.
        let next = p + step;
        let mut collided = None;
        for (j, sphere) in scene.obstacles.iter().enumerate() {
            let c = segment_clearance(&p, &next, sphere, r_thick);
            trace.step_clearance_m.push(c);
            if c < 0.0 && collided.is_none() {
                collided = Some((j, c));
            }
        }
        if let Some((obstacle, clearance_m)) = collided {
            trace.step_clearance_m.truncate(iteration * n);
            outcome = Outcome::Collision { iteration, obstacle, clearance_m };
            break;
        }
        trace.lambda_s.push(lambda);
        trace.step_kind.push(kind);
        p = next;

        if let Some(e) = &mut escape {
            e.steps += 1;
            let line_of_sight =
                scene.obstacles.iter().all(|sphere| segment_clearance(&p, &goal, sphere, r_thick + d0) > 0.0);
            let progressed = (p - goal).norm() < ESCAPE_PROGRESS * e.hit_goal_distance_m;
            let done = match e.arm {
                Some(_) => progressed,
                None => line_of_sight || progressed,
            };
            if done {
                escape = None;
                best = (p - goal).norm();
                best_at = trace.iterations();
            } else if e.steps >= MAX_ESCAPE_STEPS {
                outcome = Outcome::LocalMinimum { iteration: trace.iterations(), position_m: p };
                // Record the final point for the trace's consistency.
                let f = fields(&p, trace);
                trace.positions_m.push(p);
                trace.f_att.push(f.f_att);
                trace.f_rep.push(f.f_rep);
                trace.f_total.push(f.f_att + f.f_rep);
                trace.goal_distance_m.push(f.d_goal);
                return summary(method, outcome, trace, escapes);
            }
        }
    }
    summary(method, outcome, trace, escapes)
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

/// The escape direction at the start of an escape: the goal direction's tangential part on
/// the blocking sphere; for a head-on stall (no tangential part), the tangent with the most
/// room from the other obstacles that does not turn back against the `incoming` step.
fn escape_tangent(
    scene: &Scene,
    p: &Vector3<f64>,
    normal: &Vector3<f64>,
    blocking: usize,
    r_thick: f64,
    incoming: &Vector3<f64>,
) -> Vector3<f64> {
    let to_goal = (scene.goal_m - p).normalize();
    let tangential = to_goal - to_goal.dot(normal) * normal;
    if tangential.norm() > 0.2 {
        return tangential.normalize();
    }
    // Head-on: candidates in the tangent plane, scored by the clearance they lead to.
    let a = normal.cross(&Vector3::z());
    let a = if a.norm() < 0.1 { normal.cross(&Vector3::x()) } else { a };
    let a = a.normalize();
    let b = normal.cross(&a);
    let probe = 0.05;
    let mut best = (f64::NEG_INFINITY, a);
    for k in 0..8 {
        let angle = k as f64 * std::f64::consts::FRAC_PI_4;
        let t = angle.cos() * a + angle.sin() * b;
        let q = p + probe * t;
        let room = scene
            .obstacles
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != blocking)
            .map(|(_, s)| field::surface_distance(&q, s, r_thick).0)
            .fold(f64::INFINITY, f64::min);
        // Prefer room; never turn back (no zig-zag); among equal room prefer going up (+z).
        let back = if t.dot(incoming) < 0.0 { 1.0 } else { 0.0 };
        let score = room.min(1.0) - back + 1e-3 * t.z;
        if score > best.0 {
            best = (score, t);
        }
    }
    best.1
}

/// Carries the escape tangent along the surface being followed: projects it on the tangent
/// plane, at p, of the nearest sphere (switching spheres where a cluster's spheres meet).
fn carried_tangent(scene: &Scene, e: &mut Escape, nearest: usize, p: &Vector3<f64>) -> Vector3<f64> {
    if nearest != usize::MAX {
        e.obstacle = nearest;
    }
    let sphere = &scene.obstacles[e.obstacle];
    let normal = (p - sphere.center_m).normalize();
    let t = e.tangent - e.tangent.dot(&normal) * normal;
    if t.norm() > 1e-9 {
        e.tangent = t.normalize();
    }
    e.tangent
}
