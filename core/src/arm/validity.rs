//! What the arm can do: ONE test, used by the whole-arm planner (its states and edges, and the
//! refusals before planning), the feasibility pass ([`super::feasibility`]: its joint ranges and
//! singularity threshold), the online guard (`dik::guard`: its clearance, margin and swept
//! check between commands, [`Validity::clearance`], [`Validity::check_motion_clearance`]) and
//! the approach to a path's start (`planner::approach`: the whole-arm planner with a scene, the
//! tracker's tool line [`Validity::check_tool_line`] without one).
//!
//! A configuration q is **valid** ([`Validity::check_configuration`]) when
//! 1. every joint is inside the range the tracker really commands: the URDF limits less the
//!    joint limiter's margin ([`JointLimiter::usable_range_rad`], `~joint_limit_margin_rad`,
//!    default [`super::limits::DEFAULT_JOINT_LIMIT_MARGIN_RAD`]), less, for a plan, the
//!    interpolation pad [`super::joint_rules::INTERPOLATION_PAD_RAD`] (the tracker follows the straight tool line
//!    between written points, not the planner's joint line: a few µrad apart at 3 mm samples);
//! 2. the smallest singular value σ of the Jacobian is at least the loop's halt threshold
//!    ([`SingularityRule::halt`], `~singularity_halt`; the loop halts below it, HALT_FOR_SINGULARITY;
//!    it slows from `warn` on, which only costs time), and det J has the
//!    sign of the motion's first configuration (a sign change is a crossing of σ = 0: the
//!    loop halts there and never leaves; the MotoMINI has one branch for a tool-down pose);
//! 3. every link capsule and the base column keep `margin_m` from every sphere and shape
//!    ([`super::shape`]: boxes, cylinders, planes; [`Validity::with_shapes`])
//!    ([`crate::arm::model`], the scene's `arm.min_clearance_m`, plus the tracking
//!    allowance for a plan);
//! 4. every checked pair of link volumes ([`super::self_collision`]: not adjacent, not
//!    always or never touching, not disabled by an SRDF, [`Validity::with_srdf_exclusions`])
//!    keeps `margin_m` from each other ([`Invalid::SelfCollision`] names both links). Over a
//!    motion the pair's distance is certified like an obstacle's, with the sum of both links'
//!    motion bounds ([`SelfPairs::certify`]). The online guard applies it as its own rule
//!    (`dik::guard`, the same pairs), its obstacle rules' test built without it
//!    ([`Validity::without_self_collision`]).
//!
//! A **segment** q0 -> q1 between two written points is valid ([`Validity::check_segment`]) when
//! the motion the tracker makes between them is: the reference moves the tool on the straight
//! line from FK(q0) to FK(q1), the orientation slerped ([`crate::reference`]), and the closed
//! loop follows it continuously from q0. The check solves that tool line every
//! [`LINE_STEP_M`] / [`LINE_STEP_RAD`] from q0 (Newton, no restart), requires every solution
//! valid, consecutive solutions at most [`LINE_JOINT_STEP_RAD`] apart (no branch flip), the
//! joint segments between them certified clear ([`segment_clear`], continuous, no sampling),
//! and the line to land on q1 itself. [`Validity::check_joint_segment`] is the cheaper test of
//! the straight joint line (the planner's internal edges, whose written samples are then
//! checked as tool lines).
//!
//! Failures are typed ([`Invalid`]): which joint and limit, which singularity (σ, the
//! configuration), which link and sphere, where on the segment. Checks allocate nothing.
//!
//! ```no_run
//! # use motomini_dik::arm::validity::Validity;
//! # use motomini_dik::arm::scene::Scene;
//! # use motomini_dik::kinematics::JointVector;
//! let scene = Scene::read("config/paper_scene.yaml").unwrap();
//! // The tracker's own rules with the scene's spheres and arm.min_clearance_m.
//! let validity = Validity::for_scene(&scene).unwrap();
//! let (q0, q1) = (JointVector::zeros(), JointVector::zeros());
//! match validity.check_segment(&q0, &q1) {
//!     Ok(report) => println!("clear by {:.2} mm", report.clearance_m * 1e3),
//!     Err(why) => println!("refused: {}", validity.explain(&why)),
//! }
//! ```

use nalgebra::{Rotation3, Translation3, Vector3, Vector6};

use super::limits::{JointLimiter, LimiterError};
use super::model::{first_joint_clearance, first_joint_radius_m, ArmModel, Clearance};
use super::scene::Scene;
use super::self_collision::{SelfCollision, SelfPairs};
use super::shape::Obstacle;
use super::singularity::{smallest_singular_value, SingularityRule};
use super::sphere::Sphere;
use super::srdf::DisabledPair;
use super::swept::{segment_clear_among, Collision};
use crate::kinematics::{damped_least_squares, orientation_error, rotation_vector, Chain, Jacobian, JointVector, Pose};

pub use super::explain::{explain, lost_direction_joints, name_singularity, Invalid};
pub use super::joint_rules::JointRules;

/// Steps of the tool-line check (m of tool motion, rad of tool turn, rad of any joint).
pub const LINE_STEP_M: f64 = 0.004;
pub const LINE_STEP_RAD: f64 = 0.04;
pub const LINE_JOINT_STEP_RAD: f64 = 0.05;
/// Pose residual (m, rad) of a tool-line solve, and how near q1 its end must land (rad).
pub const LINE_TOLERANCE: f64 = 1e-9;
pub const LANDING_TOLERANCE_RAD: f64 = 1e-6;
/// The reference period the tracker samples a data file at (s): path_planning_input's
/// default `~period`, the MotoROS state period.
pub const REFERENCE_PERIOD_S: f64 = 0.025;
/// Largest motion (m) of the base column and the shoulder between two samples of
/// [`Validity::check_first_joint_sweep`].
pub const FIRST_JOINT_SWEEP_STEP_M: f64 = 2e-4;
/// Newton iterations of one tool-line solve.
const NEWTON_ITERATIONS: usize = 12;

/// What a valid configuration measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conditions {
    /// σ of the Jacobian.
    pub sigma: f64,
    /// det J (its sign is the side of the singularities).
    pub det: f64,
    /// Smallest link clearance (m, +∞ without spheres), the self-distance included.
    pub clearance_m: f64,
}

/// What a valid segment measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentReport {
    /// Certified lower bound of the clearance over the motion (m).
    pub clearance_m: f64,
    /// Tool-line solves made.
    pub steps: usize,
}

/// The whole test: joint rules, the arm's capsules, the spheres and the clearance margin.
#[derive(Clone, Debug)]
pub struct Validity {
    rules: JointRules,
    model: ArmModel,
    spheres: Vec<Sphere>,
    /// The other shapes; obstacle index `spheres.len() + k` is `shapes[k]`.
    shapes: Vec<Obstacle>,
    margin_m: f64,
    /// The link-volume pairs of rule 4 (none: not checked).
    self_pairs: SelfPairs,
}

/// Why [`Validity::for_scene`] has no validity test for a scene: its arm model or the joint
/// limiter (the messages are theirs).
#[derive(Debug, thiserror::Error)]
pub enum ValidityError {
    #[error(transparent)]
    Model(#[from] super::link_volumes::ArmModelError),
    #[error(transparent)]
    Limiter(#[from] LimiterError),
}

impl Validity {
    /// From its parts: `rules` ([`JointRules::tracker`], or `.padded()` for a plan), the arm
    /// model, the spheres and the clearance margin (m).
    pub fn new(rules: JointRules, model: ArmModel, spheres: Vec<Sphere>, margin_m: f64) -> Validity {
        let self_pairs = SelfPairs::for_model(&model, margin_m);
        Validity { rules, model, spheres, shapes: Vec::new(), margin_m, self_pairs }
    }

    /// The same test without rule 4 (the online guard's obstacle rules: it applies rule 4
    /// apart, with its own verdict).
    pub fn without_self_collision(mut self) -> Validity {
        self.self_pairs = SelfPairs::none();
        self
    }

    /// The same test with the link pairs of an SRDF's `disable_collisions` left out of rule 4.
    pub fn with_srdf_exclusions(mut self, disabled: &[DisabledPair]) -> Validity {
        self.self_pairs.exclude(&self.model, disabled);
        self
    }

    /// The link-volume pairs rule 4 checks, and those it leaves out and why.
    pub fn self_pairs(&self) -> &SelfPairs {
        &self.self_pairs
    }

    /// The same test with the shapes `shapes` besides the spheres.
    pub fn with_shapes(mut self, shapes: Vec<Obstacle>) -> Validity {
        self.shapes = shapes;
        self
    }

    /// What the tracker enforces, with the trajectory node's defaults (joint limiter, singularity
    /// rule) and the scene's arm (frame, `arm.link_radii`, base column), spheres and
    /// `arm.min_clearance_m`.
    pub fn for_scene(scene: &Scene) -> Result<Validity, ValidityError> {
        let model = ArmModel::for_scene(scene, scene.arm.base_column_radius_m)?;
        let limiter = JointLimiter::with_defaults(model.chain())?;
        let rules = JointRules::tracker(&limiter, SingularityRule::default().halt);
        Ok(Validity::new(rules, model, scene.obstacles.clone(), scene.arm.min_clearance_m)
            .with_shapes(scene.shapes.clone()))
    }

    /// `model` against `spheres` with the clearance margin `margin_m` (m) and the rules the
    /// tracker enforces with the trajectory node's defaults ([`JointRules::tracker`] of
    /// [`JointLimiter::with_defaults`], [`SingularityRule::default`]'s halt threshold): the
    /// online guard's test (`dik::guard::Guard`).
    pub fn with_tracker_rules(model: ArmModel, spheres: Vec<Sphere>, margin_m: f64) -> Result<Validity, LimiterError> {
        let limiter = JointLimiter::with_defaults(model.chain())?;
        let rules = JointRules::tracker(&limiter, SingularityRule::default().halt);
        Ok(Validity::new(rules, model, spheres, margin_m))
    }

    pub fn rules(&self) -> &JointRules {
        &self.rules
    }
    pub fn model(&self) -> &ArmModel {
        &self.model
    }
    pub fn chain(&self) -> &Chain {
        self.model.chain()
    }
    pub fn spheres(&self) -> &[Sphere] {
        &self.spheres
    }
    /// The shapes besides the spheres.
    pub fn shapes(&self) -> &[Obstacle] {
        &self.shapes
    }
    /// The clearance margin (m).
    pub fn margin_m(&self) -> f64 {
        self.margin_m
    }

    /// The spheres, to be replaced in place (the guard's live obstacles: no allocation once
    /// the list has grown to its largest).
    pub fn spheres_mut(&mut self) -> &mut Vec<Sphere> {
        &mut self.spheres
    }

    /// The shapes, for a caller that keeps its own part of them (the guard's live shapes).
    pub fn shapes_mut(&mut self) -> &mut Vec<Obstacle> {
        &mut self.shapes
    }

    /// The arm's smallest clearance at `q` against every sphere and shape and, rule 4, between
    /// its checked link volumes (rules 3 and 4 of the module doc measured: link, obstacle or
    /// [`Clearance::other_link`], m; +∞ without either). No heap allocation.
    #[inline]
    pub fn clearance(&self, q: &JointVector) -> Clearance {
        let state = self.model.state(q);
        let (_, c) = self.model.clearances(&state, &self.spheres, &self.shapes);
        if self.self_pairs.pairs().is_empty() {
            return c;
        }
        let own = self.self_pairs.nearest(&self.model, &state);
        if own.clearance_m < c.clearance_m {
            return own.as_clearance();
        }
        c
    }

    /// Rule 3 over the straight joint motion q0 -> q1 (certified, no sampling: the guard's
    /// swept check between two commands): `Ok` the certified lower bound of the clearance (m,
    /// >= the margin), `Err` where it comes within the margin. No heap allocation.
    #[inline]
    pub fn check_motion_clearance(&self, q0: &JointVector, q1: &JointVector) -> Result<f64, Collision> {
        self.certify_clearance(q0, q1, self.margin_m)
    }

    /// [`Validity::check_motion_clearance`] at another floor `floor_m` (m) than the margin: the
    /// guard certifies a step out of the margin at the start's clearance less its tolerance.
    #[inline]
    pub fn certify_clearance(&self, q0: &JointVector, q1: &JointVector, floor_m: f64) -> Result<f64, Collision> {
        segment_clear_among(&self.model, q0, q1, &self.spheres, &self.shapes, floor_m)
    }

    /// Sign of det J at `q` (+1 or -1; 0 exactly at a singularity).
    pub fn side(&self, q: &JointVector) -> f64 {
        let det = self.chain().jacobian(q).determinant();
        if det > 0.0 {
            1.0
        } else if det < 0.0 {
            -1.0
        } else {
            0.0
        }
    }

    /// Rules 1-3 of the module doc at `q`; `side`: the required sign of det J (None: any).
    pub fn check_configuration(&self, q: &JointVector, side: Option<f64>) -> Result<Conditions, Invalid> {
        let det = self.rules.check_kinematics(self.chain(), q, side)?;
        let sigma = smallest_singular_value(&self.chain().jacobian(q));
        let c = self.clearance(q);
        if c.clearance_m < self.margin_m && c.other_link.is_some() {
            let nearest = self.self_pairs.clearance(&self.model, q);
            let margin_m = self.margin_m;
            return Err(Invalid::SelfCollision(SelfCollision {
                s: 0.0,
                q_rad: *q,
                nearest,
                margin_m,
                unresolved: false,
            }));
        }
        if c.clearance_m < self.margin_m {
            return Err(Invalid::Collision(Collision {
                s: 0.0,
                q_rad: *q,
                link: c.link,
                link_name: c.link_name,
                obstacle: c.obstacle,
                shape: c.shape,
                clearance_m: c.clearance_m,
                margin_m: self.margin_m,
                unresolved: false,
            }));
        }
        Ok(Conditions { sigma, det, clearance_m: c.clearance_m })
    }

    /// The straight joint line q0 -> q1: both ends valid on `side` (default: q0's), the
    /// segment certified clear. Returns the certified clearance (m).
    pub fn check_joint_segment(&self, q0: &JointVector, q1: &JointVector, side: Option<f64>) -> Result<f64, Invalid> {
        let side = side.or_else(|| Some(self.side(q0)));
        self.rules.check_kinematics(self.chain(), q0, side)?;
        self.rules.check_kinematics(self.chain(), q1, side)?;
        self.motion_clear(q0, q1)
    }

    /// Rules 3 and 4 over the straight joint motion q0 -> q1 (certified): the lower bound (m).
    fn motion_clear(&self, q0: &JointVector, q1: &JointVector) -> Result<f64, Invalid> {
        let obstacles = self.check_motion_clearance(q0, q1).map_err(Invalid::Collision)?;
        let own = self.self_pairs.certify(&self.model, q0, q1, self.margin_m).map_err(Invalid::SelfCollision)?;
        Ok(obstacles.min(own))
    }

    /// [`Validity::check_joint_segment`] from a configuration `q_valid` already found valid on
    /// `side` (a planner's tree node, the last accepted state): only q1 and the motion are checked.
    pub fn check_joint_step(&self, q_valid: &JointVector, q1: &JointVector, side: f64) -> Result<f64, Invalid> {
        self.rules.check_kinematics(self.chain(), q1, Some(side))?;
        self.motion_clear(q_valid, q1)
    }

    /// [`Validity::check_joint_step`] with the Jacobian at q1 already computed (by a solve).
    pub fn check_joint_step_with(
        &self,
        q_valid: &JointVector,
        q1: &JointVector,
        jacobian_q1: &Jacobian,
        side: f64,
    ) -> Result<f64, Invalid> {
        self.rules.check_kinematics_with(q1, jacobian_q1, Some(side))?;
        self.motion_clear(q_valid, q1)
    }

    /// The motion the tracker makes from written point q0 to written point q1 (module doc):
    /// the straight tool line, solved continuously from q0. Every solution valid on q0's side
    /// of the singularities, the joint motion between them certified clear, landing on q1.
    pub fn check_segment(&self, q0: &JointVector, q1: &JointVector) -> Result<SegmentReport, Invalid> {
        if !q1.iter().all(|v| v.is_finite()) {
            return Err(Invalid::NonFinite);
        }
        let b = self.chain().forward(q1);
        self.tool_line(q0, &b, Some(q1), (q1 - q0).amax()).map(|(_, r)| r)
    }

    /// The tracker's tool line from the arm at `q0` to the tool pose `target` (the motion the
    /// reference makes when the next point is `target`: position straight, orientation slerped),
    /// solved continuously from q0 as in [`Validity::check_segment`], every solution valid on
    /// q0's side and the motion between them certified clear: the configuration it ends on
    /// and the report. The straight approach to a path's start without a scene is such a line.
    pub fn check_tool_line(&self, q0: &JointVector, target: &Pose) -> Result<(JointVector, SegmentReport), Invalid> {
        self.tool_line(q0, target, None, 0.0)
    }

    /// The tool line from q0 to `b`, landing on `land` when given; `joint_span_rad`: the largest
    /// joint change expected (more steps for a large one).
    fn tool_line(
        &self,
        q0: &JointVector,
        b: &Pose,
        land: Option<&JointVector>,
        joint_span_rad: f64,
    ) -> Result<(JointVector, SegmentReport), Invalid> {
        let finite = b.translation.vector.iter().chain(b.rotation.matrix().iter()).all(|v| v.is_finite());
        if !(q0.iter().all(|v| v.is_finite()) && finite) {
            return Err(Invalid::NonFinite);
        }
        let side = Some(self.side(q0));
        let chain = self.chain();
        self.rules.check_kinematics(chain, q0, side)?;
        let a = chain.forward(q0);
        let (pa, pb) = (a.translation.vector, b.translation.vector);
        let turn = rotation_vector(&(b.rotation.matrix() * a.rotation.matrix().transpose()));
        let steps = ((pb - pa).norm() / LINE_STEP_M)
            .max(turn.norm() / LINE_STEP_RAD)
            .max(joint_span_rad / LINE_JOINT_STEP_RAD)
            .ceil()
            .max(1.0) as usize;
        let mut report = SegmentReport { clearance_m: f64::INFINITY, steps };
        let mut q = *q0;
        for k in 1..=steps {
            let s = k as f64 / steps as f64;
            let target =
                Pose::from_parts(Translation3::from(pa + s * (pb - pa)), Rotation3::new(turn * s) * a.rotation);
            let (solved, jacobian) =
                solve_pose(chain, &self.rules, &q, &target).ok_or(Invalid::ToolLine { s, q_rad: q })?;
            let landing = if k == steps { land } else { None };
            let next = match landing {
                Some(q1) => {
                    if (solved - q1).amax() > LANDING_TOLERANCE_RAD {
                        return Err(Invalid::ToolLine { s, q_rad: solved });
                    }
                    *q1
                }
                None => solved,
            };
            if (next - q).amax() > LINE_JOINT_STEP_RAD * 2.0 {
                return Err(Invalid::ToolLine { s, q_rad: next });
            }
            if landing.is_some() {
                self.rules.check_kinematics(chain, &next, side)?;
            } else {
                self.rules.check_kinematics_with(&next, &jacobian, side)?;
            }
            let at = |s: f64| (k as f64 - 1.0 + s) / steps as f64;
            let c = self.motion_clear(&q, &next).map_err(|e| match e {
                Invalid::Collision(c) => Invalid::Collision(Collision { s: at(c.s), ..c }),
                Invalid::SelfCollision(c) => Invalid::SelfCollision(SelfCollision { s: at(c.s), ..c }),
                other => other,
            })?;
            report.clearance_m = report.clearance_m.min(c);
            q = next;
        }
        Ok((q, report))
    }

    /// Every consecutive pair of `path` with [`Validity::check_segment`]: the index of the
    /// first invalid segment and why.
    pub fn check_path(&self, path: &[JointVector]) -> Result<SegmentReport, (usize, Invalid)> {
        let mut total = SegmentReport { clearance_m: f64::INFINITY, steps: 0 };
        if path.len() == 1 {
            let c = self.check_configuration(&path[0], None).map_err(|e| (0, e))?;
            return Ok(SegmentReport { clearance_m: c.clearance_m, steps: 0 });
        }
        for (i, w) in path.windows(2).enumerate() {
            let r = self.check_segment(&w[0], &w[1]).map_err(|e| (i, e))?;
            total.clearance_m = total.clearance_m.min(r.clearance_m);
            total.steps += r.steps;
        }
        Ok(total)
    }

    /// Joint 1 turned from `from_rad` to `to_rad`. Joint 1's range is one interval, so every
    /// motion between a configuration with joint 1 at `from_rad` and one with it at `to_rad`
    /// turns joint 1 through every value between; the capsules only joint 1 moves (the base
    /// column and the shoulder, [`ArmModel::first_joint_links`]) are placed by
    /// that value alone. `Err` ([`Invalid::Collision`], `s` the fraction of the turn, `q_rad`
    /// joint 1 at that value and the other joints 0) is where they come within the margin of a
    /// sphere: **no** valid motion between such configurations exists, whatever the other
    /// joints do. `Ok` is the smallest clearance of those capsules at the samples (every
    /// [`FIRST_JOINT_SWEEP_STEP_M`] of their motion; between samples it can be lower by at most
    /// half of that). No heap allocation.
    pub fn check_first_joint_sweep(&self, from_rad: f64, to_rad: f64) -> Result<f64, Invalid> {
        if !(from_rad.is_finite() && to_rad.is_finite()) {
            return Err(Invalid::NonFinite);
        }
        let radius = first_joint_radius_m(&self.model).max(1e-3);
        let steps = ((to_rad - from_rad).abs() * radius / FIRST_JOINT_SWEEP_STEP_M).ceil().max(1.0) as usize;
        let mut lowest = f64::INFINITY;
        let mut worst: Option<(f64, f64, Clearance)> = None;
        for k in 0..=steps {
            let s = k as f64 / steps as f64;
            let q1 = from_rad + s * (to_rad - from_rad);
            let c = first_joint_clearance(&self.model, q1, &self.spheres, &self.shapes);
            lowest = lowest.min(c.clearance_m);
            if c.clearance_m < self.margin_m && worst.map_or(true, |w| c.clearance_m < w.2.clearance_m) {
                worst = Some((s, q1, c));
            }
        }
        match worst {
            None => Ok(lowest),
            Some((s, q1, c)) => {
                let mut q_rad = JointVector::zeros();
                q_rad[0] = q1;
                Err(Invalid::Collision(Collision {
                    s,
                    q_rad,
                    link: c.link,
                    link_name: c.link_name,
                    obstacle: c.obstacle,
                    shape: c.shape,
                    clearance_m: c.clearance_m,
                    margin_m: self.margin_m,
                    unresolved: false,
                }))
            }
        }
    }

    /// `why` in words, with this chain's joint names and the lost direction of a singularity.
    pub fn explain(&self, why: &Invalid) -> String {
        explain(self.chain(), why)
    }
}

/// Newton solve of `target` from `q` (damped least squares, steps at most 0.2 rad, clamped into
/// `rules`' range): the solution and the Jacobian there; `None` if it does not converge to
/// [`LINE_TOLERANCE`].
pub fn solve_pose(
    chain: &Chain,
    rules: &JointRules,
    q: &JointVector,
    target: &Pose,
) -> Option<(JointVector, Jacobian)> {
    let mut q = *q;
    for _ in 0..=NEWTON_ITERATIONS {
        let (pose, jacobian) = chain.forward_and_jacobian(&q);
        let ep: Vector3<f64> = target.translation.vector - pose.translation.vector;
        let eo = orientation_error(&target.rotation, &pose.rotation);
        if ep.norm() <= LINE_TOLERANCE && eo.norm() <= LINE_TOLERANCE {
            return Some((q, jacobian));
        }
        let e = Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
        let mut dq = damped_least_squares(&jacobian, 1e-6, &e).ok()?;
        let largest = dq.amax();
        if largest > 0.2 {
            dq *= 0.2 / largest;
        }
        q = rules.clamp(&(q + dq));
    }
    None
}

impl std::fmt::Display for Invalid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Invalid::NonFinite => write!(f, "a joint value is not finite"),
            Invalid::JointRange { joint, limit_rad, upper, q_rad } => write!(
                f,
                "joint {} at {:.4} rad is past its {} bound {:.4} rad",
                joint + 1,
                q_rad[*joint],
                if *upper { "upper" } else { "lower" },
                limit_rad
            ),
            Invalid::Singular { sigma, threshold, .. } => {
                write!(f, "σ of the Jacobian {sigma:.4} is below {threshold:.4} (singularity)")
            }
            Invalid::SingularityCrossing { .. } => write!(f, "det J changes sign: the motion crosses a singularity"),
            Invalid::Collision(c) => write!(f, "{c}"),
            Invalid::SelfCollision(c) => write!(f, "{c}"),
            Invalid::ToolLine { s, .. } => {
                write!(f, "the tracker's tool line has no continuous joint solution at s = {s:.3}")
            }
        }
    }
}

impl std::error::Error for Invalid {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::joint_rules::INTERPOLATION_PAD_RAD;
    use crate::kinematics::{ik, tool_down_pose, IkOptions};

    fn paper() -> Scene {
        Scene::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper_scene.yaml")).unwrap()
    }

    fn tool_down(v: &Validity, p: [f64; 3]) -> JointVector {
        ik(v.chain(), &tool_down_pose(&Vector3::from(p)), &JointVector::zeros(), &IkOptions::default()).unwrap().q_rad
    }

    #[test]
    fn the_tracker_rules_are_the_limiter_range_and_the_halt_threshold() {
        let scene = paper();
        let v = Validity::for_scene(&scene).unwrap();
        let limiter = JointLimiter::with_defaults(v.chain()).unwrap();
        let (lo, hi) = limiter.usable_range_rad();
        assert_eq!(v.rules().lower_rad, lo);
        assert_eq!(v.rules().upper_rad, hi);
        assert_eq!(v.rules().sigma_min, SingularityRule::default().halt);
        assert_eq!(v.margin_m(), scene.arm.min_clearance_m);
        let padded = v.rules().padded();
        assert!((padded.lower_rad[2] - (lo[2] + INTERPOLATION_PAD_RAD)).abs() < 1e-15);
        // joint_3_u between the URDF limit and the usable bound is refused, naming the joint.
        let mut q = tool_down(&v, [0.2, 0.0, 0.0]);
        let urdf_lower = v.chain().limits()[2].lower_rad;
        q[2] = urdf_lower + 0.5 * limiter.margin_rad();
        match v.rules().check_range(&q) {
            Err(Invalid::JointRange { joint: 2, upper: false, limit_rad, .. }) => assert_eq!(limit_rad, lo[2]),
            other => panic!("{other:?}"),
        }
        assert!(v.explain(&v.rules().check_range(&q).unwrap_err()).contains("joint `joint_3_u`"));
    }

    #[test]
    fn a_wrist_singularity_and_its_crossing_are_refused_naming_the_wrist() {
        let v = Validity::for_scene(&paper()).unwrap();
        let q = JointVector::new(0.0, 0.2, 0.1, 0.3, std::f64::consts::FRAC_PI_2, 0.0);
        let e = v.check_configuration(&q, None).unwrap_err();
        assert!(matches!(e, Invalid::Singular { .. }), "{e:?}");
        assert!(v.explain(&e).contains("wrist singularity"), "{}", v.explain(&e));
        // Both sides of it: valid configurations with det J of opposite signs.
        let a = JointVector::new(0.0, 0.2, 0.1, 0.3, 1.4, 0.0);
        let b = JointVector::new(0.0, 0.2, 0.1, 0.3, 1.75, 0.0);
        assert!(v.check_configuration(&a, None).is_ok() && v.check_configuration(&b, None).is_ok());
        assert_eq!(v.side(&a), -v.side(&b));
        assert!(matches!(v.check_configuration(&b, Some(v.side(&a))), Err(Invalid::SingularityCrossing { .. })));
        assert!(v.check_joint_segment(&a, &b, None).is_err());
    }

    #[test]
    fn the_tracked_tool_line_is_checked_not_the_joint_line() {
        let scene = paper();
        let v = Validity::for_scene(&scene).unwrap();
        // Two tool-down configurations far apart: the tool line between them is valid.
        let q0 = tool_down(&v, [0.25, 0.1, 0.05]);
        let q1 = tool_down(&v, [0.25, -0.1, 0.05]);
        let r =
            Validity::new(v.rules().clone(), v.model().clone(), vec![], v.margin_m()).check_segment(&q0, &q1).unwrap();
        assert!(r.steps >= 50, "{}", r.steps);
        // A sphere on the tool line between them but not at either end: a collision inside.
        let mid = v.chain().forward(&q0).translation.vector.lerp(&v.chain().forward(&q1).translation.vector, 0.5);
        let blocked = Validity::new(
            v.rules().clone(),
            v.model().clone(),
            vec![Sphere { center_m: mid - Vector3::new(0.0, 0.0, 0.03), radius_m: 0.02 }],
            v.margin_m(),
        );
        match blocked.check_segment(&q0, &q1) {
            Err(Invalid::Collision(c)) => assert!(c.s > 0.2 && c.s < 0.8, "{c}"),
            other => panic!("{other:?}"),
        }
        // Landing elsewhere: q1 with joint 6 a turn off (same pose, another configuration
        // than the tool line reaches continuously) is refused.
        let mut other = q1;
        other[5] += std::f64::consts::TAU;
        if v.rules().check_range(&other).is_ok() {
            assert!(matches!(v.check_segment(&q0, &other), Err(Invalid::ToolLine { .. })));
        }
        // Non-finite input is an error, not a panic.
        let mut bad = q0;
        bad[1] = f64::NAN;
        assert_eq!(v.check_segment(&bad, &q1).unwrap_err(), Invalid::NonFinite);
    }
}
